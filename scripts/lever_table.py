#!/usr/bin/env python3
"""Per-arm figures of lifting-lever runs, as docs/results.md's lever table reports them.

For each run directory: per seed, the deterministic evaluations solved (of all), the
training episodes solved, the highest lift of block_2 at an episode's end (cm, from the
vertical term's sum: lift's and pick's `vert` pay 250·dt per metre climbed toward goal_2,
6.5 cm up, so the climb is r_vert / 10 m), the best success value of an episode, and the
mean return of the last 50 episodes.

    scripts/lever_table.py runs/levers/lift_demos runs/levers/pick_demos ...
"""
import os
import sys

from seed_logs import seed_logs


def main():
    print("| arm | seed | evals solved | training episodes solved | highest lift at an episode's end | best success value | return, last 50 |")
    print("|---|---|---|---|---|---|---|")
    for run in sys.argv[1:]:
        for seed, eps, evs in seed_logs(run):
            solved = lambda rows: sum(float(r["success"]) > 0.9 for r in rows)
            lift = max(float(r.get("r_vert") or 0) for r in eps) / 10 * 100
            best = max(float(r["success"]) for r in eps)
            last = eps[-50:]
            ret = sum(float(r["return"]) for r in last) / len(last)
            print(f"| {os.path.basename(run.rstrip('/'))} | {seed} | {solved(evs)} of {len(evs)} | {solved(eps)} of {len(eps)} | {lift:.1f} cm | {best:.2f} | {ret:.1f} |")


if __name__ == "__main__":
    main()
