//! Every `kcac::sweep::…` diagnostic, one failing example each
//! (`tests/golden/sweeps/errors/<code>.kcac`): the file gives exactly that one error, and
//! its rendering is pinned (`tests/golden/sweeps/snapshots/`).

mod golden_support;
use kcac::check;
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::path::{Path, PathBuf};

fn render(d: &check::Diagnostic) -> String {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(80)
        .render_report(&mut out, d.to_report().as_ref())
        .expect("renders");
    out
}

const CODES: [&str; 10] = [
    "ambiguous_stage",
    "duplicate",
    "duplicate_value",
    "empty_axis",
    "no_curriculum",
    "unknown_curriculum",
    "unknown_params",
    "unknown_rules",
    "unknown_stage",
    "value",
];

#[test]
fn each_error_example_gives_its_one_diagnostic() {
    let dir = Path::new("tests/golden/sweeps/errors");
    let mut found: Vec<String> = std::fs::read_dir(dir)
        .expect("the examples exist")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "kcac"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    found.sort();
    assert_eq!(found, CODES, "one example per code, no more, no less");

    golden_support::snapshots();
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("golden/sweeps/snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| {
        for code in CODES {
            // Relative to the package root (cargo's working directory for tests), so the
            // rendered paths are the same on every machine.
            let path = PathBuf::from(format!("tests/golden/sweeps/errors/{code}.kcac"));
            let out = check::check_files(std::slice::from_ref(&path));
            let errors: Vec<&check::Diagnostic> =
                out.diagnostics.iter().filter(|d| d.is_error()).collect();
            let shown: Vec<String> = out
                .diagnostics
                .iter()
                .map(|d| format!("{}: {}", d.code, d.message))
                .collect();
            assert_eq!(errors.len(), 1, "{code}: {shown:#?}");
            assert_eq!(errors[0].code, format!("kcac::sweep::{code}"), "{shown:#?}");
            assert!(
                errors[0].primary.is_some(),
                "{code}: the error points at its span"
            );
            let text = std::fs::read_to_string(&path).unwrap();
            insta::assert_snapshot!(
                code,
                format!(
                    "----- SOURCE\n{text}----- DIAGNOSTIC\n{}",
                    render(errors[0])
                )
            );
        }
    });
}

#[test]
fn the_sweeps_in_curricula_check_clean_and_reach_the_model() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/sweeps.kcac");
    let p = check::load_program(&root).unwrap_or_else(|ds| {
        panic!(
            "{:#?}",
            ds.iter()
                .map(|d| format!("{}: {}", d.code, d.message))
                .collect::<Vec<_>>()
        )
    });
    let names: Vec<&str> = p.sweeps.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "grasp_stack_grid",
            "grasp_pick_grid",
            "pick_stack_grid",
            "three_stage_grid",
            "rules_grid",
        ]
    );
    let s = p.sweep("grasp_stack_grid").unwrap();
    assert_eq!(s.curriculum, "grasp_stack");
    assert!(s.seeds.is_none(), "the base curriculum's seeds");
    use check::model::SweepAxisKind::*;
    assert_eq!(
        s.axes[0].kind,
        StageEpisodes {
            stage: 0,
            task: "grasp".into(),
            values: vec![60, 300, 600]
        }
    );
    assert_eq!(
        s.axes[1].kind,
        StageParams {
            stage: 1,
            task: "stack".into(),
            values: vec!["lr_1e5".into(), "lr_5e5".into(), "lr_1e4".into()]
        }
    );
    assert_eq!(s.points().len(), 9);
    let quick = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/quickstart.kcac");
    let p = check::load_program(&quick).unwrap_or_else(|_| panic!("quickstart.kcac checks"));
    let q = p.sweep("quick_grid").unwrap();
    assert_eq!(q.seeds, Some(vec![0, 1]));
}

#[test]
fn a_sweep_name_that_is_not_there_is_named_with_the_ones_that_are() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/sweeps.kcac");
    let e = kcac::sweep::load_sweep(&root, "grasp_stak_grid").unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("declares no sweep `grasp_stak_grid`; did you mean `grasp_stack_grid`?"),
        "{text}"
    );
    assert!(text.contains("rules_grid"), "{text}");
}
