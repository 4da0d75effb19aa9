//! What the compiler's commands print, whole, against reviewed snapshots
//! (`tests/snapshots/cli_snapshots__*.snap`). A change in wording or layout shows up as a
//! snapshot diff; accept it explicitly with `KCAC_BLESS=1 cargo test --test cli_snapshots`
//! (or `cargo insta review`), then review the diff. Under `CI=true` a changed snapshot fails.

mod cli_support;
mod golden_support;
use cli_support::{kcacc, stderr, stdout};

/// Exit code, standard output and standard error of `kcacc ARGS`, in one text.
fn run(args: &[&str]) -> String {
    let o = kcacc(args);
    format!(
        "$ kcacc {}\nexit: {}\n--- stdout\n{}--- stderr\n{}",
        args.join(" "),
        o.status
            .code()
            .map_or("signal".to_string(), |c| c.to_string()),
        stdout(&o),
        stderr(&o)
    )
}

macro_rules! snapshot {
    ($name:ident, $($arg:expr),+) => {
        #[test]
        fn $name() {
            golden_support::snapshots();
            insta::assert_snapshot!(run(&[$($arg),+]));
        }
    };
}

snapshot!(explain_mixed, "explain", "tests/golden/cases/mixed.kcac");
snapshot!(
    explain_three_stage,
    "explain",
    "curricula/three_stage.kcac",
    "-c",
    "grasp_pick_stack_by_rules"
);
snapshot!(explain_no_curriculum, "explain", "curricula/paper.kcac");
snapshot!(similarity_table, "similarity", "curricula/paper.kcac");
snapshot!(
    similarity_jaccard_json,
    "similarity",
    "curricula/paper.kcac",
    "--metric",
    "jaccard",
    "--format",
    "json"
);
snapshot!(
    generate_ranked,
    "generate",
    "curricula/paper.kcac",
    "--target",
    "stack",
    "--from",
    "grasp,pick"
);
snapshot!(
    generate_block_emits_kcac,
    "generate",
    "curricula/three_stage.kcac",
    "--name",
    "for_stack",
    "--emit",
    "kcac"
);
snapshot!(
    generate_no_block,
    "generate",
    "curricula/paper.kcac",
    "--name",
    "nope"
);
snapshot!(
    plan_unknown_curriculum,
    "plan",
    "curricula/paper.kcac",
    "-c",
    "nope"
);
snapshot!(plan_missing_file, "plan", "tests/no-such-file.kcac");
snapshot!(
    check_clean,
    "check",
    "curricula/paper.kcac",
    "curricula/three_stage.kcac"
);
snapshot!(
    sweep_listing,
    "sweep",
    "curricula/sweeps.kcac",
    "grasp_stack_grid",
    "--list"
);
// What `kcacc check` reports, `kcacc plan` refuses with: the same diagnostic, the same code.
snapshot!(
    check_schedule_no_length,
    "check",
    "tests/diagnostics/schedule-no_length.kcac"
);
snapshot!(
    plan_schedule_no_length,
    "plan",
    "tests/diagnostics/schedule-no_length.kcac"
);
