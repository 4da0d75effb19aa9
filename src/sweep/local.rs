//! Running a sweep on this machine: every job that is not complete, `jobs` at a time, each
//! resumed from where it stopped; a failing job does not stop the others.
//!
//! How a job is run and how completeness is judged is a [`JobRunner`]: the CLI's runs
//! `kcacc run … --resume` in a child process per job (a crash or panic in one job cannot
//! take the others down, and each job's output goes to its own log); tests use fakes.

use super::layout::{JobPaths, Manifest, SweepDir};
use super::spec::settings_text;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

pub trait JobRunner: Sync {
    /// Has this job's run finished (every stage of its seed, results written)?
    fn is_complete(&self, job: &JobPaths) -> bool;
    /// Run the job, or continue it from its last checkpoint. `Err`: why it failed, for
    /// people (a line or a few).
    fn run(&self, job: &JobPaths) -> Result<(), String>;
    /// The combined report over run directories, into `out`.
    fn report(&self, dirs: &[PathBuf], out: &Path) -> Result<(), String>;
}

#[derive(Debug, Clone, PartialEq)]
pub enum JobOutcome {
    /// Already complete: not run again.
    Skipped,
    /// Ran (or resumed) to completion now.
    Completed,
    Failed(String),
    /// Not started (or not finished) because a stop was asked for.
    Stopped,
}

/// Something for the caller to show while the sweep runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Event<'a> {
    Started {
        job: &'a JobPaths,
        resuming: bool,
    },
    Finished {
        job: &'a JobPaths,
        outcome: &'a JobOutcome,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct LocalSummary {
    /// In job order.
    pub outcomes: Vec<(JobPaths, JobOutcome)>,
}

impl LocalSummary {
    pub fn count(&self, pred: impl Fn(&JobOutcome) -> bool) -> usize {
        self.outcomes.iter().filter(|(_, o)| pred(o)).count()
    }

    pub fn failed(&self) -> Vec<(&JobPaths, &str)> {
        self.outcomes
            .iter()
            .filter_map(|(j, o)| match o {
                JobOutcome::Failed(e) => Some((j, e.as_str())),
                _ => None,
            })
            .collect()
    }

    /// Run directories of the jobs that are complete now.
    pub fn complete_dirs(&self) -> Vec<PathBuf> {
        self.outcomes
            .iter()
            .filter(|(_, o)| matches!(o, JobOutcome::Skipped | JobOutcome::Completed))
            .map(|(j, _)| j.dir.clone())
            .collect()
    }
}

/// Run every job of `manifest` that is not complete, at most `jobs` at once, in job order.
/// `stop` is polled between jobs (a running job is stopped by its own signal handling).
pub fn run_local(
    dir: &SweepDir,
    manifest: &Manifest,
    runner: &dyn JobRunner,
    jobs: usize,
    stop: &AtomicBool,
    on_event: &(dyn Fn(Event<'_>) + Sync),
) -> LocalSummary {
    let all: Vec<JobPaths> = manifest.jobs.iter().map(|j| dir.job_paths(j)).collect();
    let outcomes: Vec<Mutex<Option<JobOutcome>>> = all.iter().map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let workers = jobs.clamp(1, all.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(job) = all.get(i) else { break };
                let outcome = if runner.is_complete(job) {
                    JobOutcome::Skipped
                } else if stop.load(Ordering::SeqCst) {
                    JobOutcome::Stopped
                } else {
                    on_event(Event::Started {
                        job,
                        resuming: crate::rundir::RunDir::new(&job.dir).plan_path().exists(),
                    });
                    match runner.run(job) {
                        Ok(()) if runner.is_complete(job) => JobOutcome::Completed,
                        Ok(()) if stop.load(Ordering::SeqCst) => JobOutcome::Stopped,
                        Ok(()) => JobOutcome::Failed(
                            "the run ended without finishing (see its log)".into(),
                        ),
                        Err(_) if stop.load(Ordering::SeqCst) => JobOutcome::Stopped,
                        Err(e) => JobOutcome::Failed(e),
                    }
                };
                on_event(Event::Finished {
                    job,
                    outcome: &outcome,
                });
                *outcomes[i]
                    .lock()
                    .expect("no worker panics while holding it") = Some(outcome);
            });
        }
    });
    LocalSummary {
        outcomes: all
            .into_iter()
            .zip(outcomes)
            .map(|(j, o)| {
                (
                    j,
                    o.into_inner()
                        .expect("not poisoned")
                        .expect("every job was visited"),
                )
            })
            .collect(),
    }
}

