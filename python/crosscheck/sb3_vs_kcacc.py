"""The learner cross-check: Stable-Baselines3's SAC trained through the Python bindings
against kcacc's own SAC, same task, budget, seeds and the reduced profile's parameters
(curricula/reduced_base.kcac `params reduced`), success curves side by side.

    python python/crosscheck/sb3_vs_kcacc.py --kcacc target/release/kcacc --out xc/ \
        [--curricula xc_reach,xc_grasp] [--seeds 0,1] [--jobs 2]

Not in CI (torch is large). Needs torch and stable-baselines3 (>= 2.6 for n-step returns)
in the environment running it, with `kcac` installed (`pip install ./python`). For each
curriculum of crosscheck.kcac and each seed: `kcacc run` (its episodes.csv), then SB3 SAC on
`kcac.Curriculum(plan).make_env(seed=...)` with `kcac.sb3.CurriculumCallback` (the same
stage, so the same number of episodes). Writes OUT/results.json and OUT/table.md: the
training success (each episode's success as the task reduces it) in windows of 2,500
environment steps, mean over seeds, per learner.
"""

import argparse
import csv
import json
import os
import pathlib
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor

HERE = pathlib.Path(__file__).resolve().parent
FILE = HERE / "crosscheck.kcac"
WINDOW = 2500


def kcacc_run(kcacc, curriculum, seed, out):
    d = out / f"kcacc_{curriculum}_s{seed}"
    t0 = time.perf_counter()
    subprocess.run([kcacc, "run", str(FILE), "-c", curriculum, "--seed", str(seed), "--out", str(d),
                    "--force", "-q"], check=True, env=dict(os.environ, CANDLE_NUM_THREADS="1", RAYON_NUM_THREADS="1"))
    wall = time.perf_counter() - t0
    rows = list(csv.DictReader(open(d / f"seed_{seed}" / "episodes.csv")))
    return {"steps": [int(r["env_steps"]) for r in rows], "success": [float(r["success"]) for r in rows],
            "wall_s": wall}


def sb3_run(curriculum, seed):
    import numpy as np
    import torch
    from stable_baselines3 import SAC

    import kcac
    import kcac.sb3

    torch.set_num_threads(1)
    cur = kcac.Curriculum(kcac.compile(FILE, curriculum))
    p = cur.params
    kwargs = dict(
        learning_rate=float(p["learning_rate"]), tau=float(p["tau"]), gamma=float(p["gamma"]),
        batch_size=int(p["batch_size"]), buffer_size=int(p["buffer_size"]),
        learning_starts=int(p["learning_starts"]), train_freq=int(p["train_freq"]),
        gradient_steps=int(p["gradient_steps"]), ent_coef="auto", target_entropy="auto",
        policy_kwargs=dict(net_arch=list(p["hidden"])), seed=seed, device="cpu", verbose=0,
    )
    n_step = int(p.get("n_step", 1))
    if n_step > 1:
        from stable_baselines3.common.buffers import NStepReplayBuffer
        kwargs.update(replay_buffer_class=NStepReplayBuffer, replay_buffer_kwargs=dict(n_steps=n_step))
    env = cur.make_env(seed=seed)
    model = SAC("MlpPolicy", env, **kwargs)

    class Log(kcac.sb3.CurriculumCallback):
        steps, success = [], []

        def _on_step(self):
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done and "episode_success" in info:
                    Log.steps.append(int(self.num_timesteps))
                    Log.success.append(float(info["episode_success"]))
            return super()._on_step()

    t0 = time.perf_counter()
    model.learn(total_timesteps=cur.max_steps, callback=Log(cur, seed=seed))
    return {"steps": Log.steps, "success": Log.success, "wall_s": time.perf_counter() - t0,
            "episodes": len(Log.steps), "curriculum_done": cur.done, "sb3_n_step": n_step,
            "np": np.__version__}


def windows(run, budget):
    out = []
    for lo in range(0, budget, WINDOW):
        xs = [s for st, s in zip(run["steps"], run["success"]) if lo < st <= lo + WINDOW]
        out.append(sum(xs) / len(xs) if xs else None)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--kcacc", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--curricula", default="xc_reach,xc_grasp")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = [int(s) for s in a.seeds.split(",")]
    import kcac
    results = {"command": " ".join(sys.argv), "window_steps": WINDOW, "runs": {}}
    for c in a.curricula.split(","):
        budget = kcac.Curriculum(kcac.compile(FILE, c)).max_steps
        with ProcessPoolExecutor(a.jobs) as pool:
            kc = {s: pool.submit(kcacc_run, a.kcacc, c, s, out) for s in seeds}
            kc = {s: f.result() for s, f in kc.items()}
            sb = {s: pool.submit(sb3_run, c, s) for s in seeds}
            sb = {s: f.result() for s, f in sb.items()}
        results["runs"][c] = {"budget": budget, "kcacc": kc, "sb3": sb}
        (out / "results.json").write_text(json.dumps(results))
    lines = []
    for c, r in results["runs"].items():
        lines.append(f"**{c}** (training success per episode, mean over seeds {a.seeds}, in windows of {WINDOW:,} steps)\n")
        lines.append("| steps | kcacc SAC | SB3 SAC |")
        lines.append("|---:|---:|---:|")
        per = {k: [windows(r[k][s], r["budget"]) for s in seeds] for k in ("kcacc", "sb3")}
        for w in range(len(per["kcacc"][0])):
            cells = []
            for k in ("kcacc", "sb3"):
                xs = [v[w] for v in per[k] if v[w] is not None]
                cells.append(f"{sum(xs) / len(xs):.2f}" if xs else "–")
            lines.append(f"| {(w + 1) * WINDOW:,} | {cells[0]} | {cells[1]} |")
        walls = {k: [round(r[k][s]["wall_s"]) for s in seeds] for k in ("kcacc", "sb3")}
        lines.append(f"\nwall time per seed (s, {a.jobs} at once): kcacc {walls['kcacc']}, SB3 {walls['sb3']}\n")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
