"""`kcac.Curriculum` applies the plan's transitions as `kcacc run` does (the Rust tracker)."""

import pytest

import kcac

FILE = "python/tests/data/two_stage.kcac"


def test_fixed_then_metric_stage():
    cur = kcac.Curriculum(kcac.compile(FILE))
    assert (cur.stage_index, cur.task) == (0, "reach_r")
    assert cur.learning_rate == 1e-3
    assert cur.record(success=1.0, episode_return=0.0) is None
    assert cur.record({"episode_success": 0.0, "episode_return": 1.0}) is None
    end = cur.record(success=0.0, episode_return=0.0)
    assert end.stage == 0 and end.fired["kind"] == "episodes" and end.next_stage == 1
    assert end.transfer == {"weights": True, "alpha": False, "optimizer": False, "buffer": True}
    assert (cur.task, cur.learning_rate) == ("grasp_r", 3e-4)
    # never before the window is full; then the mean of the last 2
    assert cur.record(success=0.0, episode_return=0.0) is None  # the window is not full yet
    assert cur.record(success=0.0, episode_return=0.0) is None  # full: mean 0 < 0.5
    end = cur.record(success=1.0, episode_return=0.0)  # the last 2: mean 0.5
    assert end.fired["kind"] == "metric" and end.fired["mean"] == 0.5
    assert "mean over the last 2 episodes" in end.description
    assert end.next_stage is None and cur.done
    with pytest.raises(RuntimeError):
        cur.record(success=1.0, episode_return=0.0)


def test_cap_ends_the_stage():
    cur = kcac.Curriculum(FILE)
    for _ in range(3):
        cur.record(success=1.0, episode_return=0.0)
    ends = [cur.record(success=0.0, episode_return=0.0) for _ in range(5)]
    assert ends[:4] == [None] * 4 and ends[4].fired["kind"] == "at_most"
    assert cur.max_steps == 3 * 100 + 5 * 100


def test_the_stage_environment_and_a_real_episode():
    cur = kcac.Curriculum(FILE)
    env = cur.make_env(seed=0)
    assert env.task == "reach_r"
    env.reset()
    trunc = False
    while not trunc:
        _, _, _, trunc, info = env.step(env.action_space.sample())
    assert cur.record(info) is None and cur.episodes == 1


def test_a_plan_without_curriculum_is_refused():
    with pytest.raises(kcac.CheckError, match="no curriculum"):
        kcac.Curriculum(kcac.shipped_plan("paper"))
