//! `kcacc sweep --local` end to end with the real runner (`kcacc run` per job, the real
//! simulator and SAC): a 2 × 2 grid of the tiny test curriculum runs, a second invocation
//! skips what is complete, a job that cannot run fails without stopping the others and is
//! listed in the report, and once repaired only that job runs again.

mod cli_support;
use cli_support::{kcacc, text};

use std::path::{Path, PathBuf};

/// The tiny `kcacc run` fixture with a sweep over the first stage's length and two seeds.
fn sweep_file(dir: &Path) -> PathBuf {
    let tiny = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/run_fixtures/tiny.kcac"),
    )
    .unwrap();
    let path = dir.join("grid.kcac");
    std::fs::write(
        &path,
        format!(
            "{tiny}\nsweep tiny_grid {{\n  curriculum tiny\n  stage reach for [2, 3] episodes\n  seeds [0, 1]\n}}\n"
        ),
    )
    .unwrap();
    path
}

/// `(id, seed)` of every job, from `--list` (index, id, seed=S, values).
fn job_ids(file: &Path) -> Vec<(String, String)> {
    let o = kcacc(&["sweep", file.to_str().unwrap(), "tiny_grid", "--list"]);
    assert!(o.status.success(), "{}", text(&o));
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            let seed = words
                .iter()
                .find_map(|w| w.strip_prefix("seed="))
                .unwrap_or_else(|| panic!("no seed in `{l}`"));
            (words[1].to_string(), seed.to_string())
        })
        .collect()
}

fn finished(job_dir: &Path, seed: &str) -> bool {
    std::fs::read_to_string(job_dir.join(format!("seed_{seed}/events.jsonl")))
        .is_ok_and(|t| t.contains("\"event\":\"finished\""))
}

#[test]
fn a_local_sweep_runs_every_job_keeps_going_past_a_failure_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path());
    let out = tmp.path().join("sweep");
    let jobs = job_ids(&file);
    assert_eq!(jobs.len(), 4, "{jobs:?}");

    let args = [
        "sweep",
        file.to_str().unwrap(),
        "tiny_grid",
        "--local",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = kcacc(&args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("4 ran, 0 complete already, 0 failed"),
        "{}",
        text(&o)
    );
    for (id, seed) in &jobs {
        assert!(finished(&out.join("jobs").join(id), seed), "job {id}");
    }
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(summary.contains("reach.episodes=2"), "{summary}");
    assert!(summary.contains("reach.episodes=3"), "{summary}");

    // Again: nothing to do.
    let o = kcacc(&args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("0 ran, 4 complete already, 0 failed"),
        "{}",
        text(&o)
    );

    // One job's results lost and its directory holding another run's plan, which `kcacc
    // run --resume` refuses: that job fails, the others are still complete, and the
    // report lists it.
    let (bad_id, bad_seed) = &jobs[1];
    let bad_dir = out.join("jobs").join(bad_id);
    std::fs::remove_dir_all(&bad_dir).unwrap();
    std::fs::create_dir_all(&bad_dir).unwrap();
    std::fs::write(bad_dir.join("plan.json"), "{\"not\": \"this run\"}\n").unwrap();
    let o = kcacc(&args);
    assert_eq!(o.status.code(), Some(1), "a job failed: {}", text(&o));
    let t = text(&o);
    assert!(t.contains("0 ran, 3 complete already, 1 failed"), "{t}");
    assert!(t.contains(&format!("job #1 {bad_id}")), "{t}");
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(summary.contains("Jobs that failed (1)"), "{summary}");
    assert!(summary.contains(bad_id.as_str()), "{summary}");
    assert!(
        summary.contains("reach.episodes=2"),
        "the complete jobs still report: {summary}"
    );

    // Repaired, the same command runs only the job that failed.
    std::fs::remove_dir_all(&bad_dir).unwrap();
    let o = kcacc(&args);
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("1 ran, 3 complete already, 0 failed"), "{t}");
    assert!(finished(&bad_dir, bad_seed));
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(!summary.contains("failed"), "{summary}");

    // `kcacc report` on the sweep directory itself reports its grid points.
    std::fs::remove_dir_all(out.join("report")).unwrap();
    let o = kcacc(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(
        summary.contains("| tiny (reach.episodes=2) | 2 |"),
        "{summary}"
    );
    assert!(
        summary.contains("| tiny (reach.episodes=3) | 2 |"),
        "{summary}"
    );
}
