#!/usr/bin/env python3
"""Pick's deterministic evaluations against total environment steps (every stage counted),
one line per seed, for runs whose last stage is a pick task (docs/results.md, section 3d).
The evaluation's value is pick's success, block_2's overlap with goal_2 at the last step;
above 0.9 is solved. Evaluations of earlier stages (lift) are drawn as a flat 0 band.
Needs matplotlib.

    python scripts/pick_plot.py OUT.png runs/shaped/lift_pick runs/shaped/pick_place_long ...
"""
import csv
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    out, runs = sys.argv[1], sys.argv[2:]
    fig, axes = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 3.4), sharey=True, squeeze=False)
    for ax, run in zip(axes[0], runs):
        for f in sorted(glob.glob(os.path.join(run, "seed_*", "evals.csv"))):
            rows = list(csv.DictReader(open(f)))
            target = rows[-1]["task"]
            pick = [r for r in rows if r["task"] == target]
            xs = [int(r["env_steps"]) / 1000 for r in pick]
            ys = [float(r["success"]) for r in pick]
            seed = f.split(os.sep)[-2].removeprefix("seed_")
            ax.plot(xs, ys, lw=0.9, label=f"seed {seed}")
            start = int(pick[0]["env_steps"]) - 1500 if pick else 0
            if start > 0:
                ax.axvspan(0, start / 1000, color="0.92", lw=0)
        ax.axhline(0.9, color="k", lw=0.6, ls="--")
        ax.set_title(os.path.basename(run.rstrip("/")), fontsize=10)
        ax.set_xlabel("environment steps, all stages (thousands)")
        ax.set_xlim(0, None)
        ax.legend(fontsize=7, loc="upper left")
    axes[0][0].set_ylabel("pick evaluation: overlap with goal_2")
    fig.tight_layout()
    fig.savefig(out, dpi=90)


if __name__ == "__main__":
    main()
