//! Grid expansion, job ids, the sweep directory and the local runner's bookkeeping, over a
//! fake compiler and fake runners (the language and the trainer are tested elsewhere).

mod sweep_support;

use kcac::sweep::layout::{jobs_tsv, SweepDir};
use kcac::sweep::{expand, run_local, Event, ExpandError, JobOutcome, JobPaths, JobRunner};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use sweep_support::*;

fn ids(exp: &kcac::sweep::Expansion) -> BTreeMap<String, String> {
    exp.jobs
        .iter()
        .map(|j| {
            (
                format!(
                    "{} seed={}",
                    kcac::sweep::spec::settings_text(&j.settings),
                    j.seed
                ),
                j.id.to_string(),
            )
        })
        .collect()
}

#[test]
fn the_grid_is_every_point_times_every_seed_in_order() {
    let spec = grasp_stack_spec(
        vec![60, 300, 1200],
        &["lr_1e5", "lr_5e5", "lr_1e4"],
        vec![0, 1],
    );
    let exp = expand(&spec, &fake_compile).unwrap();
    assert_eq!(exp.jobs.len(), 18);
    assert_eq!(exp.seeds, [0, 1]);
    let first: Vec<String> = exp
        .jobs
        .iter()
        .take(3)
        .map(|j| {
            format!(
                "{} {}",
                kcac::sweep::spec::settings_text(&j.settings),
                j.seed
            )
        })
        .collect();
    assert_eq!(
        first,
        [
            "grasp.episodes=60 stack.params=lr_1e5 0",
            "grasp.episodes=60 stack.params=lr_1e5 1",
            "grasp.episodes=60 stack.params=lr_5e5 0"
        ]
    );
    for (i, j) in exp.jobs.iter().enumerate() {
        assert_eq!(j.index, i);
        assert_eq!(
            j.plan.seeds,
            [j.seed],
            "each job's plan runs its own seed only"
        );
        assert!(kcac::sweep::JobId::is_well_formed(&j.id.0), "{}", j.id);
    }
    let distinct: BTreeSet<_> = exp.jobs.iter().map(|j| &j.id).collect();
    assert_eq!(distinct.len(), 18);
    // The values reached the plans.
    let j = &exp.jobs[17];
    assert_eq!(j.plan.stages[0].max_episodes, 1200);
    assert_eq!(j.plan.stages[1].params.name, "lr_1e4");
}

#[test]
fn ids_are_stable_and_one_changed_value_changes_only_its_jobs() {
    let base = grasp_stack_spec(vec![60, 300, 1200], &["lr_1e5", "lr_1e4"], vec![0, 1, 2]);
    let a = ids(&expand(&base, &fake_compile).unwrap());
    let again = ids(&expand(&base, &fake_compile).unwrap());
    assert_eq!(a, again, "re-expanding gives the same ids");

    let changed = grasp_stack_spec(vec![60, 360, 1200], &["lr_1e5", "lr_1e4"], vec![0, 1, 2]);
    let b = ids(&expand(&changed, &fake_compile).unwrap());
    for (label, id) in &a {
        if label.contains("grasp.episodes=300") {
            assert!(
                !b.values().any(|v| v == id),
                "{label}: a job of the replaced value survived"
            );
        } else {
            assert_eq!(
                b.get(label),
                Some(id),
                "{label}: an unaffected job changed id"
            );
        }
    }
    // Adding a seed adds jobs and leaves the others alone.
    let more = grasp_stack_spec(vec![60, 300, 1200], &["lr_1e5", "lr_1e4"], vec![0, 1, 2, 3]);
    let c = ids(&expand(&more, &fake_compile).unwrap());
    assert_eq!(c.len(), a.len() + 6);
    for (label, id) in &a {
        assert_eq!(c.get(label), Some(id), "{label}");
    }
}

#[test]
fn ids_ignore_the_source_hash_docs_and_lines_but_not_what_runs() {
    let p = plan(
        vec![
            stage("grasp", 60, "lr_1e4", "1e-4", 3),
            stage("stack", 2500, "lr_1e5", "1e-5", 4),
        ],
        vec![0],
    );
    let id = kcac::sweep::job_id(&p, 0);
    let mut cosmetic = p.clone();
    cosmetic.source.sha256 = "cd".repeat(32);
    cosmetic.source.file = "elsewhere.kcac".into();
    cosmetic.doc = Some("a new comment".into());
    cosmetic.tasks[0].doc = None;
    cosmetic.stages[0].provenance[0].origin = kcac::plan::Origin::Explicit {
        line: 99,
        file: Some("other.kcac".into()),
    };
    assert_eq!(kcac::sweep::job_id(&cosmetic, 0), id);

    assert_ne!(kcac::sweep::job_id(&p, 1), id, "the seed is part of the id");
    let mut lr = p.clone();
    lr.stages[1].params.learning_rate = num("2e-5");
    assert_ne!(kcac::sweep::job_id(&lr, 0), id);
    let mut reward = p.clone();
    reward.tasks[1].reward_scale = 1.0;
    assert_ne!(kcac::sweep::job_id(&reward, 0), id);
}

