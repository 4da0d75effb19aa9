//! Running a sweep on this machine: every job that is not complete, `jobs` at a time, each
//! resumed from where it stopped; a failing job does not stop the others.
//!
//! How a job is run and how completeness is judged is a [`JobRunner`]: the CLI's runs
//! `kcacc run … --resume` in a child process per job (a crash or panic in one job cannot
//! take the others down, and each job's output goes to its own log); tests use fakes.

use super::layout::{JobPaths, Manifest, SweepDir};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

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
                        resuming: crate::run::RunDir::new(&job.dir).plan_path().exists(),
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
