//! The plan loader rejects what the runner must never see, naming the JSON path and the
//! line and column of the offending value.

mod golden_support;
use kcac::plan::{self, parse_plan, plan_to_json, value_to_json, PlanLoadError, PlanLoadErrorKind};
use serde_json::{json, Value};
use std::path::Path;

fn compiled() -> String {
    golden_support::assert_in_crate_root();
    let p = plan::compile_file(Path::new("tests/golden/cases/mixed.kcac"), Some("mixed"))
        .expect("the case compiles");
    plan_to_json(&p)
}

fn load(text: &str) -> Result<plan::Plan, PlanLoadError> {
    parse_plan(text, Path::new("edited.json"))
}

fn edited(f: impl FnOnce(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(&compiled()).unwrap();
    f(&mut v);
    value_to_json(&v)
}

/// The error's line and column point at text starting with `want`.
fn points_at(text: &str, e: &PlanLoadError, want: &str) {
    let (line, col) = (e.line.expect("a line"), e.column.expect("a column"));
    let l = text.lines().nth(line - 1).expect("the line exists");
    let at: String = l.chars().skip(col - 1).collect();
    assert!(
        at.starts_with(want),
        "{e}\nline {line}: {l:?}\nexpected the column to point at {want:?}"
    );
}

#[test]
fn a_compiled_plan_round_trips() {
    let text = compiled();
    let p = load(&text).unwrap();
    assert_eq!(plan_to_json(&p), text);
}

#[test]
fn truncated_and_non_json_text() {
    let text = compiled();
    let e = load(&text[..text.len() / 2]).unwrap_err();
    assert_eq!(e.kind, PlanLoadErrorKind::Syntax);
    assert!(e.message.contains("ends early"), "{e}");
    assert!(e.line.is_some());

    let e = load("plan: yes\n").unwrap_err();
    assert_eq!(e.kind, PlanLoadErrorKind::Syntax);
    assert!(e.message.starts_with("not valid JSON"), "{e}");
    assert_eq!(e.line, Some(1));

    let e = load("[1, 2]").unwrap_err();
    assert!(e.message.contains("not a kcac plan"), "{e}");
    let e = load("{\"basis\": []}").unwrap_err();
    assert_eq!(e.kind, PlanLoadErrorKind::Version);
    assert!(e.message.contains("no `kcac_plan`"), "{e}");
}

#[test]
fn a_newer_schema_asks_for_an_upgrade() {
    let text = compiled().replacen("\"kcac_plan\": 1", "\"kcac_plan\": 2", 1);
    let e = load(&text).unwrap_err();
    assert_eq!(e.kind, PlanLoadErrorKind::Version);
    assert_eq!(
        e.message,
        "plan schema 2 is newer than this kcacc understands (1); upgrade kcacc"
    );
    assert_eq!(e.json_path.as_deref(), Some("kcac_plan"));
    points_at(&text, &e, "2");
    assert_eq!(e.to_string(), "edited.json:2:16: kcac_plan: plan schema 2 is newer than this kcacc understands (1); upgrade kcacc");
    let e =
        load(&compiled().replacen("\"kcac_plan\": 1", "\"kcac_plan\": \"one\"", 1)).unwrap_err();
    assert!(e.message.contains("must be the schema version 1"), "{e}");
}

#[test]
fn schema_errors_name_the_field() {
    let text = edited(|v| v["stages"][0]["max_episodes"] = json!("ten"));
    let e = load(&text).unwrap_err();
    assert_eq!(e.kind, PlanLoadErrorKind::Schema);
    assert_eq!(
        e.json_path.as_deref(),
        Some("stages[0].max_episodes"),
        "{e}"
    );
    assert!(e.message.contains("invalid type"), "{e}");

    let text = edited(|v| {
        v["stages"][1]["colour"] = json!("red");
    });
    let e = load(&text).unwrap_err();
    assert_eq!(e.kind, PlanLoadErrorKind::Schema);
    assert!(e.message.contains("unknown field `colour`"), "{e}");
    assert_eq!(e.json_path.as_deref(), Some("stages[1]"), "{e}");

    let text = edited(|v| {
        v["scene"].as_object_mut().unwrap().remove("skip_frame");
    });
    let e = load(&text).unwrap_err();
    assert!(e.message.contains("missing field `skip_frame`"), "{e}");
    assert_eq!(e.json_path.as_deref(), Some("scene"), "{e}");
}

#[test]
fn a_stage_for_an_unknown_task() {
    let text = edited(|v| v["stages"][0]["task"] = json!("ghost"));
    let e = load(&text).unwrap_err();
    assert_eq!(e.kind, PlanLoadErrorKind::Inconsistent);
    assert_eq!(e.json_path.as_deref(), Some("stages[0].task"));
    assert!(
        e.message
            .contains("task `ghost`, which the plan does not define"),
        "{e}"
    );
    points_at(&text, &e, "\"ghost\"");
}

#[test]
fn a_reward_naming_an_unknown_component() {
    let text = edited(|v| v["tasks"][0]["reward"][0]["component"] = json!("nope"));
    let e = load(&text).unwrap_err();
    assert_eq!(
        e.json_path.as_deref(),
        Some("tasks[0].reward[0].component"),
        "{e}"
    );
    assert!(
        e.message
            .contains("component `nope`, which is not in the basis"),
        "{e}"
    );
    // The presence vector no longer matches either; the root cause is reported first.
    assert!(e.message.contains("more problem"), "{e}");
    points_at(&text, &e, "\"nope\"");
}

#[test]
fn presence_must_match_the_basis_and_the_reward() {
    let text = edited(|v| {
        v["tasks"][1]["presence"]
            .as_array_mut()
            .unwrap()
            .pop()
            .map(|_| ())
            .unwrap()
    });
    let e = load(&text).unwrap_err();
    assert_eq!(e.json_path.as_deref(), Some("tasks[1].presence"));
    assert!(e.message.contains("entries; the basis has"), "{e}");

    let text = edited(|v| {
        let p = v["tasks"][0]["presence"].as_array_mut().unwrap();
        let flipped = 1 - p[0].as_u64().unwrap();
        p[0] = json!(flipped);
    });
    let e = load(&text).unwrap_err();
    assert_eq!(e.json_path.as_deref(), Some("tasks[0].presence[0]"), "{e}");
}

#[test]
fn the_matrix_must_be_square_and_true() {
    let text = edited(|v| {
        v["similarity"]["matrix"][0].as_array_mut().unwrap().pop();
    });
    let e = load(&text).unwrap_err();
    assert_eq!(e.json_path.as_deref(), Some("similarity.matrix[0]"), "{e}");
    assert!(e.message.contains("not square"), "{e}");

    let text = edited(|v| {
        v["similarity"]["matrix"].as_array_mut().unwrap().pop();
    });
    let e = load(&text).unwrap_err();
    assert_eq!(e.json_path.as_deref(), Some("similarity.matrix"), "{e}");

    let text = edited(|v| v["similarity"]["matrix"][0][1] = json!(0.123));
    let e = load(&text).unwrap_err();
    assert_eq!(
        e.json_path.as_deref(),
        Some("similarity.matrix[0][1]"),
        "{e}"
    );
    assert!(e.message.contains("their rewards give"), "{e}");
    points_at(&text, &e, "0.123");
}

#[test]
fn stage_arithmetic_must_agree() {
    let text = edited(|v| v["stages"][0]["max_steps"] = json!(12));
    let e = load(&text).unwrap_err();
    assert_eq!(e.json_path.as_deref(), Some("stages[0].max_steps"));
    assert!(
        e.message.contains("is not max_episodes × episode_steps"),
        "{e}"
    );

    let text = edited(|v| v["stages"][0]["params"]["gamma"] = json!(1.5));
    let e = load(&text).unwrap_err();
    assert_eq!(e.json_path.as_deref(), Some("stages[0].params.gamma"));

    let text = edited(|v| v["seeds"] = json!([1, 1]));
    let e = load(&text).unwrap_err();
    assert_eq!(e.json_path.as_deref(), Some("seeds[1]"));
}

#[test]
fn a_missing_file_is_an_io_error() {
    let e = plan::load_plan(Path::new("/nonexistent/plan.json")).unwrap_err();
    assert_eq!(e.kind, PlanLoadErrorKind::Io);
    assert!(
        e.to_string()
            .starts_with("/nonexistent/plan.json: cannot read the plan"),
        "{e}"
    );
}