#[test]
fn an_invalid_value_is_reported_with_its_jobs_before_anything_runs() {
    let spec = grasp_stack_spec(vec![60, 0], &["lr_1e5", "lr_1e4"], vec![0, 1]);
    let err = expand(&spec, &fake_compile).unwrap_err();
    let ExpandError::Invalid {
        failures, points, ..
    } = &err
    else {
        panic!("{err:?}")
    };
    assert_eq!(*points, 4);
    assert_eq!(failures.len(), 2);
    assert_eq!(failures[0].point, 2);
    assert_eq!(failures[0].jobs, 4..6);
    assert_eq!(
        err.to_string(),
        "sweep `grasp_stack_grid`: 2 of 4 grid points make an invalid curriculum; nothing was run\n  \
         jobs #4–#5 (grasp.episodes=0 stack.params=lr_1e5):\n    \
         line 12: stage `grasp` runs for 0 episodes; a stage needs at least one\n  \
         jobs #6–#7 (grasp.episodes=0 stack.params=lr_1e4):\n    \
         line 12: stage `grasp` runs for 0 episodes; a stage needs at least one"
    );
}

#[test]
fn two_points_that_run_the_same_thing_are_refused() {
    let spec = grasp_stack_spec(vec![60, 60], &["lr_1e4"], vec![0]);
    let err = expand(&spec, &fake_compile).unwrap_err();
    assert!(matches!(err, ExpandError::Duplicate { .. }), "{err:?}");
    assert!(err.to_string().contains("give the same job"), "{err}");
}

#[test]
fn no_seeds_anywhere_is_an_error() {
    let mut spec = grasp_stack_spec(vec![60], &["lr_1e4"], vec![]);
    spec.seeds = Some(vec![]);
    assert!(matches!(
        expand(&spec, &fake_compile),
        Err(ExpandError::NoSeeds { .. })
    ));
}

#[test]
fn the_sweep_directory_holds_plans_a_manifest_and_a_job_table() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("sw");
    let spec = grasp_stack_spec(vec![60, 300], &["lr_1e5"], vec![0, 1]);
    let exp = expand(&spec, &fake_compile).unwrap();
    let dir = SweepDir::new(&root);
    let m = dir.write(&exp).unwrap();
    assert_eq!(m.jobs.len(), 4);
    assert_eq!(dir.read_manifest().unwrap(), m);
    let tsv = std::fs::read_to_string(root.join("jobs.tsv")).unwrap();
    assert_eq!(tsv, jobs_tsv(&m));
    assert_eq!(tsv.lines().count(), 5);
    let row: Vec<&str> = tsv.lines().nth(2).unwrap().split('\t').collect();
    assert_eq!(
        row,
        [
            "1",
            m.jobs[1].id.0.as_str(),
            "1",
            &format!("plans/{}.json", m.jobs[1].id),
            &format!("jobs/{}", m.jobs[1].id)
        ]
    );
    for j in &exp.jobs {
        let text = std::fs::read_to_string(root.join(format!("plans/{}.json", j.id))).unwrap();
        assert_eq!(text, kcac::sweep::layout::plan_json(&j.plan));
    }

    // Results survive re-expansion with one value changed; the manifest follows the grid.
    let kept = root.join(&m.jobs[0].dir);
    std::fs::create_dir_all(&kept).unwrap();
    std::fs::write(kept.join("plan.json"), "{}").unwrap();
    let spec2 = grasp_stack_spec(vec![60, 360], &["lr_1e5"], vec![0, 1]);
    let m2 = dir.write(&expand(&spec2, &fake_compile).unwrap()).unwrap();
    assert_eq!(m2.jobs[0].id, m.jobs[0].id);
    assert!(kept.join("plan.json").exists());

    // Another sweep, or a directory that is not a sweep's, is refused.
    let mut other = spec.clone();
    other.name = "other".into();
    let e = dir
        .write(&expand(&other, &fake_compile).unwrap())
        .unwrap_err();
    assert!(
        e.to_string().contains("holds sweep `grasp_stack_grid`"),
        "{e}"
    );
    let foreign = tmp.path().join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "x").unwrap();
    let e = SweepDir::new(&foreign).write(&exp).unwrap_err();
    assert!(
        e.to_string()
            .contains("is not empty and holds no sweep.json"),
        "{e}"
    );
}

