"""kcac from Python: the kcacc compiler, plan tasks as gymnasium environments, curricula
for any learner (docs/python.md). Every behaviour is the Rust library's (``kcac._kcac``).

    >>> import kcac
    >>> plan = kcac.compile("curricula/quickstart.kcac")
    >>> env = kcac.make_env(plan, "reach_r", seed=0)
"""

from ._kcac import CheckError, Diagnostic, EnvError
from .compiler import Plan, check, compile, similarity
from .envs import TaskEnv, VecTaskEnv, make_env, make_vec_env, shipped_plan, register_envs
from .curriculum import Curriculum, StageEnd

__all__ = [
    "CheckError",
    "Curriculum",
    "Diagnostic",
    "EnvError",
    "Plan",
    "StageEnd",
    "TaskEnv",
    "VecTaskEnv",
    "check",
    "compile",
    "make_env",
    "make_vec_env",
    "register_envs",
    "shipped_plan",
    "similarity",
]

register_envs()
