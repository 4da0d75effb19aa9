"""The compiler from Python says what `kcacc check`, `plan`, `explain` and `similarity` say."""

import json

import pytest

import kcac

BAD = "python/tests/data/bad.kcac"


def test_check_clean_file_has_no_errors():
    ds = kcac.check("curricula/quickstart.kcac")
    assert not [d for d in ds if d.severity == "error"]


def test_check_returns_diagnostics_as_objects(kcacc):
    ds = kcac.check(BAD)
    errors = [d for d in ds if d.severity == "error"]
    assert errors, ds
    d = errors[0]
    assert d.code.startswith("kcac::")
    assert d.file.endswith("bad.kcac")
    assert d.line == 5 and d.column >= 1
    assert "no_such_task" in d.message
    assert d.text in kcacc("check", BAD, check=False).stderr
    # The JSON the CLI gives for tools names the same code, line and column.
    lines = [json.loads(l) for l in kcacc("check", "--format", "json", BAD, check=False).stdout.splitlines()]
    assert (d.code, d.line, d.column, d.help) in [(j["code"], j["line"], j["column"], j["help"]) for j in lines]


def test_compile_error_text_is_the_clis(kcacc):
    with pytest.raises(kcac.CheckError) as e:
        kcac.compile(BAD)
    cli = kcacc("plan", BAD, check=False)
    assert cli.returncode == 1
    assert str(e.value) == cli.stderr


def test_missing_file_raises_with_the_clis_text(kcacc):
    with pytest.raises(kcac.CheckError) as e:
        kcac.compile("no/such/file.kcac")
    assert str(e.value) == kcacc("plan", "no/such/file.kcac", check=False).stderr
    with pytest.raises(kcac.CheckError):
        kcac.check("no/such/file.kcac")


def test_plan_json_and_explain_are_the_clis(kcacc):
    plan = kcac.compile("curricula/quickstart.kcac")
    assert plan.json == kcacc("plan", "curricula/quickstart.kcac").stdout
    assert plan.explain() == kcacc("explain", "curricula/quickstart.kcac").stdout
    assert plan.curriculum == "quickstart"
    assert [s["task"] for s in plan.stages] == ["reach_still_r"]
    assert "reach_still_r" in plan.tasks and "stack_r" in plan.tasks
    assert plan.task("reach_still_r")["name"] == "reach_still_r"


def test_plan_from_json_round_trips_and_bad_json_raises(tmp_path, kcacc):
    plan = kcac.compile("curricula/quickstart.kcac")
    assert kcac.Plan.from_json(plan.json).json == plan.json
    bad = tmp_path / "bad.json"
    bad.write_text(plan.json.replace('"kcac_plan": ', '"kcac_plan": 99, "x": ', 1))
    with pytest.raises(kcac.CheckError) as e:
        kcac.compile(bad)
    assert str(e.value) == kcacc("plan", bad, check=False).stderr
    with pytest.raises(kcac.CheckError):
        kcac.Plan.from_json("{")


def test_similarity_is_the_clis(kcacc):
    out = json.loads(kcacc("similarity", "--format", "json", "curricula/paper.kcac").stdout)
    tasks = out["tasks"]
    i, j = tasks.index("grasp"), tasks.index("pick")
    assert kcac.similarity("curricula/paper.kcac", "grasp", "pick") == out["matrix"][i][j]
    with pytest.raises(kcac.CheckError, match="no task `nope`"):
        kcac.similarity("curricula/paper.kcac", "grasp", "nope")
