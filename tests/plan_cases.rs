//! What the golden cases mean: the rule arm fired at exactly a bound, a one-stage
//! curriculum, a chain mixing written and derived values, and the paper's numbers.

mod golden_support;
use kcac::check::model::builtin_default;
use kcac::plan::{self, CompileFailure, Origin, Plan, Transfer, Transition};
use std::path::Path;

fn compile(file: &str, curriculum: Option<&str>) -> Result<Plan, CompileFailure> {
    golden_support::assert_in_crate_root();
    plan::compile_file(Path::new(file), curriculum)
}

fn ok(file: &str, curriculum: &str) -> Plan {
    compile(file, Some(curriculum)).unwrap_or_else(|f| panic!("{file} {curriculum}: {f}"))
}

fn lengths(p: &Plan) -> Vec<u32> {
    p.stages.iter().map(|s| s.max_episodes).collect()
}

fn params(p: &Plan) -> Vec<&str> {
    p.stages.iter().map(|s| s.params.name.as_str()).collect()
}

fn derived_similarity(o: &Origin) -> f64 {
    match o {
        Origin::Derived { similarity, .. } => *similarity,
        other => panic!("expected a derived value, got {other:?}"),
    }
}

const EDGES: &str = "tests/golden/cases/boundaries.kcac";

#[test]
fn a_bound_belongs_to_the_arm_that_includes_it() {
    let p = ok(EDGES, "at_045");
    assert_eq!(lengths(&p), [300, 100]);
    assert_eq!(params(&p), ["default", "fast"]);
    // Exactly the bound, not merely close to it.
    assert_eq!(derived_similarity(&p.stages[0].provenance[0].origin), 0.45);
    assert_eq!(derived_similarity(&p.stages[1].provenance[1].origin), 0.45);

    let p = ok(EDGES, "at_065");
    assert_eq!(lengths(&p), [1200, 100]);
    assert_eq!(params(&p), ["default", "fine"]);
    assert_eq!(derived_similarity(&p.stages[0].provenance[0].origin), 0.65);

    // Closed below: the same similarities fall into the arm beneath.
    assert_eq!(lengths(&ok(EDGES, "at_045_closed")), [60, 100]);
    assert_eq!(lengths(&ok(EDGES, "at_065_closed")), [300, 100]);
    let p = ok(EDGES, "at_065_closed");
    match &p.stages[0].provenance[0].origin {
        Origin::Derived { arm, rules, .. } => {
            assert_eq!(rules, "edges_closed");
            assert!(arm.contains("(0.45, 0.65]"), "{arm}");
        }
        o => panic!("{o:?}"),
    }

    let p = ok(EDGES, "a_mid_high");
    assert_eq!(lengths(&p), [300, 1200, 100]);
    assert_eq!(params(&p), ["default", "fast", "fine"]);
    assert_eq!(derived_similarity(&p.stages[1].provenance[0].origin), 0.8);
}

#[test]
fn a_one_stage_curriculum_derives_nothing() {
    let p = ok("tests/golden/cases/single.kcac", "direct");
    assert_eq!(p.stages.len(), 1);
    let st = &p.stages[0];
    assert_eq!(st.task, "stack");
    assert!(matches!(
        st.transition,
        Transition::Metric {
            window: 50,
            at_most: 2500,
            ..
        }
    ));
    assert_eq!(st.max_episodes, 2500);
    assert_eq!(st.max_steps, 2500 * 1666);
    assert_eq!(st.params, builtin_default());
    assert!(matches!(st.provenance[0].origin, Origin::Explicit { .. }));
    assert_eq!(
        st.provenance[1].origin,
        Origin::Default {
            line: None,
            file: None
        }
    );
    assert_eq!(p.seeds, [3, 1, 4]);
    assert_eq!((p.evaluation.every_episodes, p.evaluation.episodes), (0, 0));
}

