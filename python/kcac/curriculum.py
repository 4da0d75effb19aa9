"""A plan's curriculum followed by any learner: which task and learning parameters now,
when a stage ends (``kcacc run``'s own transition logic, in Rust), what crosses over."""

from dataclasses import dataclass, field
import json

from . import _kcac
from .compiler import CheckError, as_plan
from .envs import TaskEnv, VecTaskEnv


@dataclass(frozen=True)
class StageEnd:
    """A stage ended after an episode."""

    stage: int
    task: str
    episodes: int
    #: What fired: ``{"kind": "episodes" | "metric" | "at_most", ...}`` as ``events.jsonl``.
    fired: dict
    #: The sentence ``kcacc run`` logs (``success mean over the last 50 episodes ...``).
    description: str
    #: The next stage's index, or None when the curriculum is over.
    next_stage: object = None
    #: What the plan carries into the next stage: ``weights``, ``alpha``, ``optimizer``,
    #: ``buffer`` (booleans); None after the last stage.
    transfer: dict = field(default=None)


class Curriculum:
    """Follow a plan's curriculum for an external learner.

    ``stage``/``task``/``params`` say what to train now (``learning_rate`` for short);
    ``make_env()``/``make_vec_env(n)`` give the current stage's environment; ``record(...)``
    after every finished episode applies the stage's transition exactly as ``kcacc run``
    (episode counts, success or return thresholds over a window, ``at_most`` caps) and
    returns a :class:`StageEnd` when the stage is over (else None); ``done`` after the last.
    """

    def __init__(self, plan, curriculum=None):
        self.plan = as_plan(plan, curriculum)
        if not self.plan.stages:
            raise CheckError("error: the plan declares no curriculum to follow\n")
        self.stage_index = 0
        self.done = False
        self.history = []
        self._tracker = _kcac.NativeTracker(self.plan._native, 0)

    @property
    def stage(self):
        """The current stage's plan entry (the last stage's once done)."""
        return self.plan.stages[self.stage_index]

    @property
    def task(self):
        return self.stage["task"]

    @property
    def params(self):
        """The current stage's learning parameters (docs/plan.md: ``learning_rate``, ``tau``,
        ``gamma``, ``ent_coef``, ``batch_size``, ``buffer_size``, ``learning_starts``, ...)."""
        return self.stage["params"]

    @property
    def learning_rate(self):
        return float(self.params["learning_rate"])

    @property
    def episodes(self):
        """Episodes recorded in the current stage."""
        return self._tracker.episodes

    @property
    def max_steps(self):
        """The most environment steps the whole curriculum can take (each stage's cap)."""
        return sum(int(s["max_steps"]) for s in self.plan.stages)

    def make_env(self, **kwargs):
        return TaskEnv(self.plan, self.task, **kwargs)

    def make_vec_env(self, num_envs, **kwargs):
        return VecTaskEnv(self.plan, self.task, num_envs, **kwargs)

    def record(self, episode=None, *, success=None, episode_return=None):
        """Record a finished episode of the current stage: an environment's last ``info``
        (with ``episode_success`` and ``episode_return``), or ``success=`` and
        ``episode_return=`` given directly. Returns a :class:`StageEnd` when the stage ends."""
        if self.done:
            raise RuntimeError("the curriculum is over: every stage has ended")
        if episode is not None:
            success = episode["episode_success"] if success is None else success
            episode_return = episode["episode_return"] if episode_return is None else episode_return
        if success is None or episode_return is None:
            raise ValueError("record() needs an episode's info or success= and episode_return=")
        fired = self._tracker.record(float(success), float(episode_return))
        if fired is None:
            return None
        fired_json, description = fired
        i = self.stage_index
        last = i + 1 >= len(self.plan.stages)
        end = StageEnd(
            stage=i,
            task=self.task,
            episodes=self._tracker.episodes,
            fired=json.loads(fired_json),
            description=description,
            next_stage=None if last else i + 1,
            transfer=None if last else dict(self.plan.stages[i + 1]["transfer"]),
        )
        self.history.append(end)
        if last:
            self.done = True
        else:
            self.stage_index = i + 1
            self._tracker = _kcac.NativeTracker(self.plan._native, i + 1)
        return end

    def __repr__(self):
        state = "done" if self.done else f"stage {self.stage_index} ({self.task}, {self.episodes} episodes)"
        return f"<kcac.Curriculum {self.plan.curriculum!r}: {state}>"
