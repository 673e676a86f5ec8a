"""Where the interop tests find the repository and the `onboard` and
`shore` binaries."""

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _debug_binary(name):
    target = os.environ.get("CARGO_TARGET_DIR", str(REPO / "target"))
    return os.path.join(target, "debug", name)


def onboard_binary():
    """`$LAKEPATROL_ONBOARD`, or the debug build under the cargo target dir."""
    return os.environ.get("LAKEPATROL_ONBOARD") or _debug_binary("onboard")


def shore_binary():
    """The debug build of `shore` under the cargo target dir."""
    return _debug_binary("shore")
