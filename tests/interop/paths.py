"""Where the interop tests find the repository and the `onboard` binary."""

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def onboard_binary():
    """`$LAKEPATROL_ONBOARD`, or the debug build under the cargo target dir."""
    path = os.environ.get("LAKEPATROL_ONBOARD")
    if path:
        return path
    target = os.environ.get("CARGO_TARGET_DIR", str(REPO / "target"))
    return os.path.join(target, "debug", "onboard")
