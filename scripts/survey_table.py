#!/usr/bin/env python3
"""Recomputes the map-quality tables of docs/RESULTS.md from the stored
`firmware_sim survey --json` output: each policy's mean GP and
inverse-distance RMSE and R² with 95 % intervals (1.96 standard errors),
the paired GP − inverse distance difference, and each policy against the
first. Usage: scripts/survey_table.py docs/survey/do_14x10_n3.json"""
import json
import math
import sys


def interval(xs):
    n = len(xs)
    m = sum(xs) / n
    var = sum((x - m) ** 2 for x in xs) / (n - 1)
    return m, 1.96 * math.sqrt(var / n)


def fmt(i):
    return f"{i[0]:.3f} ± {i[1]:.3f}".replace("-", "−", 1)


def main(path):
    r = json.load(open(path))
    print(f"| {r['parameter']} on {r['map']} | cells sampled | GP RMSE | GP R² | inverse distance RMSE | inverse distance R² | GP − inverse distance RMSE (paired) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for run in r["runs"]:
        e = run["episodes"]
        col = lambda k: [x[k] for x in e]
        diff = [x["gp_rmse"] - x["idw_rmse"] for x in e]
        print(f"| {run['policy']} | {sum(col('samples')) / len(e):.0f} | {fmt(interval(col('gp_rmse')))} | "
              f"{fmt(interval(col('gp_r2')))} | {fmt(interval(col('idw_rmse')))} | {fmt(interval(col('idw_r2')))} | "
              f"{fmt(interval(diff))} |")
    base = r["runs"][0]
    print()
    print(f"| {r['parameter']} on {r['map']}, paired | GP RMSE − {base['policy']}'s | GP R² − {base['policy']}'s |")
    print("| --- | ---: | ---: |")
    for run in r["runs"][1:]:
        d = lambda k: [a[k] - b[k] for a, b in zip(run["episodes"], base["episodes"])]
        print(f"| {run['policy']} | {fmt(interval(d('gp_rmse')))} | {fmt(interval(d('gp_r2')))} |")


if __name__ == "__main__":
    main(sys.argv[1])
