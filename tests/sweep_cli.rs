//! `kcacc sweep` from the command line: the pinned `--list` of the paper's grids, id
//! stability under edits, bad values reported with their jobs before anything is written,
//! the generated Slurm files, and the errors of bad input.
//!
//! Goldens: `tests/golden/sweeps/*.list` and `*.sbatch`, compared byte for byte;
//! regenerate with `KCAC_BLESS=1 cargo test --test sweep_cli` and review the diff.

mod cli_support;
mod golden_support;
use cli_support::{kcacc, stderr, stdout};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn golden(name: &str, actual: &str) {
    golden_support::assert_golden(&root().join("tests/golden/sweeps").join(name), actual);
}

/// job label (axis values and seed) → id, from a `--list` output.
fn ids(listing: &str) -> BTreeMap<String, String> {
    listing
        .lines()
        .map(|l| {
            let mut w = l.split_whitespace();
            let _index = w.next().unwrap();
            let id = w.next().unwrap().to_string();
            (w.collect::<Vec<_>>().join(" "), id)
        })
        .collect()
}

/// The grid of experiment B on pick (docs/results.md, 7c): its job ids name the run
/// directories a resumed sweep continues, so a change to them is reviewed here.
#[test]
fn the_experiment_grid_is_pinned() {
    let o = kcacc(&["sweep", "curricula/b_pick.kcac", "b_pick_grid", "--list"]);
    assert!(o.status.success(), "b_pick_grid: {}", stderr(&o));
    golden("b_pick_grid.list", &stdout(&o));
}

#[test]
fn the_paper_grids_are_pinned() {
    for sweep in ["grasp_stack_grid", "rules_grid", "three_stage_grid"] {
        let o = kcacc(&["sweep", "curricula/sweeps.kcac", sweep, "--list"]);
        assert!(o.status.success(), "{sweep}: {}", stderr(&o));
        golden(&format!("{sweep}.list"), &stdout(&o));
        let again = kcacc(&["sweep", "curricula/sweeps.kcac", sweep, "--list"]);
        assert_eq!(
            stdout(&again),
            stdout(&o),
            "{sweep}: the same ids every time"
        );
    }
    let o = kcacc(&[
        "sweep",
        "curricula/sweeps.kcac",
        "grasp_stack_grid",
        "--list",
    ]);
    assert_eq!(stdout(&o).lines().count(), 45);
    assert!(
        stderr(&o).contains("45 jobs (9 grid points × 5 seeds)"),
        "{}",
        stderr(&o)
    );
}

/// A sweep file beside nothing: imports the paper by absolute path.
fn sweep_file(dir: &Path, lengths: &str, extra: &str) -> PathBuf {
    let paper = root().join("curricula/paper.kcac");
    let text = format!(
        r#"import "{}"

curriculum base {{
  default lr_1e4
  stage grasp for 60 episodes
  stage stack for 2500 episodes with lr_1e4
  seeds 2
}}

sweep grid {{
  curriculum base
  stage grasp for [{lengths}] episodes
  stage stack with [lr_1e5, lr_1e4]
{extra}}}
"#,
        paper.display()
    );
    let path = dir.join("grid.kcac");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn changing_one_value_changes_only_its_jobs() {
    let tmp = tempfile::tempdir().unwrap();
    let list = |lengths: &str, extra: &str| {
        let f = sweep_file(tmp.path(), lengths, extra);
        let o = kcacc(&["sweep", f.to_str().unwrap(), "grid", "--list"]);
        assert!(o.status.success(), "{}", stderr(&o));
        ids(&stdout(&o))
    };
    let a = list("60, 300", "");
    assert_eq!(a.len(), 8);
    let b = list("60, 360", "");
    for (label, id) in &a {
        if label.contains("grasp.episodes=300") {
            assert!(!b.values().any(|v| v == id), "{label}");
        } else {
            assert_eq!(b.get(label), Some(id), "{label}");
        }
    }
    // A comment, and the same seeds written out, change nothing.
    let c = list("60, 300", "  // the same grid\n  seeds [0, 1]\n");
    assert_eq!(c, a);
}

#[test]
fn a_value_that_breaks_the_curriculum_names_its_jobs_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let f = sweep_file(tmp.path(), "60, 0", "");
    let out = tmp.path().join("out");
    let o = kcacc(&[
        "sweep",
        f.to_str().unwrap(),
        "grid",
        "--slurm",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("2 of 4 grid points make an invalid curriculum; nothing was run"),
        "{err}"
    );
    assert!(
        err.contains("jobs #4–#5 (grasp.episodes=0 stack.params=lr_1e5)"),
        "{err}"
    );
    assert!(
        err.contains("jobs #6–#7 (grasp.episodes=0 stack.params=lr_1e4)"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn the_slurm_files_are_pinned() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let o = kcacc(&[
        "sweep",
        "curricula/quickstart.kcac",
        "quick_grid",
        "--slurm",
        dir.to_str().unwrap(),
        "--partition",
        "cpu",
        "--time",
        "0:30:00",
        "--cpus-per-task",
        "1",
        "--mem",
        "2G",
        "--max-parallel",
        "2",
        "--kcacc",
        "/opt/kcac/bin/kcacc",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("submit.sh"), "{}", stdout(&o));
    let abs = std::path::absolute(&dir).unwrap();
    for file in ["array.sbatch", "collect.sh", "submit.sh"] {
        let text = std::fs::read_to_string(dir.join(file))
            .unwrap()
            .replace(abs.to_str().unwrap(), "<DIR>");
        golden(&format!("quick_grid.{file}"), &text);
    }
    let tsv = std::fs::read_to_string(dir.join("jobs.tsv")).unwrap();
    assert_eq!(tsv.lines().count(), 5, "{tsv}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(manifest["sweep"], "quick_grid");
    assert_eq!(manifest["jobs"].as_array().unwrap().len(), 4);
    assert_eq!(manifest["points"].as_array().unwrap().len(), 2);
}

#[test]
fn bad_input_gets_a_clear_error() {
    // Not a sweep of the file.
    let o = kcacc(&[
        "sweep",
        "curricula/sweeps.kcac",
        "grasp_stak_grid",
        "--list",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("did you mean `grasp_stack_grid`?"),
        "{}",
        stderr(&o)
    );
    // A file with errors: the diagnostics, exit 1.
    let o = kcacc(&[
        "sweep",
        "tests/golden/sweeps/errors/unknown_stage.kcac",
        "lengths",
        "--list",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("kcac::sweep::unknown_stage"),
        "{}",
        stderr(&o)
    );
    // Slurm options Slurm would not take: refused before anything is written.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let o = kcacc(&[
        "sweep",
        "curricula/quickstart.kcac",
        "quick_grid",
        "--slurm",
        dir.to_str().unwrap(),
        "--time",
        "2h",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--time `2h`: expected"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.exists());
    // A mode is required, and options belong to theirs.
    let o = kcacc(&["sweep", "curricula/quickstart.kcac", "quick_grid"]);
    assert_eq!(o.status.code(), Some(2));
    let o = kcacc(&[
        "sweep",
        "curricula/quickstart.kcac",
        "quick_grid",
        "--list",
        "--jobs",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(2));
}
