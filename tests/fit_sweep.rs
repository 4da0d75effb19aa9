//! `kcacc rules fit` end to end on a real sweep: the tiny `kcacc run` curriculum at two
//! pre-training lengths × two seeds runs with `kcacc sweep --local` (the real simulator and
//! SAC, seconds), is fitted, and the fitted rules check clean, compile a plan whose
//! pre-training length comes from them, and show their evidence in `kcacc explain`.

mod cli_support;
use cli_support::{kcacc, stdout, text};

use std::path::Path;

#[test]
fn a_real_sweep_runs_fits_and_its_rules_check_clean_and_compile_a_plan() {
    let tmp = tempfile::tempdir().unwrap();
    let tiny = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/run_fixtures/tiny.kcac"),
    )
    .unwrap();
    let file = tmp.path().join("grid.kcac");
    std::fs::write(
        &file,
        format!(
            "{tiny}\nsweep tiny_grid {{\n  curriculum tiny\n  stage reach for [2, 3] episodes\n  seeds [0, 1]\n}}\n"
        ),
    )
    .unwrap();
    let sweep = tmp.path().join("sweep");
    let o = kcacc(&[
        "sweep",
        file.to_str().unwrap(),
        "tiny_grid",
        "--local",
        "--jobs",
        "2",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));

    let rules = tmp.path().join("fitted.kcac");
    let o = kcacc(&[
        "rules",
        "fit",
        sweep.to_str().unwrap(),
        "--objective",
        "auc",
        "--out",
        rules.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let written = std::fs::read_to_string(&rules).unwrap();
    assert!(written.starts_with("import \"grid.kcac\"\n"), "{written}");
    // One transfer (reach → lift, cosine 0.5): one arm over all of [0, 1], 4 seeds behind it.
    assert!(
        written.contains("/// evidence: sim 0.500 (reach → lift, sweep tiny_grid); 2 grid points, 4 seeds in all"),
        "{written}"
    );
    let arm = written
        .lines()
        // (whitespace folded: the arms are laid out by `kcacc fmt`)
        .find(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            words
                .join(" ")
                .starts_with("similarity in [0, 1] => after ")
        })
        .unwrap_or_else(|| panic!("{written}"));
    assert!(arm.ends_with("episodes, next tiny_slow"), "{arm}");
    let o = kcacc(&["check", rules.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));

    let cur = tmp.path().join("use.kcac");
    std::fs::write(
        &cur,
        "import \"fitted.kcac\"\n\ncurriculum by_fit {\n  rules fitted\n  default tiny\n  stage reach\n  stage lift for 3 episodes\n}\n",
    )
    .unwrap();
    let o = kcacc(&["plan", cur.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let plan: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let length = plan["stages"][0]["max_episodes"].as_u64().unwrap();
    assert!(length == 2 || length == 3, "{length}");
    assert!(arm.contains(&format!("after {length} episodes")), "{arm}");
    let o = kcacc(&["explain", cur.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        stdout(&o).contains("          /// chosen: after "),
        "{}",
        stdout(&o)
    );
}