/// A runner whose jobs "train" by writing a marker; some jobs fail, some were complete.
struct FakeRunner {
    fail: BTreeSet<String>,
    /// Jobs that stop half-way the first time they run (their dir has plan.json, no DONE).
    stop_once: Mutex<BTreeSet<String>>,
    ran: Mutex<Vec<(String, bool)>>,
    reported: Mutex<Vec<(Vec<PathBuf>, PathBuf)>>,
}

impl FakeRunner {
    fn new(fail: &[&str]) -> FakeRunner {
        FakeRunner {
            fail: fail.iter().map(|s| s.to_string()).collect(),
            stop_once: Mutex::new(BTreeSet::new()),
            ran: Mutex::new(Vec::new()),
            reported: Mutex::new(Vec::new()),
        }
    }
}

impl JobRunner for FakeRunner {
    fn is_complete(&self, job: &JobPaths) -> bool {
        job.dir.join("DONE").exists()
    }

    fn run(&self, job: &JobPaths) -> Result<(), String> {
        let resumed = job.dir.join("plan.json").exists();
        self.ran.lock().unwrap().push((job.id.0.clone(), resumed));
        std::fs::create_dir_all(&job.dir).unwrap();
        std::fs::copy(&job.plan, job.dir.join("plan.json")).unwrap();
        if self.fail.contains(&job.id.0) {
            return Err(format!(
                "kcacc run exited with status 1: seed {} diverged",
                job.seed
            ));
        }
        if self.stop_once.lock().unwrap().remove(&job.id.0) {
            return Ok(()); // ended without finishing
        }
        std::fs::write(job.dir.join("DONE"), "").unwrap();
        Ok(())
    }

    fn report(&self, dirs: &[PathBuf], out: &Path) -> Result<(), String> {
        self.reported
            .lock()
            .unwrap()
            .push((dirs.to_vec(), out.to_path_buf()));
        Ok(())
    }
}

#[test]
fn the_local_runner_skips_complete_jobs_resumes_the_rest_and_survives_failures() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = grasp_stack_spec(vec![60, 300, 1200], &["lr_1e5", "lr_1e4"], vec![0]);
    let exp = expand(&spec, &fake_compile).unwrap();
    let dir = SweepDir::new(tmp.path().join("sw"));
    let m = dir.write(&exp).unwrap();
    let id = |i: usize| m.jobs[i].id.0.clone();

    // Job 0 finished earlier; job 1 was interrupted (plan.json, no DONE); job 3 fails.
    let j0 = dir.job_paths(&m.jobs[0]);
    std::fs::create_dir_all(&j0.dir).unwrap();
    std::fs::write(j0.dir.join("DONE"), "").unwrap();
    let j1 = dir.job_paths(&m.jobs[1]);
    std::fs::create_dir_all(&j1.dir).unwrap();
    std::fs::write(j1.dir.join("plan.json"), "{}").unwrap();

    let runner = FakeRunner::new(&[&id(3)]);
    runner.stop_once.lock().unwrap().insert(id(4));
    let events = Mutex::new(Vec::new());
    let stop = AtomicBool::new(false);
    let summary = run_local(&dir, &m, &runner, 2, &stop, &|e| {
        let line = match e {
            Event::Started { job, resuming } => format!("start {} resuming={resuming}", job.index),
            Event::Finished { job, outcome } => format!("end {} {outcome:?}", job.index),
        };
        events.lock().unwrap().push(line);
    });

    let outcomes: Vec<&JobOutcome> = summary.outcomes.iter().map(|(_, o)| o).collect();
    assert_eq!(outcomes[0], &JobOutcome::Skipped);
    assert_eq!(outcomes[1], &JobOutcome::Completed);
    assert_eq!(outcomes[2], &JobOutcome::Completed);
    assert!(matches!(outcomes[3], JobOutcome::Failed(e) if e.contains("diverged")));
    assert!(matches!(outcomes[4], JobOutcome::Failed(e) if e.contains("without finishing")));
    assert_eq!(outcomes[5], &JobOutcome::Completed);
    assert_eq!(summary.failed().len(), 2);
    assert_eq!(summary.complete_dirs().len(), 4);

    let mut ran = runner.ran.lock().unwrap().clone();
    ran.sort();
    let mut expected = vec![
        (id(1), true),
        (id(2), false),
        (id(3), false),
        (id(4), false),
        (id(5), false),
    ];
    expected.sort();
    assert_eq!(ran, expected, "job 0 was skipped, job 1 resumed");
    let ev = events.lock().unwrap();
    assert!(ev.contains(&"start 1 resuming=true".to_string()), "{ev:?}");
    assert!(ev.contains(&"end 0 Skipped".to_string()), "{ev:?}");

    // A second pass runs only what is still incomplete, resuming it.
    let runner2 = FakeRunner::new(&[]);
    let summary2 = run_local(&dir, &m, &runner2, 1, &stop, &|_| {});
    let ran2 = runner2.ran.lock().unwrap().clone();
    let mut ran2_sorted = ran2.clone();
    ran2_sorted.sort();
    let mut exp2 = vec![(id(3), true), (id(4), true)];
    exp2.sort();
    assert_eq!(ran2_sorted, exp2);
    assert_eq!(summary2.count(|o| *o == JobOutcome::Skipped), 4);
    assert!(summary2.failed().is_empty());
}

