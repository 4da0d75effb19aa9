"""The environments: gymnasium's checker on every shipped task, bit-identity with `kcacc sim
--trace`, the frames of `kcacc render`, a vector of N against N singles."""

import json
import struct
import zlib

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import kcac
from kcac.envs import shipped_tasks

SHIPPED = sorted(shipped_tasks())


def test_every_shipped_task_is_registered():
    names = {env_id.split("/")[1].rsplit("-", 1)[0] for env_id in SHIPPED}
    assert {"reach", "grasp", "lift", "pick", "stack", "reach_r", "grasp_r", "stack_r"} <= names
    for env_id in SHIPPED:
        assert env_id in gymnasium.registry


@pytest.mark.parametrize("env_id", SHIPPED)
def test_gymnasium_checker_passes(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)
    obs, info = env.reset(seed=1)
    assert obs.shape == (84,) and obs.dtype == np.float32
    obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert isinstance(r, float) and "success" in info
    u = env.unwrapped
    assert set(u.component_names) <= set(info)
    assert u.action_mode in ("joint_positions", "joint_deltas", "tip_positions", "tip_deltas")
    env.close()


def test_episode_ends_as_the_task_says():
    env = kcac.make_env(kcac.shipped_plan("reduced"), "reach_r", seed=0)
    env.reset()
    steps = 0
    while True:
        _, _, term, trunc, info = env.step(np.zeros(9, np.float32))
        steps += 1
        if term or trunc:
            break
        assert "episode_success" not in info
    assert trunc and not term and steps == env.episode_steps == 100
    assert {"episode_return", "episode_success", "episode_steps"} <= set(info)
    with pytest.raises(kcac.EnvError, match="outside a running episode"):
        env.step(np.zeros(9, np.float32))


def _trace(kcacc, tmp_path, file, task, seed, steps):
    path = tmp_path / "t.jsonl"
    kcacc("sim", file, "--task", task, "--policy", "random", "--seed", seed, "--steps", steps, "--trace", path)
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.mark.parametrize("file,task,steps", [
    ("curricula/quickstart.kcac", "reach_r", 100),
    ("curricula/paper.kcac", "stack", 120),
])
def test_bit_identical_to_kcacc_sim_trace(kcacc, tmp_path, file, task, steps):
    records = _trace(kcacc, tmp_path, file, task, 3, steps)
    env = kcac.make_env(file, task)
    obs, _ = env.reset(seed=3)
    for rec in records:
        action = np.array(rec["action"], dtype=np.float32)
        assert action.astype(np.float64).tolist() == rec["action"]
        obs, reward, term, trunc, info = env.step(action)
        want = np.array(rec["observation"], dtype=np.float64).astype(np.float32)
        assert obs.tobytes() == want.tobytes(), f"step {rec['step']}"
        assert reward == rec["reward"]
        assert info["success"] == rec["success"]
        for name, c in rec["contributions"].items():
            assert info[name] == c, (rec["step"], name)
        state = env.state()
        assert state["joint_positions"] == rec["joint_positions"]
        assert state["block_2"] == rec["block_2"]
        assert state["tip_forces"] == rec["tip_forces"]
        assert state["block_contact"] == rec["block_contact"]
    assert len(records) == steps


