"""The compiler's front doors: ``check``, ``compile``, ``similarity`` and the plan."""

import json
import os

from . import _kcac
from ._kcac import CheckError


class Plan:
    """A compiled plan (what ``kcacc plan`` writes), read-only.

    ``json`` is the byte-stable plan text, ``data`` the same parsed, ``stages`` and ``tasks``
    its parts, ``explain()`` what ``kcacc explain`` prints.
    """

    def __init__(self, native):
        self._native = native
        self._data = None

    @classmethod
    def from_json(cls, text, file="<plan>"):
        """A plan from its JSON text, validated as ``kcacc run`` validates a plan file."""
        return cls(_kcac.plan_from_json(text, file))

    @property
    def json(self):
        return self._native.json()

    @property
    def data(self):
        if self._data is None:
            self._data = json.loads(self._native.json())
        return self._data

    @property
    def curriculum(self):
        return self._native.curriculum

    @property
    def stages(self):
        """Each stage: ``task``, ``transition``, ``max_episodes``, ``max_steps``, ``params``,
        ``transfer``, ``provenance`` (docs/plan.md)."""
        return self.data["stages"]

    @property
    def tasks(self):
        """The plan's task names."""
        return self._native.task_names()

    def task(self, name):
        """A task's entry of the plan (reward, success, placements, episode length)."""
        for t in self.data["tasks"]:
            if t["name"] == name:
                return t
        raise KeyError(f"the plan has no task `{name}` (tasks: {', '.join(self.tasks)})")

    def explain(self):
        return self._native.explain()

    def __repr__(self):
        return f"<kcac.Plan curriculum={self.curriculum!r} stages={len(self.stages)} tasks={len(self.tasks)}>"


def check(path):
    """``kcacc check PATH``: every diagnostic (errors and warnings) as ``kcac.Diagnostic``
    objects (code, severity, message, file, line, column, help; ``str()`` is the box the
    CLI prints). An unreadable file raises ``kcac.CheckError``."""
    return _kcac.check(os.fspath(path))


def compile(path, curriculum=None):
    """``kcacc plan PATH [-c CURRICULUM]``: a ``.kcac`` file compiled (or a plan ``.json``
    loaded and validated) into a :class:`Plan`. Errors raise ``kcac.CheckError`` whose text
    is the rendered diagnostics the CLI prints."""
    return Plan(_kcac.compile(os.fspath(path), curriculum))


def similarity(path, a, b, metric="cosine"):
    """The similarity of tasks ``a`` and ``b`` in a ``.kcac`` file or plan (``kcacc
    similarity``): ``cosine`` (default), ``weighted_cosine`` or ``jaccard``."""
    return _kcac.similarity(os.fspath(path), a, b, metric)


def as_plan(plan_or_path, curriculum=None):
    """A :class:`Plan` from a plan, a path (``.kcac`` or ``.json``) or a native plan."""
    if isinstance(plan_or_path, Plan):
        return plan_or_path
    if isinstance(plan_or_path, _kcac.NativePlan):
        return Plan(plan_or_path)
    if isinstance(plan_or_path, (str, os.PathLike)):
        return compile(plan_or_path, curriculum)
    raise TypeError(
        f"expected a kcac.Plan or a path to a .kcac or plan .json file, got {type(plan_or_path).__name__}"
    )


__all__ = ["CheckError", "Plan", "check", "compile", "similarity", "as_plan"]