#[test]
fn a_stop_request_starts_no_new_jobs() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = grasp_stack_spec(vec![60, 300], &["lr_1e4"], vec![0]);
    let dir = SweepDir::new(tmp.path().join("sw"));
    let m = dir.write(&expand(&spec, &fake_compile).unwrap()).unwrap();
    let runner = FakeRunner::new(&[]);
    let stop = AtomicBool::new(true);
    let summary = run_local(&dir, &m, &runner, 1, &stop, &|_| {});
    assert!(summary
        .outcomes
        .iter()
        .all(|(_, o)| *o == JobOutcome::Stopped));
    assert!(runner.ran.lock().unwrap().is_empty());
}

#[test]
fn the_combined_report_has_one_line_per_point_with_a_complete_job() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = grasp_stack_spec(vec![60, 300, 1200], &["lr_1e4"], vec![0, 1]);
    let dir = SweepDir::new(tmp.path().join("sw"));
    let m = dir.write(&expand(&spec, &fake_compile).unwrap()).unwrap();
    // Point 1 (300 episodes) has both its jobs failing; the others have theirs complete.
    let runner = FakeRunner::new(&[&m.jobs[2].id.0, &m.jobs[3].id.0]);
    let stop = AtomicBool::new(false);
    let summary = run_local(&dir, &m, &runner, 1, &stop, &|_| {});
    let out = kcac::sweep::combined_report(&dir, &m, &summary, &runner).unwrap();
    assert_eq!(out, Some(dir.report_dir()));
    let reported = runner.reported.lock().unwrap();
    let (dirs, to) = &reported[0];
    let root = dir.root();
    assert_eq!(
        dirs,
        &vec![
            root.join("points/grasp.episodes=60,stack.params=lr_1e4"),
            root.join("points/grasp.episodes=1200,stack.params=lr_1e4")
        ]
    );
    assert_eq!(to, &dir.report_dir());
}

#[test]
fn each_point_has_a_report_view_of_its_jobs() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = grasp_stack_spec(vec![60, 300], &["lr_1e5"], vec![0, 1]);
    let exp = expand(&spec, &fake_compile).unwrap();
    let dir = SweepDir::new(tmp.path().join("sw"));
    let m = dir.write(&exp).unwrap();
    assert_eq!(m.points.len(), 2);
    let p = &m.points[1];
    assert_eq!(p.dir, "points/grasp.episodes=300,stack.params=lr_1e5");
    assert_eq!(p.jobs, vec![m.jobs[2].id.clone(), m.jobs[3].id.clone()]);
    let view = dir.root().join(&p.dir);
    // The view's plan is the point's plan with all its seeds.
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(view.join("plan.json")).unwrap()).unwrap();
    assert_eq!(plan["seeds"], serde_json::json!([0, 1]));
    assert_eq!(plan["stages"][0]["max_episodes"], 300);
    // seed_<s> leads to the job's own seed directory (dangling until the job runs).
    let job = dir.job_paths(&m.jobs[3]);
    std::fs::create_dir_all(job.dir.join("seed_1")).unwrap();
    std::fs::write(job.dir.join("seed_1/episodes.csv"), "x").unwrap();
    assert_eq!(
        std::fs::read_to_string(view.join("seed_1/episodes.csv")).unwrap(),
        "x"
    );
    assert!(!view.join("seed_0/episodes.csv").exists());
    let tsv = std::fs::read_to_string(dir.root().join("points.tsv")).unwrap();
    assert_eq!(
        tsv.lines().nth(2).unwrap(),
        format!("1\t{}\t{},{}", p.dir, m.jobs[2].id, m.jobs[3].id)
    );

    // Re-expanding with a value replaced drops that point's view and keeps the rest.
    let spec2 = grasp_stack_spec(vec![60, 360], &["lr_1e5"], vec![0, 1]);
    dir.write(&expand(&spec2, &fake_compile).unwrap()).unwrap();
    assert!(!view.exists());
    assert!(dir
        .root()
        .join("points/grasp.episodes=360,stack.params=lr_1e5/plan.json")
        .exists());
    assert!(dir
        .root()
        .join("points/grasp.episodes=60,stack.params=lr_1e5/plan.json")
        .exists());
}
