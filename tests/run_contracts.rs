//! The run directory's contracts across versions. `tests/run_fixtures/v0_1_interrupted/` was
//! written by kcacc 0.1.0 before the typed events and rows (`kcacc run
//! tests/run_fixtures/tiny.kcac --seed 0 --stop-after-steps 28`: stage 1 done, interrupted
//! mid-way through stage 2's first episode). Today's typed readers take every line of it and
//! write each back byte for byte; `kcacc report` reads it and `kcacc run --resume` finishes it.

mod cli_support;
use cli_support::{kcacc, text};

use kcac::plan::RunnablePlan;
use kcac::run::{self, Event, InterruptedAt, Record, RunDir};
use std::fs;
use std::path::Path;

const SEED: u64 = 0;

fn fixture() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/run_fixtures/v0_1_interrupted")
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for entry in fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), &target).unwrap();
        }
    }
}

fn keys(line: &str) -> Vec<String> {
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    v.as_object().unwrap().keys().cloned().collect()
}

fn kind(line: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    v["event"].as_str().unwrap().to_string()
}

#[test]
fn old_logs_read_by_name_and_write_back_byte_for_byte() {
    let rd = RunDir::new(fixture());
    let path = rd.events(SEED);
    let text = fs::read_to_string(&path).unwrap();
    let records = run::parse_events(&text, &path).unwrap();
    assert_eq!(records.len(), text.lines().count());
    for (line, r) in text.lines().zip(&records) {
        let again = String::from_utf8(r.to_line().unwrap()).unwrap();
        assert_eq!(again.trim_end(), line);
    }
    let kinds: Vec<String> = text.lines().map(kind).collect();
    for k in [
        "seed_start",
        "stage_start",
        "transition",
        "stage_end",
        "evaluation",
    ] {
        assert!(
            kinds.iter().any(|x| x == k),
            "the fixture has no {k}: {kinds:?}"
        );
    }
    assert!(
        records.iter().any(|r| matches!(
            r.event,
            Event::Interrupted {
                during: InterruptedAt::Training {
                    partial_steps: Some(4),
                    ..
                },
                ..
            }
        )),
        "interrupted mid-episode"
    );
    assert_eq!(run::finished(&records), None);

    let old = fs::read(rd.episodes(SEED)).unwrap();
    let log = run::read_episodes(&rd.episodes(SEED)).unwrap();
    assert_eq!(log.basis, ["end", "goal2", "dist"]);
    assert_eq!(log.rows.len(), 3);
    let mut again = run::episodes_header(&log.basis).unwrap();
    for row in &log.rows {
        again.extend(row.record().unwrap());
    }
    assert_eq!(
        String::from_utf8(again).unwrap(),
        String::from_utf8(old).unwrap()
    );

    let old = fs::read(rd.evals(SEED)).unwrap();
    let evals = run::read_evals(&rd.evals(SEED)).unwrap();
    assert!(!evals.is_empty());
    let mut again = run::evals_header().unwrap();
    for row in &evals {
        again.extend(row.record().unwrap());
    }
    assert_eq!(
        String::from_utf8(again).unwrap(),
        String::from_utf8(old).unwrap()
    );
}

#[test]
fn an_old_run_directory_reports_and_resumes_to_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("old");
    copy_dir(&fixture(), &out);
    let rd = RunDir::new(&out);
    let before: Vec<Vec<u8>> = [rd.episodes(SEED), rd.evals(SEED), rd.events(SEED)]
        .iter()
        .map(|p| fs::read(p).unwrap())
        .collect();

    let o = kcacc(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("report/summary.md").exists(), "{}", text(&o));

    let o = kcacc(&["run", out.to_str().unwrap(), "--resume", "--quiet"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("seed 0: finished"), "{}", text(&o));

    // Nothing written before the interrupt was changed; the rest was appended.
    for (path, old) in [rd.episodes(SEED), rd.evals(SEED), rd.events(SEED)]
        .iter()
        .zip(&before)
    {
        let now = fs::read(path).unwrap();
        assert!(now.starts_with(old), "{} was rewritten", path.display());
        assert!(now.len() > old.len(), "{} did not grow", path.display());
    }
    let log = run::read_episodes(&rd.episodes(SEED)).unwrap();
    let stages: Vec<usize> = log.rows.iter().map(|r| r.stage).collect();
    assert_eq!(stages, [1, 1, 1, 2, 2, 2]);
    let path = rd.events(SEED);
    let text_now = fs::read_to_string(&path).unwrap();
    let records: Vec<Record> = run::parse_events(&text_now, &path).unwrap();
    assert!(run::finished(&records).is_some());
    assert!(rd.seed_finished(SEED));

    // The lines written today have the old lines' layout, kind by kind.
    let old_text = String::from_utf8(before[2].clone()).unwrap();
    let new_lines: Vec<&str> = text_now[old_text.len()..].lines().collect();
    let mut compared = 0;
    for old in old_text.lines() {
        if let Some(new) = new_lines.iter().find(|n| kind(n) == kind(old)) {
            assert_eq!(keys(new), keys(old), "{}", kind(old));
            compared += 1;
        }
    }
    assert!(compared >= 4, "only {compared} kinds in common");

    let o = kcacc(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn a_plan_is_checked_once_for_running_and_keeps_the_runner_s_words() {
    let tiny = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/run_fixtures/tiny.kcac");
    let plan = kcac::plan::compile_file(&tiny, None).unwrap();
    let r = RunnablePlan::new(plan.clone()).unwrap();
    let stage_tasks = r.stage_tasks();
    let tasks: Vec<&str> = stage_tasks.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(tasks, ["reach", "lift"]);
    let e = r.clone().with_seeds(vec![]).unwrap_err();
    assert_eq!(e.to_string(), "it has no seeds");
    let e = r.clone().with_seeds(vec![4, 2, 4]).unwrap_err();
    assert_eq!(e.to_string(), "seed 4 is listed twice");
    assert_eq!(e.issues[0].path.to_string(), "seeds[2]");
    assert_eq!(r.clone().with_seeds(vec![7]).unwrap().seeds, [7]);

    let mut none = plan.clone();
    none.stages.clear();
    let e = RunnablePlan::new(none).unwrap_err();
    assert_eq!(e.to_string(), "it has no stages");
    let mut bad = plan.clone();
    bad.stages[1].max_episodes = 9;
    bad.seeds = vec![1, 1];
    let e = RunnablePlan::new(bad.clone()).unwrap_err();
    assert_eq!(e.to_string(), "seed 1 is listed twice");
    bad.seeds = vec![1];
    let e = RunnablePlan::new(bad).unwrap_err();
    assert_eq!(e.issues[0].path.to_string(), "stages[1].max_episodes");
    assert!(e.to_string().contains("max_episodes 9"), "{e}");
    assert!(e.to_string().contains("(and 1 more problem)"), "{e}");

    // From the command line: exit 1, the runner's words, nothing written.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("none");
    let o = kcacc(&[
        "run",
        tiny.to_str().unwrap(),
        "--seeds",
        "0",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("error: the plan is not runnable: it has no seeds"),
        "{}",
        text(&o)
    );
    assert!(!out.exists());
}
