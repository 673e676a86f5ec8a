#!/usr/bin/env python3
"""The paired tables of docs/RESULTS.md, recomputed from the stored
`firmware_sim compare --json` outputs they were computed from.

    scripts/paired_table.py docs/compare/heldout_n1.json ... [--against greedy]

For each file: every policy's mean R with its 95 % interval (1.96 standard
errors over the episodes), its mean μ, and for each other policy the ratio
of mean R to the reference's and the paired difference (per episode, the
same deploy cells and move failures) with its 95 % interval. Plain Python,
no packages.
"""
import json
import math
import sys


def mean_ci(xs):
    n = len(xs)
    m = sum(xs) / n
    var = sum((x - m) ** 2 for x in xs) / (n - 1)
    return m, 1.96 * math.sqrt(var / n)


def main(argv):
    against = "greedy"
    files = []
    it = iter(argv)
    for a in it:
        if a == "--against":
            against = next(it)
        else:
            files.append(a)
    if not files:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    for path in files:
        with open(path) as f:
            d = json.load(f)
        runs = {r["policy"]: r for r in d["runs"]}
        if against not in runs:
            print(f"{path}: no run named {against!r} (runs: {', '.join(runs)})", file=sys.stderr)
            return 2
        ref = runs[against]["rewards"]
        print(f"{path}: N = {d['agents']}, {d['episodes']} episodes of seed {d['seed']}, batteries {'on' if d['batteries'] else 'off'}")
        print(f"| policy | R̄ | μ̄ | / {against} | paired ΔR |")
        print("| --- | ---: | ---: | ---: | ---: |")
        for name, r in runs.items():
            m, ci = mean_ci(r["rewards"])
            mu = sum(r["mus"]) / len(r["mus"])
            ratio = m / (sum(ref) / len(ref))
            dm, dci = mean_ci([a - b for a, b in zip(r["rewards"], ref)])
            print(f"| {name} | {m:.2f} ± {ci:.2f} | {mu:.2f} | {ratio:.4f} | {dm:+.2f} ± {dci:.2f} |")
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
