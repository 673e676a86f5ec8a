#!/usr/bin/env python3
"""The battery scenario of docs/RESULTS.md (the paper's Fig. 19): missions
with fixed charges 100 / 85 / 70 % against the same missions without
batteries, over seeds 0..N-1, one Markdown row per policy and channel.

    scripts/battery_scenario.py [--seeds 50] [--planner ITERATIONS] [--sim target/release/firmware_sim] MODEL...

Each row: mean mission reward with and without batteries, the loss with
its 95 % interval (paired by seed: the same deploy cells, failure draws
and channel with batteries as without), and the stale-view collisions
summed over both. With --planner every boat decides with the fleet
planner, the model its fallback. Uses only the standard library and
`firmware_sim mission --json`.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
from pathlib import Path


def mission(sim: str, model: str, channel: str, seed: int, batteries: bool, planner: int) -> dict:
    cmd = [sim, "mission", "--policy", model, "--channel", channel, "--seed", str(seed), "--json"]
    if batteries:
        cmd += ["--charges", "1,0.85,0.7"]
    if planner:
        cmd += ["--planner", str(planner)]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def ratio_interval(on: list[float], off: list[float]) -> tuple[float, float]:
    """mean(on) / mean(off) and the half-width of its 95 % interval, the
    pairs taken by seed (the delta method for a ratio of paired means)."""
    base = statistics.fmean(off)
    ratio = statistics.fmean(on) / base
    residuals = [a - ratio * b for a, b in zip(on, off)]
    return ratio, 1.96 * statistics.stdev(residuals) / (math.sqrt(len(on)) * base)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("models", nargs="+")
    p.add_argument("--seeds", type=int, default=50)
    p.add_argument("--channels", default="perfect,loss:0.3")
    p.add_argument("--sim", default="target/release/firmware_sim")
    p.add_argument("--planner", type=int, default=0, help="fleet planner iterations per decision (0: off)")
    a = p.parse_args()
    if a.seeds < 2:
        print(f"--seeds {a.seeds}: expected at least 2 (the interval needs two pairs)", file=sys.stderr)
        return 2
    if not Path(a.sim).exists():
        print(f"firmware_sim not found at {a.sim}: build it (cargo build --release -p firmware_sim) or pass --sim",
              file=sys.stderr)
        return 2
    print("| policy | channel | R̄ batteries | R̄ no batteries | reward loss | stale-view collisions |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for model in a.models:
        for channel in a.channels.split(","):
            on = [mission(a.sim, model, channel, s, True, a.planner) for s in range(a.seeds)]
            off = [mission(a.sim, model, channel, s, False, a.planner) for s in range(a.seeds)]
            r_on = [m["reward"] for m in on]
            r_off = [m["reward"] for m in off]
            ratio, half = ratio_interval(r_on, r_off)
            stale = sum(m["collisions_stale_view"] for m in on + off)
            name = Path(model).stem + (f"+planner:{a.planner}" if a.planner else "")
            print(f"| {name} | {channel} | {statistics.fmean(r_on):.2f} | {statistics.fmean(r_off):.2f} | "
                  f"{100 * (ratio - 1):+.1f} ± {100 * half:.1f} % | {stale} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