/// The combined report, into `DIR/report`: one line per grid point that has a complete
/// job (its seeds pooled, through the point's view in `points/`). `Ok(None)`: no job is
/// complete, so there is nothing to report.
pub fn combined_report(
    dir: &SweepDir,
    manifest: &Manifest,
    summary: &LocalSummary,
    runner: &dyn JobRunner,
) -> Result<Option<PathBuf>, String> {
    let complete: std::collections::HashSet<&super::id::JobId> = summary
        .outcomes
        .iter()
        .filter(|(_, o)| matches!(o, JobOutcome::Skipped | JobOutcome::Completed))
        .map(|(j, _)| &j.id)
        .collect();
    let dirs: Vec<PathBuf> = manifest
        .points
        .iter()
        .filter(|p| p.jobs.iter().any(|j| complete.contains(j)))
        .map(|p| dir.root().join(&p.dir))
        .collect();
    let failed = summary.failed();
    if dirs.is_empty() && failed.is_empty() {
        return Ok(None);
    }
    let out = dir.report_dir();
    if !dirs.is_empty() {
        runner.report(&dirs, &out)?;
    }
    if !failed.is_empty() {
        append_failures(&out.join("summary.md"), &failed)?;
    }
    Ok(Some(out))
}

/// The jobs that failed, as a section of the report's `summary.md` (written after the
/// report of the complete jobs, so the report says what it leaves out).
fn append_failures(summary: &Path, failed: &[(&JobPaths, &str)]) -> Result<(), String> {
    use std::io::Write;
    let mut text = format!("\n## Jobs that failed ({})\n\n", failed.len());
    for (job, error) in failed {
        text.push_str(&format!(
            "- job #{} `{}` ({} seed={}): {}\n",
            job.index,
            job.id,
            super::spec::settings_text(&job.settings),
            job.seed,
            error.trim().replace('\n', "\n  ")
        ));
    }
    if let Some(parent) = summary.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(summary)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .map_err(|e| format!("cannot write {}: {e}", summary.display()))
}

/// What [`sweep_here`] did: every job's outcome, and the combined report (`Ok(None)`: no job
/// is complete, or the sweep was stopped before the report).
#[derive(Debug)]
pub struct HereRun {
    pub summary: LocalSummary,
    pub report: Result<Option<PathBuf>, String>,
}

impl HereRun {
    /// Every job is complete and the report was written.
    pub fn all_fine(&self) -> bool {
        self.report.is_ok()
            && self
                .summary
                .outcomes
                .iter()
                .all(|(_, o)| matches!(o, JobOutcome::Skipped | JobOutcome::Completed))
    }
}

/// `kcacc sweep --local`: write the sweep directory `dir`, run every job that is not
/// complete there (`jobs` at a time, each `kcacc run ... --resume` in a child process of the
/// binary `kcacc`), then the combined report. Once `stop` is set (the CLI sets it on Ctrl-C,
/// which reaches the running jobs too, so they checkpoint and stop) no new job starts.
/// Progress and the tally go to `say`, a line at a time. `Err`: the directory could not be
/// written.
pub fn sweep_here(
    exp: &super::Expansion,
    dir: &Path,
    jobs: usize,
    kcacc: PathBuf,
    stop: &AtomicBool,
    say: &(dyn Fn(&str) + Sync),
) -> Result<HereRun, super::layout::LayoutError> {
    let sweep_dir = SweepDir::new(dir);
    let manifest = sweep_dir.write(exp)?;
    let runner = super::ProcessRunner {
        kcacc,
        is_finished: super::run_finished,
    };
    let (total, done, started) = (manifest.jobs.len(), AtomicUsize::new(0), Instant::now());
    say(&format!(
        "{}, {jobs} at a time, in {}",
        exp.summary(),
        dir.display()
    ));
    let summary = run_local(&sweep_dir, &manifest, &runner, jobs, stop, &|e| match e {
        Event::Started { job, resuming } => say(&format!(
            "  start  #{} {} seed={} {}{}",
            job.index,
            job.id,
            job.seed,
            settings_text(&job.settings),
            if resuming { " (resuming)" } else { "" }
        )),
        Event::Finished { job, outcome } => {
            let n = done.fetch_add(1, Ordering::SeqCst) + 1;
            let what = match outcome {
                JobOutcome::Skipped => "complete already".to_string(),
                JobOutcome::Completed => "done".to_string(),
                JobOutcome::Stopped => "stopped".to_string(),
                JobOutcome::Failed(_) => format!("FAILED (log {})", job.log.display()),
            };
            say(&format!(
                "  [{n}/{total}] #{} {}: {what}",
                job.index, job.id
            ));
        }
    });
    let failed = summary.failed();
    let stopped = summary.count(|o| *o == JobOutcome::Stopped);
    say(&format!(
        "sweep `{}`: {} ran, {} complete already, {} failed, {stopped} not run ({:.0} s)",
        exp.sweep,
        summary.count(|o| *o == JobOutcome::Completed),
        summary.count(|o| *o == JobOutcome::Skipped),
        failed.len(),
        started.elapsed().as_secs_f64()
    ));
    for (job, error) in &failed {
        say(&format!(
            "  job #{} {} ({} seed={}): {error}",
            job.index,
            job.id,
            settings_text(&job.settings),
            job.seed
        ));
    }
    if stopped > 0 {
        say("stopped; run the same command again to continue");
        return Ok(HereRun {
            summary,
            report: Ok(None),
        });
    }
    let report = combined_report(&sweep_dir, &manifest, &summary, &runner);
    match &report {
        Ok(Some(out)) => say(&format!("report: {}", out.display())),
        Ok(None) => say("no job is complete: no report"),
        Err(_) => {}
    }
    Ok(HereRun { summary, report })
}
