//! The real [`JobRunner`]: each job is `kcacc run <plan> --seed S --out <jobdir> --resume`
//! in a child process, its output appended to the job's log; the combined report is
//! `kcacc report <dirs> --out <dir>`.
//!
//! A child process per job keeps jobs apart: one that crashes, panics or runs out of memory
//! takes no other job with it, and each has its own compute-thread settings and log.

use super::layout::JobPaths;
use super::local::JobRunner;
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Lines of a failed job's log quoted in its error.
const TAIL_LINES: usize = 6;

pub struct ProcessRunner {
    /// The kcacc binary to run (normally this one).
    pub kcacc: PathBuf,
    /// Whether a run directory holds a finished run of `seed`.
    pub is_finished: fn(&Path, u64) -> bool,
}

impl ProcessRunner {
    fn log_file(&self, log: &Path) -> Result<fs::File, String> {
        if let Some(dir) = log.parent() {
            fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .map_err(|e| format!("cannot open {}: {e}", log.display()))
    }

    /// `kcacc ARGS` with stdout and stderr appended to `log_path` after a `=== header`
    /// line; `Ok` when it exited 0, else the reason it did not with the log's tail.
    fn run_logged(&self, args: &[String], log_path: &Path, header: &str) -> Result<(), String> {
        let mut log = self.log_file(log_path)?;
        let _ = writeln!(log, "=== {header}");
        let err_log = log
            .try_clone()
            .map_err(|e| format!("cannot open {}: {e}", log_path.display()))?;
        let status = Command::new(&self.kcacc)
            .args(args)
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(err_log)
            .status()
            .map_err(|e| format!("cannot start {}: {e}", self.kcacc.display()))?;
        if status.success() {
            return Ok(());
        }
        let how = match status.code() {
            Some(c) => format!("exit status {c}"),
            None => "killed by a signal".to_string(),
        };
        Err(format!(
            "kcacc {} failed ({how}); log {}:{}",
            args.first().map_or("", String::as_str),
            log_path.display(),
            tail(log_path, TAIL_LINES)
        ))
    }
}

/// The last `n` non-empty lines of a file, indented, for an error message.
pub fn tail(path: &Path, n: usize) -> String {
    let text = fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let start = lines.len().saturating_sub(n);
    lines[start..]
        .iter()
        .map(|l| format!("\n      | {l}"))
        .collect()
}

impl JobRunner for ProcessRunner {
    fn is_complete(&self, job: &JobPaths) -> bool {
        (self.is_finished)(&job.dir, job.seed)
    }

    fn run(&self, job: &JobPaths) -> Result<(), String> {
        let args: Vec<String> = vec![
            "run".into(),
            job.plan.display().to_string(),
            "--seed".into(),
            job.seed.to_string(),
            "--out".into(),
            job.dir.display().to_string(),
            "--resume".into(),
        ];
        self.run_logged(&args, &job.log, &format!("kcacc {}", args.join(" ")))
    }

    fn report(&self, dirs: &[PathBuf], out: &Path) -> Result<(), String> {
        let mut args = vec!["report".to_string()];
        args.extend(dirs.iter().map(|d| d.display().to_string()));
        args.extend(["--out".to_string(), out.display().to_string()]);
        let header = format!(
            "kcacc report ({} run directories) --out {}",
            dirs.len(),
            out.display()
        );
        self.run_logged(&args, &out.with_extension("log"), &header)
    }
}

/// Whether a run directory holds a finished run of `seed`: its `plan.json` is there and the
/// seed's `events.jsonl` records `finished` (the run's last event, written once every stage
/// has run); see [`crate::rundir::RunDir::seed_finished`].
pub fn run_finished(dir: &Path, seed: u64) -> bool {
    crate::rundir::RunDir::new(dir).seed_finished(seed)
}