#[test]
fn written_values_win_and_the_rest_is_derived() {
    let p = ok("tests/golden/cases/mixed.kcac", "mixed");
    assert_eq!(p.seeds, [0, 1, 2]);
    assert_eq!(
        (p.evaluation.every_episodes, p.evaluation.episodes),
        (100, 10)
    );
    let [grasp, pick, stack] = &p.stages[..] else {
        panic!("three stages")
    };

    // grasp: length from sim(grasp, pick) = 0.5, params the curriculum's default.
    assert_eq!(grasp.max_episodes, 300);
    assert_eq!(derived_similarity(&grasp.provenance[0].origin), 0.5);
    assert_eq!(grasp.params.name, "lr_5e5");
    match &grasp.provenance[1].origin {
        Origin::Default {
            line: Some(_),
            file: None,
        } => {}
        o => panic!("{o:?}"),
    }

    // pick: `until` written, its cap derived from sim(pick, stack), params written.
    assert!(matches!(
        pick.transition,
        Transition::Metric {
            window: 20,
            at_most: 1200,
            ..
        }
    ));
    let fields: Vec<&str> = pick.provenance.iter().map(|p| p.field.as_str()).collect();
    assert_eq!(fields, ["length", "at_most", "params"]);
    assert!(matches!(pick.provenance[0].origin, Origin::Explicit { .. }));
    match &pick.provenance[1].origin {
        Origin::Derived { from, to, file, .. } => {
            assert_eq!((from.as_str(), to.as_str()), ("pick", "stack"));
            // The rules live in the imported file, and provenance says so.
            assert_eq!(file.as_deref(), Some("curricula/paper.kcac"));
        }
        o => panic!("{o:?}"),
    }
    assert_eq!(pick.params.name, "lr_1e4");
    assert!(matches!(pick.provenance[2].origin, Origin::Explicit { .. }));
    assert_eq!(
        pick.transfer,
        Transfer {
            weights: true,
            alpha: true,
            optimizer: false,
            buffer: false
        }
    );

    // stack: length written, params derived (high similarity → lr_1e5), transfer written.
    assert_eq!(stack.max_episodes, 2000);
    assert_eq!(stack.params.name, "lr_1e5");
    assert_eq!(
        format!("{:.3}", derived_similarity(&stack.provenance[1].origin)),
        "0.816"
    );
    assert_eq!(
        stack.transfer,
        Transfer {
            weights: true,
            alpha: false,
            optimizer: false,
            buffer: true
        }
    );
    assert_eq!(stack.params.learning_rate.text, "1e-5");
}

#[test]
fn the_paper_tasks_compile_as_the_benchmark_runs_them() {
    let p = compile("curricula/paper.kcac", None).expect("paper.kcac compiles");
    assert!(p.stages.is_empty());
    assert_eq!(p.curriculum, "");
    let names: Vec<&str> = p.tasks.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(
        names,
        ["reach", "grasp", "lift", "pick", "stack", "stack_gated"]
    );
    assert_eq!(
        &p.basis[..8],
        ["end", "move", "vert", "goal1", "goal2", "dist", "hori", "vel"]
    );
    let presence = |t: &str| p.tasks.iter().find(|x| x.name == t).unwrap().presence[..8].to_vec();
    assert_eq!(presence("grasp"), [1, 1, 0, 1, 0, 1, 0, 0]);
    assert_eq!(presence("pick"), [1, 0, 1, 1, 1, 0, 0, 0]);
    assert_eq!(presence("stack"), [1, 0, 1, 1, 1, 0, 1, 1]);
    let m = &p.similarity.matrix;
    assert_eq!(
        format!("{:.3} {:.3} {:.3}", m[1][4], m[1][3], m[3][4]),
        "0.408 0.500 0.816"
    );
    for t in &p.tasks {
        assert_eq!(t.episode_steps, 1666, "{}", t.name);
        assert_eq!(t.reward_scale, 0.012);
    }
    assert_eq!(p.scene.control_dt, 0.012);
}

#[test]
fn compiling_is_deterministic() {
    let a = plan::plan_to_json(&ok("tests/golden/cases/mixed.kcac", "mixed"));
    let b = plan::plan_to_json(&ok("tests/golden/cases/mixed.kcac", "mixed"));
    assert_eq!(a, b);
    assert!(
        a.starts_with("{\n  \"kcac_plan\": 1,\n  \"source\": "),
        "{}",
        &a[..60]
    );
}

#[test]
fn choosing_a_curriculum() {
    // Several curricula and none named: say which exist.
    let f = compile(EDGES, None).unwrap_err();
    let text = f.to_string();
    assert!(
        text.contains("pick one with --curriculum") && text.contains("at_045, at_065"),
        "{text}"
    );
    let f = compile(EDGES, Some("nope")).unwrap_err();
    assert!(f.to_string().contains("no curriculum `nope`"), "{f}");
    // Exactly one: None picks it.
    assert_eq!(
        compile("tests/golden/cases/single.kcac", None)
            .unwrap()
            .curriculum,
        "direct"
    );
    // plan_from_path reads .json plans too.
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("direct.json");
    std::fs::write(
        &json,
        plan::plan_to_json(&ok("tests/golden/cases/single.kcac", "direct")),
    )
    .unwrap();
    let back = plan::plan_from_path(&json, None).unwrap();
    assert_eq!(back.curriculum, "direct");
    assert!(plan::plan_from_path(&json, Some("other")).is_err());
}
