"""Bad input raises a Python exception with the library's words, never a crash; a vector
step releases the GIL."""

import threading
import time

import gymnasium
import numpy as np
import pytest

import kcac
from kcac import _kcac


@pytest.fixture(scope="module")
def plan():
    return kcac.shipped_plan("reduced")


def test_unknown_task_names_the_tasks(plan):
    with pytest.raises(kcac.EnvError, match=r"the plan has no task `nope` \(tasks: .*reach_r"):
        kcac.make_env(plan, "nope")
    with pytest.raises(kcac.EnvError, match="no task `nope`"):
        kcac.make_vec_env(plan, "nope", num_envs=2)


def test_bad_actions_raise(plan):
    env = kcac.make_env(plan, "reach_r", seed=0)
    env.reset()
    with pytest.raises(ValueError, match=r"action has shape \(3,\), the environment expects \(9,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((9, 1)))
    bad = np.zeros(9, np.float32)
    bad[4] = np.nan
    with pytest.raises(kcac.EnvError, match="action entry 4 is not finite"):
        env.step(bad)
    with pytest.raises((ValueError, TypeError)):
        env.step(["a"] * 9)
    # float64 and lists are converted; the episode goes on.
    env.step([0.0] * 9)
    env.step(np.zeros(9, np.float64))


def test_bad_vector_input_raises(plan):
    vec = kcac.make_vec_env(plan, "reach_r", num_envs=2, seed=0)
    with pytest.raises(kcac.EnvError, match="outside a running episode"):
        vec.step(np.zeros((2, 9), np.float32))
    vec.reset()
    with pytest.raises(ValueError, match=r"action has shape \(3, 9\)"):
        vec.step(np.zeros((3, 9), np.float32))
    a = np.zeros((2, 9), np.float32)
    a[1, 0] = np.inf
    with pytest.raises(kcac.EnvError, match="environment 1: action entry 0 is not finite"):
        vec.step(a)
    with pytest.raises(ValueError, match="seeds"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError):
        kcac.make_vec_env(plan, "reach_r", num_envs=0)
    with pytest.raises((ValueError, gymnasium.error.Error), match="[Ss]eed"):
        kcac.make_env(plan, "reach_r").reset(seed=-1)


def test_bad_plan_arguments_raise():
    with pytest.raises(TypeError):
        kcac.make_env(42, "reach_r")
    with pytest.raises(kcac.CheckError):
        kcac.make_env("python/tests/data/bad.kcac", "reach_r")
    with pytest.raises(ValueError):
        kcac.make_env(kcac.shipped_plan("reduced"), "reach_r", render_mode="human")
    with pytest.raises(ValueError):
        kcac.shipped_plan("nope")


def test_vector_step_releases_the_gil(plan):
    # Many worlds of the paper's 250 Hz scene make one step call long. While the stepping
    # thread is inside it, this thread keeps running Python and sees the step in flight:
    # with the GIL held it could never observe a non-zero count.
    vec = kcac.make_vec_env(kcac.shipped_plan("paper"), "stack", num_envs=16, threads=1, seed=0)
    vec.reset()
    a = np.zeros((16, 9), np.float32)
    stop = threading.Event()

    def stepper():
        while not stop.is_set():
            vec.step(a)

    t = threading.Thread(target=stepper)
    t.start()
    seen, deadline = 0, time.monotonic() + 60
    try:
        while seen < 3 and time.monotonic() < deadline:
            if _kcac.steps_in_flight() > 0:
                seen += 1
                time.sleep(0.001)
    finally:
        stop.set()
        t.join()
    assert seen >= 3, "never ran Python while a vector step was in Rust"


def test_threads_step_worlds_in_parallel_and_alike(plan):
    a = np.random.default_rng(1).uniform(-1, 1, (4, 9)).astype(np.float32)
    outs = []
    for threads in (1, 4):
        vec = kcac.make_vec_env(plan, "reach_r", num_envs=4, threads=threads, seed=5, copy=True)
        assert vec.threads == threads
        vec.reset()
        outs.append([vec.step(a)[0] for _ in range(5)])
    for x, y in zip(*outs):
        assert x.tobytes() == y.tobytes()
