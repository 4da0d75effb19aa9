"""Plan tasks as gymnasium environments: one world (:class:`TaskEnv`) or N worlds stepped
together in Rust threads with the GIL released (:class:`VecTaskEnv`)."""

import numpy as np
import gymnasium
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _kcac
from .compiler import Plan, as_plan

OBS_DIM = _kcac.OBS_DIM
ACT_DIM = _kcac.ACT_DIM
_SEED_LIMIT = 2**64


def _observation_space():
    # The observation is normalised to [-1, 1] except the `type` entries (1 and 20) and
    # velocities, which the benchmark leaves unclipped: no finite bound holds.
    return spaces.Box(-np.inf, np.inf, shape=(OBS_DIM,), dtype=np.float32)


def _action_space():
    return spaces.Box(-1.0, 1.0, shape=(ACT_DIM,), dtype=np.float32)


def _seed(seed):
    seed = int(seed)
    if not 0 <= seed < _SEED_LIMIT:
        raise ValueError(f"a reset seed must be in [0, 2**64), got {seed}")
    return seed


def _describe(env, native, plan, task, seed, render_mode, view_size):
    """What a single and a vector environment both say about their task and scene."""
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode {render_mode!r}: kcac environments draw `rgb_array` frames")
    env.plan, env.task, env._env = plan, task, native
    env.render_mode = render_mode
    env.view_size = tuple(view_size)
    env.control_dt = native.control_dt()
    env.metadata = dict(env.metadata, render_fps=round(1.0 / env.control_dt))
    env.action_mode = native.action_mode()
    env.component_names = native.component_names()
    env.episode_steps = native.episode_steps()
    env._first_seed = None if seed is None else _seed(seed)


def _action(action, shape):
    a = np.asarray(action, dtype=np.float32)
    if a.shape != shape:
        raise ValueError(f"action has shape {a.shape}, the environment expects {shape}")
    return np.ascontiguousarray(a)


