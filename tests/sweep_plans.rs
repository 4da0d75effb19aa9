//! The plans of sweep jobs are the plans of the curricula they stand for: the grid of
//! Figures 6–8 gives, job by job, the stages of the nine hand-written curricula of
//! `curricula/grasp_stack.kcac`; a rules axis changes what M derives.

use kcac::plan::{self, Origin, Plan};
use kcac::sweep::{expand, load_sweep, Expansion, FromCompilation};
use std::path::Path;

fn sweep(name: &str) -> Expansion {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/sweeps.kcac");
    let (program, spec) = load_sweep(&file, name).expect("the sweep checks");
    let compilation = plan::Compilation::new(program, "curricula/sweeps.kcac");
    expand(
        &spec,
        &FromCompilation {
            compilation: &compilation,
        },
    )
    .expect("every job compiles")
}

/// What runs, stage by stage: the stages with source positions cleared.
fn stages(p: &Plan) -> serde_json::Value {
    let mut p = kcac::sweep::id::identity_view(p);
    for s in &mut p.stages {
        for pr in &mut s.provenance {
            // Both are written values; only where they were written differs.
            if let Origin::Explicit { .. } = pr.origin {
                pr.origin = Origin::Explicit {
                    line: 0,
                    file: None,
                };
            }
        }
    }
    serde_json::to_value(&p.stages).unwrap()
}

#[test]
fn the_grasp_stack_grid_is_the_nine_hand_written_curricula() {
    let exp = sweep("grasp_stack_grid");
    let hand_file = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/grasp_stack.kcac");
    let mut compared = 0;
    for job in exp.jobs.iter().filter(|j| j.seed == 0) {
        let value = |key: &str| {
            job.settings
                .iter()
                .find(|s| s.key == key)
                .unwrap()
                .value
                .clone()
        };
        let name = format!(
            "grasp_{}_stack_{}",
            value("grasp.episodes"),
            value("stack.params")
        );
        let hand =
            plan::compile_file(&hand_file, Some(&name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(stages(&job.plan), stages(&hand), "{name}");
        assert_eq!(hand.seeds, exp.seeds, "{name}: the same seeds");
        compared += 1;
    }
    assert_eq!(compared, 9);
}

#[test]
fn a_rules_axis_changes_what_m_derives() {
    let exp = sweep("rules_grid");
    let by_rules = |r: &str| {
        &exp.jobs
            .iter()
            .find(|j| j.settings[0].value == r && j.seed == 0)
            .unwrap()
            .plan
    };
    let (paper, late) = (by_rules("paper"), by_rules("paper_late"));
    let lengths = |p: &Plan| p.stages.iter().map(|s| s.max_episodes).collect::<Vec<_>>();
    // sim(grasp, pick) = 0.5: the medium arm; sim(pick, stack) = 0.816: the high arm.
    assert_eq!(lengths(paper), [300, 1200, 2500]);
    assert_eq!(lengths(late), [600, 2400, 2500]);
    assert_eq!(paper.stages[2].params.name, "lr_1e5");
    for (p, rules) in [(paper, "paper"), (late, "paper_late")] {
        let derived: Vec<&str> = p.stages[0]
            .provenance
            .iter()
            .filter_map(|pr| match &pr.origin {
                Origin::Derived { rules, .. } if pr.field == "length" => Some(rules.as_str()),
                _ => None,
            })
            .collect();
        assert_eq!(derived, [rules]);
    }
}

#[test]
fn an_axis_value_points_its_provenance_at_the_sweep() {
    let exp = sweep("grasp_stack_grid");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/sweeps.kcac"),
    )
    .unwrap();
    let axis_line = text
        .lines()
        .position(|l| l.contains("stage grasp for [60, 300, 600] episodes"))
        .unwrap() as u32
        + 1;
    let p = &exp.jobs[0].plan;
    let length = p.stages[0]
        .provenance
        .iter()
        .find(|pr| pr.field == "length")
        .unwrap();
    assert_eq!(
        length.origin,
        Origin::Explicit {
            line: axis_line,
            file: None
        }
    );
}
