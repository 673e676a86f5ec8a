#!/usr/bin/env python3
"""The battery scenario of docs/RESULTS.md (the paper's Fig. 19): missions
with fixed charges 100 / 85 / 70 % against the same missions without
batteries, over seeds 0..N-1, one Markdown row per policy and channel.

    scripts/battery_scenario.py [--seeds 50] [--sim target/release/firmware_sim] MODEL...

Each row: mean mission reward with and without batteries, the loss, and
the stale-view collisions summed over both. Uses only the standard
library and `firmware_sim mission --json`.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path


def mission(sim: str, model: str, channel: str, seed: int, batteries: bool) -> dict:
    cmd = [sim, "mission", "--policy", model, "--channel", channel, "--seed", str(seed), "--json"]
    if batteries:
        cmd += ["--charges", "1,0.85,0.7"]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("models", nargs="+")
    p.add_argument("--seeds", type=int, default=50)
    p.add_argument("--channels", default="perfect,loss:0.3")
    p.add_argument("--sim", default="target/release/firmware_sim")
    a = p.parse_args()
    if not Path(a.sim).exists():
        print(f"firmware_sim not found at {a.sim}: build it (cargo build --release -p firmware_sim) or pass --sim",
              file=sys.stderr)
        return 2
    print("| policy | channel | R̄ batteries | R̄ no batteries | reward loss | stale-view collisions |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for model in a.models:
        for channel in a.channels.split(","):
            on = [mission(a.sim, model, channel, s, True) for s in range(a.seeds)]
            off = [mission(a.sim, model, channel, s, False) for s in range(a.seeds)]
            r_on = sum(m["reward"] for m in on) / len(on)
            r_off = sum(m["reward"] for m in off) / len(off)
            stale = sum(m["collisions_stale_view"] for m in on + off)
            print(f"| {Path(model).stem} | {channel} | {r_on:.2f} | {r_off:.2f} | "
                  f"{100 * (r_on / r_off - 1):+.1f} % | {stale} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