class TaskEnv(gymnasium.Env):
    """One task of a plan on kcacc's TriFinger simulator, exactly as ``kcacc run`` and
    ``kcacc sim`` step it.

    - observation: the 84-D vector (docs/simulator.md), float32;
    - action: 9 numbers in [-1, 1] in the scene's action mode (``action_mode``);
    - reward: the task's reward program; ``info`` has every component's share by name, the
      ``success`` value, and at the episode's last step ``episode_return``,
      ``episode_success`` (as the task's success metric reduces it) and ``episode_steps``;
    - ``truncated`` at the task's episode length (``terminated`` as the task says: never,
      for the shipped tasks);
    - ``render_mode="rgb_array"``: the frame ``kcacc render`` draws of the current step.

    ``reset(seed=s)`` is ``kcacc sim --seed s``'s set-up; a reset without a seed continues
    the seed's chain of episodes (the runner's episode seeds), so it is reproducible too.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, plan, task, seed=None, render_mode=None, view_size=(320, 240), curriculum=None):
        plan = as_plan(plan, curriculum)
        native = _kcac.NativeEnv(plan._native, task)
        _describe(self, native, plan, task, seed, render_mode, view_size)
        self.observation_space = _observation_space()
        self.action_space = _action_space()
        self._chain = None  # (seed, episode) of the running episode

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is None and self._chain is None and self._first_seed is not None:
            seed = self._first_seed
        if seed is not None:
            self._chain = (_seed(seed), 1)
        elif self._chain is None:
            self._chain = (int(self.np_random.integers(0, 2**63)), 1)
        else:
            self._chain = (self._chain[0], self._chain[1] + 1)
        obs = np.empty(OBS_DIM, dtype=np.float32)
        self._env.reset(self._chain[0], obs, self._chain[1])
        return obs, {}

    def step(self, action):
        a = _action(action, (ACT_DIM,))
        obs = np.empty(OBS_DIM, dtype=np.float32)
        reward, terminated, truncated, info = self._env.step(a, obs)
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._env.render(*self.view_size)
        return None

    def state(self):
        """The simulator's state after the last step, in float64 (the trace's fields)."""
        return self._env.state()


class VecTaskEnv(VectorEnv):
    """N worlds of one task as a gymnasium vector environment (next-step autoreset, like
    gymnasium's own). One ``step`` steps every world in Rust threads with the GIL released,
    writing observations, rewards, flags, success values and reward components straight into
    numpy arrays: nothing is copied per step. The arrays returned are reused every other step
    (two sets, so a step's outputs stay valid through the next step); ``copy=True`` returns
    fresh copies instead.

    ``info``: each reward component's share (an array per name), ``success``, and
    ``episode_return``/``episode_success`` where an episode ended (masked by
    ``_episode_return``/``_episode_success``, gymnasium's convention).
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, plan, task, num_envs, seed=None, render_mode=None, threads=0, copy=False,
                 view_size=(320, 240), curriculum=None):
        plan = as_plan(plan, curriculum)
        num_envs = int(num_envs)
        native = _kcac.NativeVecEnv(plan._native, task, num_envs, int(threads))
        _describe(self, native, plan, task, seed, render_mode, view_size)
        self.num_envs = num_envs
        self.single_observation_space = _observation_space()
        self.single_action_space = _action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.copy = copy
        self._reset_once = False
        n, c = num_envs, len(self.component_names)
        self._sets = [self._buffers(n, c) for _ in range(2)]
        self._turn = 0
        self._actions = np.zeros((n, ACT_DIM), dtype=np.float32)

    @staticmethod
    def _buffers(n, c):
        b = {
            "obs": np.zeros((n, OBS_DIM), dtype=np.float32),
            "rewards": np.zeros(n, dtype=np.float64),
            "terminated": np.zeros(n, dtype=np.bool_),
            "truncated": np.zeros(n, dtype=np.bool_),
            "success": np.zeros(n, dtype=np.float64),
            "contributions": np.zeros((n, c), dtype=np.float64),
            "reset": np.zeros(n, dtype=np.bool_),
            "ep_return": np.zeros(n, dtype=np.float64),
            "ep_success": np.zeros(n, dtype=np.float64),
            "done": np.zeros(n, dtype=np.bool_),
        }
        return b

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        if seed is None and not self._reset_once and self._first_seed is not None:
            seed = self._first_seed
        b = self._sets[self._turn]
        if seed is None and self._reset_once:
            self._env.reset_next(b["obs"])
        else:
            if seed is None:
                base = int(self.np_random.integers(0, 2**63))
                seeds = [base + i for i in range(self.num_envs)]
            elif isinstance(seed, (int, np.integer)):
                seeds = [int(seed) + i for i in range(self.num_envs)]
            else:
                seeds = list(seed)
                if len(seeds) != self.num_envs:
                    raise ValueError(f"{len(seeds)} seeds for {self.num_envs} environments")
            seeds = np.array([_seed(s) for s in seeds], dtype=np.uint64)
            self._env.reset(seeds, b["obs"])
        self._reset_once = True
        obs = b["obs"].copy() if self.copy else b["obs"]
        self._turn ^= 1
        return obs, {}

    def step(self, actions):
        a = _action(actions, (self.num_envs, ACT_DIM))
        b = self._sets[self._turn]
        self._env.step(a, b["obs"], b["rewards"], b["terminated"], b["truncated"], b["success"],
                       b["contributions"], b["reset"], b["ep_return"], b["ep_success"])
        self._turn ^= 1
        np.logical_or(b["terminated"], b["truncated"], out=b["done"])
        info = {"success": b["success"]}
        for j, name in enumerate(self.component_names):
            info[name] = b["contributions"][:, j]
        info["episode_return"] = b["ep_return"]
        info["_episode_return"] = b["done"]
        info["episode_success"] = b["ep_success"]
        info["_episode_success"] = b["done"]
        out = (b["obs"], b["rewards"], b["terminated"], b["truncated"])
        if self.copy:
            out = tuple(x.copy() for x in out)
            info = {k: v.copy() for k, v in info.items()}
        return (*out, info)

    def render(self):
        if self.render_mode == "rgb_array":
            return tuple(self._env.render(i, *self.view_size) for i in range(self.num_envs))
        return None

    @property
    def threads(self):
        return self._env.threads


def make_env(plan_or_path, task, seed=None, render_mode=None, **kwargs):
    """A :class:`TaskEnv` of ``task`` in a plan, or in a ``.kcac`` / plan ``.json`` file
    (``curriculum=`` picks one of several)."""
    return TaskEnv(plan_or_path, task, seed=seed, render_mode=render_mode, **kwargs)


def make_vec_env(plan_or_path, task, num_envs, seed=None, render_mode=None, **kwargs):
    """A :class:`VecTaskEnv` of ``num_envs`` worlds of ``task`` (``threads=0``: one thread
    per core; ``copy=True``: return copies of the output arrays)."""
    return VecTaskEnv(plan_or_path, task, num_envs, seed=seed, render_mode=render_mode, **kwargs)


_SHIPPED = {}


def shipped_plan(name):
    """The plan of a shipped curriculum file compiled into the package: ``"paper"`` (the
    paper's scene and tasks) or ``"reduced"`` (the reduced profile's scene, with its ``_r``
    tasks)."""
    if name not in _SHIPPED:
        _SHIPPED[name] = Plan(_kcac.shipped_plan(name))
    return _SHIPPED[name]


def _shipped_env(shipped, task, **kwargs):
    return TaskEnv(shipped_plan(shipped), task, **kwargs)


def _shipped_vec_env(shipped, task, num_envs=1, **kwargs):
    return VecTaskEnv(shipped_plan(shipped), task, num_envs, **kwargs)


def shipped_tasks():
    """``{gymnasium id: (shipped file, task)}``: every task of ``paper.kcac`` in the paper's
    scene, and the reduced profile's ``_r`` tasks in its scene."""
    ids = {}
    paper = shipped_plan("paper").tasks
    for t in paper:
        ids[f"kcac/{t}-v0"] = ("paper", t)
    for t in shipped_plan("reduced").tasks:
        if t not in paper:
            ids[f"kcac/{t}-v0"] = ("reduced", t)
    return ids


def register_envs():
    """Register the shipped tasks with gymnasium: ``gymnasium.make("kcac/reach_r-v0")``,
    ``gymnasium.make_vec("kcac/reach_r-v0", num_envs=8)`` (a :class:`VecTaskEnv`)."""
    for env_id, (shipped, task) in shipped_tasks().items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="kcac.envs:_shipped_env",
            vector_entry_point="kcac.envs:_shipped_vec_env",
            kwargs={"shipped": shipped, "task": task},
        )
