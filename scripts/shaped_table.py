#!/usr/bin/env python3
"""Per-arm figures of shaped-reward runs (curricula/shaped.kcac), as docs/results.md reports them.

For each run directory and seed: deterministic evaluations solved (of all) and the first
solved one's env steps, training episodes solved, and two shares read off the reward's
per-episode sums with the weights the run's own plan.json gives them:
- grasped: the share of the episode's steps with the grasp bonus paid
  (r_bonus / (w_bonus * reward_scale * steps)), so 1.0 = grasped at every step;
- height: the episode's mean of the height, rise or placing component over its steps (paid only
  while grasped in the gated tasks), 1.0 = held at goal_2 for the whole episode.
Both are the mean of the last 50 training episodes, and the height share's best episode.
Scripted-start episodes count only their learner steps (as the logs do).

    scripts/shaped_table.py runs/shaped/lift_height runs/shaped/lift_shaped ...
    scripts/shaped_table.py --pick runs/shaped/pick_place_long ...

With --pick, the pick layout: grasped, rise (share of goal_2's height, while grasped), near
(the nearness term's share: `near` or `near5`, 1.0 = on goal_2 for the whole episode), and
the evaluations' final overlap with goal_2 (pick's success value): the best and the mean of
the last 10. The columns of a stage are its own task's (a curriculum's last stage).
"""
import json
import os
import sys

from seed_logs import seed_logs

SHAPING = ("height", "rise", "place")
NEARNESS = ("near", "near5")


def weights(reward, out):
    """Component -> weight, over every branch of the reward's gates."""
    for item in reward:
        if item["kind"] == "term":
            out[item["component"]] = item["weight"]
        else:
            weights(item["then"], out)
            weights(item.get("otherwise", []), out)
    return out


def share(row, component, w, scale):
    value = float(row.get("r_" + component) or 0)
    return value / (w * scale * int(row["steps"])) if w else 0.0


def pick_table(runs):
    print("| arm | seed | pick evals solved | first solved eval (steps) | grasped, last 50 "
          "| rise, last 50 | near, last 50 | best eval overlap | mean overlap, last 10 evals |")
    print("|---|---|---|---|---|---|---|---|---|")
    for run in runs:
        plan = json.load(open(os.path.join(run, "plan.json")))
        tasks = {t["name"]: t for t in plan["tasks"]}
        for seed, eps, evs in seed_logs(run):
            name = eps[-1]["task"]
            task = tasks[name]
            w = weights(task["reward"], {})
            scale = task["reward_scale"]
            eps = [r for r in eps if r["task"] == name]
            evs = [r for r in evs if r["task"] == name]
            near = next((c for c in NEARNESS if c in w), None)
            solved = [r for r in evs if float(r["success"]) > 0.9]
            first = solved[0]["env_steps"] if solved else "—"
            last = eps[-50:]
            mean = lambda c: sum(share(r, c, w.get(c), scale) for r in last) / len(last)
            overlap = [float(r["success"]) for r in evs]
            arm = os.path.basename(run.rstrip("/"))
            if len(plan["stages"]) > 1:
                arm += f" ({name})"
            print(f"| {arm} | {seed} | {len(solved)} of {len(evs)} | {first} "
                  f"| {mean('bonus'):.2f} | {mean('rise'):.3f} | {mean(near) if near else 0:.3f} "
                  f"| {max(overlap):.2f} | {sum(overlap[-10:]) / len(overlap[-10:]):.2f} |")


def main():
    if sys.argv[1:2] == ["--pick"]:
        return pick_table(sys.argv[2:])
    print("| arm | seed | evals solved | first solved eval (steps) | training episodes solved "
          "| grasped, last 50 | height, last 50 | best height |")
    print("|---|---|---|---|---|---|---|---|")
    for run in sys.argv[1:]:
        plan = json.load(open(os.path.join(run, "plan.json")))
        tasks = {t["name"]: t for t in plan["tasks"]}
        for seed, eps, evs in seed_logs(run):
            task = tasks[eps[-1]["task"]]
            w = weights(task["reward"], {})
            scale = task["reward_scale"]
            shaping = next((c for c in SHAPING if c in w), None)
            solved = [r for r in evs if float(r["success"]) > 0.9]
            first = solved[0]["env_steps"] if solved else "—"
            last = eps[-50:]
            grasped = sum(share(r, "bonus", w.get("bonus"), scale) for r in last) / len(last)
            heights = [share(r, shaping, w.get(shaping), scale) for r in eps] if shaping else [0.0]
            height = sum(heights[-50:]) / len(heights[-50:])
            train = sum(float(r["success"]) > 0.9 for r in eps)
            arm = os.path.basename(run.rstrip("/"))
            print(f"| {arm} | {seed} | {len(solved)} of {len(evs)} | {first} | {train} of {len(eps)} "
                  f"| {grasped:.2f} | {height:.3f} | {max(heights):.3f} |")


if __name__ == "__main__":
    main()
