#!/usr/bin/env python3
"""Per-seed learnability figures of run directories, as docs/results.md reports them.

For each run directory and seed (the last stage's evaluations, one deterministic episode
each): the environment steps and wall time to the first solved evaluation, to the first
point where 8 of the last 10 evaluations are solved ("held"), how many of the last 10 are
solved at the end, and the steps that were not the learner's own (demonstrations and the
scripted prefixes of scripted starts). Environment steps count every world step; wall time
is the seed's own elapsed time (with other seeds sharing the cores, as the runs were made).

    scripts/ladder_table.py runs/ladder/lift runs/ladder/pick ... [--solved 0.9]

With --blocks, the last stage's course instead: evaluations solved (and the best one), per
block of 10 evaluations, solved in the last 10 and their mean success, and the training
episodes' mean success per 100 episodes.
"""
import argparse
import csv
import json
import os
import sys


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def seed_dirs(run):
    for name in sorted(os.listdir(run)):
        if name.startswith("seed_") and os.path.isdir(os.path.join(run, name)):
            yield int(name[5:]), os.path.join(run, name)


def elapsed_at(episodes, env_steps):
    """The seed's elapsed seconds at the first training episode ending at or after env_steps."""
    for r in episodes:
        if int(r["env_steps"]) >= env_steps:
            return float(r["elapsed_s"])
    return float(episodes[-1]["elapsed_s"]) if episodes else float("nan")


def figures(seed_dir, solved_above):
    evals = rows(os.path.join(seed_dir, "evals.csv"))
    episodes = rows(os.path.join(seed_dir, "episodes.csv"))
    if not evals:
        return None
    last_stage = max(int(r["stage"]) for r in evals)
    evals = [r for r in evals if int(r["stage"]) == last_stage]
    ok = [float(r["success"]) > solved_above for r in evals]
    steps = [int(r["env_steps"]) for r in evals]
    first = next((i for i, s in enumerate(ok) if s), None)
    held = next((i for i in range(9, len(ok)) if sum(ok[i - 9 : i + 1]) >= 8), None)
    scripted = 0
    for line in open(os.path.join(seed_dir, "events.jsonl")):
        e = json.loads(line)
        if e.get("event") == "demonstrations":
            scripted += int(e["steps"])
    scripted += sum(int(r.get("start_step") or 0) for r in episodes)
    total = int(episodes[-1]["env_steps"]) if episodes else 0
    at = lambda i: (steps[i], elapsed_at(episodes, steps[i])) if i is not None else None
    return {
        "evals": len(ok),
        "first": at(first),
        "held": at(held),
        "last10": sum(ok[-10:]),
        "total_steps": total,
        "scripted_steps": scripted,
        "wall_s": float(episodes[-1]["elapsed_s"]) if episodes else float("nan"),
    }


def blocks(seed_dir, solved_above):
    """The last stage's evaluations and training episodes, block by block."""
    evals = rows(os.path.join(seed_dir, "evals.csv"))
    if not evals:
        return None
    stage = max(int(r["stage"]) for r in evals)
    success = [float(r["success"]) for r in evals if int(r["stage"]) == stage]
    episodes = [
        float(r["success"])
        for r in rows(os.path.join(seed_dir, "episodes.csv"))
        if int(r["stage"]) == stage
    ]
    ok = [x > solved_above for x in success]
    per = lambda xs, n, f: " ".join(f(xs[i : i + n]) for i in range(0, len(xs), n))
    last = success[-10:]
    return {
        "solved": f"{sum(ok)} of {len(ok)} (best {max(success):.2f})",
        "blocks": per(ok, 10, lambda b: str(sum(b))),
        "last10": sum(ok[-10:]),
        "last10_mean": sum(last) / len(last),
        "training": per(episodes, 100, lambda b: f"{sum(b) / len(b):.2f}"),
    }


def fmt_at(x):
    if x is None:
        return "—"
    steps, secs = x
    return f"{steps:,} ({secs / 60:.1f} min)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--solved", type=float, default=0.9, help="solved above (default 0.9)")
    ap.add_argument("--blocks", action="store_true", help="the last stage's course, block by block")
    args = ap.parse_args()
    if args.blocks:
        print("| run | seed | last stage's evals solved | per block of 10 | last 10 | mean success, last 10 evals | training, mean success per 100 episodes |")
        print("|---|---|---|---|---|---|---|")
        for run in args.runs:
            for seed, d in seed_dirs(run):
                b = blocks(d, args.solved)
                if b is not None:
                    print(
                        f"| {os.path.basename(run.rstrip('/'))} | {seed} | {b['solved']} | {b['blocks']} "
                        f"| {b['last10']} | {b['last10_mean']:.2f} | {b['training']} |"
                    )
        return 0
    print("| run | seed | first solved eval: steps (wall) | 8 of 10 held: steps (wall) | last 10 solved | steps in all (scripted) | wall |")
    print("|---|---|---|---|---|---|---|")
    for run in args.runs:
        for seed, d in seed_dirs(run):
            f = figures(d, args.solved)
            if f is None:
                continue
            print(
                f"| {os.path.basename(run.rstrip('/'))} | {seed} | {fmt_at(f['first'])} | {fmt_at(f['held'])} "
                f"| {f['last10']}/10 | {f['total_steps']:,} ({f['scripted_steps']:,}) | {f['wall_s'] / 60:.1f} min |"
            )


if __name__ == "__main__":
    sys.exit(main())
