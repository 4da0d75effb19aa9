"""kcac.sb3.CurriculumCallback on a real Stable-Baselines3 SAC (skipped without SB3: CI does
not install torch; the cross-check venv does)."""

import pytest

sb3 = pytest.importorskip("stable_baselines3")

import kcac  # noqa: E402
import kcac.sb3  # noqa: E402


def test_callback_switches_stages_as_the_plan_says():
    cur = kcac.Curriculum("python/tests/data/two_stage.kcac")
    model = sb3.SAC("MlpPolicy", cur.make_env(seed=0), learning_rate=cur.learning_rate,
                    learning_starts=150, batch_size=32, policy_kwargs=dict(net_arch=[16]), seed=0)
    cb = kcac.sb3.CurriculumCallback(cur, seed=0)
    model.learn(cur.max_steps + 1000, callback=cb)
    assert cur.done
    assert [e.task for e in cb.ends] == ["reach_r", "grasp_r"]
    assert model.env.get_attr("task")[0] == "grasp_r"
    assert model.learning_rate == 3e-4 and model.lr_schedule(1.0) == 3e-4
    assert model.num_timesteps == 300 + 100 * cb.ends[1].episodes
    # the plan keeps the buffer into grasp_r: stage 1's 300 steps are still in it (SB3 stops
    # before storing the step whose callback returned False: the last one)
    assert model.replay_buffer.size() == model.num_timesteps - 1
