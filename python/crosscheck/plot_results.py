"""Success curves of the learner cross-check side by side (docs/python.md): for each
results.json that sb3_vs_kcacc.py wrote, each learner's training success per episode in
windows of its window size, mean over the seeds, one panel per task. Needs matplotlib.

    python python/crosscheck/plot_results.py OUT.png python/crosscheck/results/xc_*_results.json
"""

import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def windows(run, budget, width):
    out = []
    for lo in range(0, budget, width):
        xs = [s for st, s in zip(run["steps"], run["success"]) if lo < st <= lo + width]
        out.append(sum(x > 0.9 for x in xs) / len(xs) if xs else None)
    return out


def main():
    out, files = sys.argv[1], sys.argv[2:]
    runs = []
    for f in files:
        d = json.load(open(f))
        for name, r in d["runs"].items():
            runs.append((name, r, d["window_steps"]))
    fig, axes = plt.subplots(1, len(runs), figsize=(4.4 * len(runs), 3.2), squeeze=False)
    for ax, (name, r, width) in zip(axes[0], runs):
        for learner, style in (("kcacc", "-"), ("sb3", "--")):
            per_seed = [windows(v, r["budget"], width) for v in r[learner].values()]
            xs, ys = [], []
            for w in range(len(per_seed[0])):
                vals = [p[w] for p in per_seed if p[w] is not None]
                if vals:
                    xs.append((w + 1) * width / 1000)
                    ys.append(sum(vals) / len(vals))
            label = {"kcacc": "kcacc SAC", "sb3": "SB3 SAC (through kcac)"}[learner]
            ax.plot(xs, ys, style, lw=1.3, label=f"{label}, {len(per_seed)} seeds")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("environment steps (thousands)")
        ax.set_ylim(0, 1)
        ax.legend(fontsize=7, loc="upper left")
    axes[0][0].set_ylabel("training episodes solved")
    fig.tight_layout()
    fig.savefig(out, dpi=90)


if __name__ == "__main__":
    main()
