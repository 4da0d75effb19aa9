"""Environment steps per second from Python: one kcac.TaskEnv stepped in a Python loop,
and kcac.VecTaskEnv with N worlds stepped in Rust threads (docs/python.md, "Speed").

    python python/bench/steps.py [--task stack] [--file paper] [--steps 3000] [--repeats 3]
                                 [--vec 8,16] [--threads 0]

Uniform random actions in [-1, 1] drawn before timing; resets at episode ends are inside
the timing, as in ../shared/bench/causalworld_steps.py, which measures CausalWorld the same
way (stacking2, random actions, resets counted). Median of REPEATS, each in a fresh env;
steps per wall-clock second and per CPU-second of this process (all its threads), since a
shared machine's wall clock says as much about the other processes as about this one.
Run it with the extension built in release (`pip install ./python`): the dev build that CI
uses is several times slower.
"""

import argparse
import os
import statistics
import time

import numpy as np

import kcac


def single(plan, task, steps, seed):
    env = kcac.make_env(plan, task, seed=seed)
    acts = np.random.default_rng(seed).uniform(-1, 1, (steps, 9)).astype(np.float32)
    env.reset()
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(steps):
        _, _, term, trunc, _ = env.step(acts[i])
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def vector(plan, task, n, steps, seed, threads):
    vec = kcac.make_vec_env(plan, task, num_envs=n, seed=seed, threads=threads)
    rounds = max(1, steps // n)
    acts = np.random.default_rng(seed).uniform(-1, 1, (rounds, n, 9)).astype(np.float32)
    vec.reset()
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(rounds):
        vec.step(acts[i])
    return rounds * n / (time.perf_counter() - t0), rounds * n / (time.process_time() - c0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--file", default="paper", help="shipped plan (paper, reduced) or a .kcac/.json path")
    ap.add_argument("--task", default="stack")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--vec", default="8,16")
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    plan = kcac.shipped_plan(a.file) if a.file in ("paper", "reduced") else kcac.compile(a.file)
    env = kcac.make_env(plan, a.task)
    print(f"kcac {a.file} {a.task}: control dt {env.control_dt * 1000:.1f} ms, action {env.action_mode}, "
          f"episode {env.episode_steps} steps, {os.cpu_count()} CPUs")
    def show(what, runs):
        wall, cpu = [w for w, _ in runs], [c for _, c in runs]
        print(f"{what}: {statistics.median(wall):,.0f} steps/s wall, {statistics.median(cpu):,.0f} per CPU-second "
              f"(wall runs: {', '.join(f'{x:,.0f}' for x in wall)})")

    show("single env (Python loop)", [single(plan, a.task, a.steps, r) for r in range(a.repeats)])
    for n in [int(x) for x in a.vec.split(",") if x]:
        threads = kcac.make_vec_env(plan, a.task, num_envs=n, threads=a.threads).threads
        show(f"vector N={n} ({threads} threads)", [vector(plan, a.task, n, a.steps, r, a.threads) for r in range(a.repeats)])


if __name__ == "__main__":
    main()