def _png_pixels(data):
    """Decode the 8-bit indexed PNG `kcacc render --frames` writes into RGB (h, w, 3)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, palette = 8, b"", None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (8, 3)
        elif kind == b"PLTE":
            palette = np.frombuffer(body, np.uint8).reshape(-1, 3)
        elif kind == b"IDAT":
            idat += body
    raw = zlib.decompress(idat)
    rows, prev = [], np.zeros(w, np.int32)
    for y in range(h):
        f, line = raw[y * (w + 1)], np.frombuffer(raw[y * (w + 1) + 1:(y + 1) * (w + 1)], np.uint8).astype(np.int32)
        out = np.zeros(w, np.int32)
        for x in range(w):
            a = out[x - 1] if x else 0
            b, c = prev[x], (prev[x - 1] if x else 0)
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = b
            elif f == 3:
                p = (a + b) // 2
            else:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            out[x] = (line[x] + p) & 255
        rows.append(out)
        prev = out
    return palette[np.array(rows)]


def test_rgb_array_frames_are_kcacc_renders(kcacc, tmp_path):
    steps = 100  # the whole episode: the caption's `step k/N` says N = 100 in both
    stills = tmp_path / "stills"
    kcacc("render", "curricula/quickstart.kcac", "--task", "reach_r", "--policy", "random", "--seed", 4,
          "-o", tmp_path / "e.gif", "--frames", stills, "--size", "96x72", "--stride", 25)
    records = _trace(kcacc, tmp_path, "curricula/quickstart.kcac", "reach_r", 4, steps)
    env = kcac.make_env("curricula/quickstart.kcac", "reach_r", render_mode="rgb_array", view_size=(96, 72))
    env.reset(seed=4)
    compared = 0
    for rec in records:
        env.step(np.array(rec["action"], np.float32))
        png = stills / f"step_{rec['step']:05d}.png"
        if png.exists():
            frame = env.render()
            assert frame.shape == (72, 192, 3) and frame.dtype == np.uint8
            want = _png_pixels(png.read_bytes())
            assert frame.tobytes() == want.tobytes(), f"step {rec['step']}"
            compared += 1
    assert compared >= 5


def test_vector_of_n_equals_n_singles():
    plan = kcac.shipped_plan("reduced")
    n, steps = 3, 230  # past two episode ends (100 steps each): autoreset is exercised
    vec = kcac.make_vec_env(plan, "reach_r", num_envs=n, threads=2)
    singles = [kcac.make_env(plan, "reach_r") for _ in range(n)]
    vobs, _ = vec.reset(seed=7)
    sobs = [e.reset(seed=7 + i)[0] for i, e in enumerate(singles)]
    assert vobs.tobytes() == np.stack(sobs).tobytes()
    rng = np.random.default_rng(0)
    done = [False] * n
    ended = 0
    for t in range(steps):
        actions = rng.uniform(-1, 1, (n, 9)).astype(np.float32)
        vobs, vr, vterm, vtrunc, vinfo = vec.step(actions)
        for i, e in enumerate(singles):
            if done[i]:
                o, _ = e.reset()
                r, term, trunc, info = 0.0, False, False, None
            else:
                o, r, term, trunc, info = e.step(actions[i])
            assert vobs[i].tobytes() == o.tobytes(), (t, i)
            assert vr[i] == r and vterm[i] == term and vtrunc[i] == trunc
            if info is not None:
                assert vinfo["success"][i] == info["success"]
                for name in e.component_names:
                    assert vinfo[name][i] == info[name]
                if trunc:
                    assert vinfo["_episode_return"][i]
                    assert vinfo["episode_return"][i] == info["episode_return"]
                    assert vinfo["episode_success"][i] == info["episode_success"]
                    ended += 1
            done[i] = term or trunc
    assert ended == 2 * n


def test_vector_outputs_are_not_copied_per_step():
    vec = kcac.make_vec_env(kcac.shipped_plan("reduced"), "reach_r", num_envs=2, seed=0)
    o0, _ = vec.reset()
    a = np.zeros((2, 9), np.float32)
    o1, r1, *_ = vec.step(a)
    o2, r2, *_ = vec.step(a)
    o3, r3, *_ = vec.step(a)
    # Two sets of arrays, alternating: step t's outputs stay valid through step t + 1.
    assert o3 is o1 and r3 is r1 and o2 is not o1 and o2 is o0
    copied = kcac.make_vec_env(kcac.shipped_plan("reduced"), "reach_r", num_envs=2, seed=0, copy=True)
    copied.reset()
    assert copied.step(a)[0] is not copied.step(a)[0]


def test_gymnasium_make_vec_gives_the_rust_vector():
    vec = gymnasium.make_vec("kcac/reach_r-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(vec.unwrapped, kcac.VecTaskEnv)
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (2, 84)
