"""Stable-Baselines3 along a kcacc curriculum: :class:`CurriculumCallback`.

    import kcac, kcac.sb3
    from stable_baselines3 import SAC
    cur = kcac.Curriculum(kcac.compile("curricula/quickstart.kcac"))
    model = SAC("MlpPolicy", cur.make_env(seed=0), learning_rate=cur.learning_rate)
    model.learn(cur.max_steps, callback=kcac.sb3.CurriculumCallback(cur))

Needs ``stable-baselines3`` (``pip install ./python[sb3]``); imported only here.
"""

import collections

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import get_schedule_fn


class CurriculumCallback(BaseCallback):
    """Apply a :class:`kcac.Curriculum` to an SB3 model during ``learn``.

    After every finished episode (an ``info`` with ``episode_success``), the curriculum
    records it; when a stage ends, at the end of that rollout the callback switches the
    model's environment to the next stage's task (``make_env(curriculum, seed)``, default
    ``curriculum.make_env(seed=...)``), sets the stage's learning rate (and its batch size,
    gamma, tau, and warm-up counted from the switch, as kcacc's learner does), and keeps or drops
    what the plan's ``transfer`` says: ``weights`` (actor and critics; dropped: a fresh
    policy), ``optimizer`` (Adam moments; dropped: cleared), ``alpha`` (the learned entropy
    coefficient; dropped: re-initialised), ``buffer`` (dropped: emptied). Training stops
    when the last stage ends. ``ends`` lists the :class:`kcac.StageEnd` records.
    """

    def __init__(self, curriculum, make_env=None, seed=0, verbose=0):
        super().__init__(verbose)
        self.curriculum = curriculum
        self._make_env = make_env
        self.seed = seed
        self._pending = None
        self.ends = []

    def _on_training_start(self):
        self._set_learning_rate(self.curriculum.learning_rate)

    def _on_step(self):
        dones = self.locals.get("dones", [])
        infos = self.locals.get("infos", [])
        for done, info in zip(dones, infos):
            if not done or "episode_success" not in info or self.curriculum.done or self._pending:
                continue
            end = self.curriculum.record(info)
            if end is not None:
                self.ends.append(end)
                if self.verbose:
                    print(f"kcac: stage {end.stage} ({end.task}) ended {end.description}")
                if end.next_stage is not None:
                    self._pending = end
        return not self.curriculum.done

    def _on_rollout_end(self):
        if self._pending is not None:
            end, self._pending = self._pending, None
            self._switch(end)

    def _set_learning_rate(self, lr):
        self.model.learning_rate = lr
        self.model.lr_schedule = get_schedule_fn(lr)

    def _switch(self, end):
        import torch as th

        model, t = self.model, end.transfer
        cur = self.curriculum
        env = self._make_env(cur, self.seed) if self._make_env else cur.make_env(seed=self.seed)
        model.set_env(env, force_reset=True)
        model._last_obs = model.env.reset()
        model._last_episode_starts = [True] * model.env.num_envs
        self._set_learning_rate(cur.learning_rate)
        p = cur.params
        # As kcacc's learner: warm-up steps count in each stage; the stage's SAC settings.
        model.learning_starts = model.num_timesteps + int(p["learning_starts"])
        model.batch_size = int(p["batch_size"])
        model.gamma = float(p["gamma"])
        model.tau = float(p["tau"])
        if not t["weights"]:
            model.policy = model.policy_class(
                model.observation_space, model.action_space, model.lr_schedule, **model.policy_kwargs
            ).to(model.device)
            if hasattr(model, "_create_aliases"):
                model._create_aliases()
        elif not t["optimizer"]:
            for opt in _optimizers(model):
                opt.state = collections.defaultdict(dict)
        if not t["alpha"] and getattr(model, "log_ent_coef", None) is not None:
            init = float(model.ent_coef.split("_")[1]) if "_" in str(model.ent_coef) else 1.0
            model.log_ent_coef = th.log(th.ones(1, device=model.device) * init).requires_grad_(True)
            model.ent_coef_optimizer = th.optim.Adam([model.log_ent_coef], lr=model.lr_schedule(1))
        if not t["buffer"] and getattr(model, "replay_buffer", None) is not None:
            model.replay_buffer.reset()


def _optimizers(model):
    out = []
    for name in ("actor", "critic"):
        part = getattr(model, name, None)
        if part is not None and getattr(part, "optimizer", None) is not None:
            out.append(part.optimizer)
    if getattr(model, "ent_coef_optimizer", None) is not None:
        out.append(model.ent_coef_optimizer)
    return out
