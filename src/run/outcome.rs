//! How a run ended, for people: a line per seed and the next command to type. The CLI
//! prints these; the words live here so that every front end says the same.

use super::{latest_dir, previous_dir, RunError, RunSummary, SeedOutcome, STATE_JSON};
use crate::text::{duration, shell_word};
use std::path::Path;

/// How the run as a whole ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Done,
    /// Some seed has work left; `--resume` continues it.
    Interrupted,
    /// Some seed failed.
    Failed,
}

impl RunSummary {
    pub fn ending(&self) -> Ending {
        if self.failures().next().is_some() {
            Ending::Failed
        } else if self.interrupted() {
            Ending::Interrupted
        } else {
            Ending::Done
        }
    }

    /// One line per seed, in the plan's order; a failure that can be worked around has a
    /// `help:` line under it.
    pub fn seed_lines(&self) -> Vec<String> {
        self.seeds
            .iter()
            .map(|(seed, outcome)| match outcome {
                SeedOutcome::Finished {
                    episodes,
                    env_steps,
                    elapsed_s,
                } => format!(
                    "seed {seed}: finished, {episodes} episodes, {env_steps} env steps, {}",
                    duration(*elapsed_s)
                ),
                SeedOutcome::AlreadyFinished => format!("seed {seed}: already finished"),
                SeedOutcome::Interrupted {
                    episodes,
                    env_steps,
                } => format!(
                    "seed {seed}: interrupted after {episodes} episodes ({env_steps} env steps), checkpoint written"
                ),
                SeedOutcome::NotStarted => format!("seed {seed}: not started"),
                SeedOutcome::Failed(e) => match previous_checkpoint_hint(e) {
                    Some(help) => format!("seed {seed}: FAILED: {e}\n  help: {help}"),
                    None => format!("seed {seed}: FAILED: {e}"),
                },
            })
            .collect()
    }

    /// The closing line: what to type next. `out` is the run directory as the user named it.
    pub fn closing_line(&self, out: &Path) -> String {
        let dir = shell_word(&out.display().to_string());
        match self.ending() {
            Ending::Failed => format!(
                "kcacc run: once the error above is dealt with, `kcacc run {dir} --resume` \
                 continues the seeds that did not finish (`--force` starts the run over)"
            ),
            Ending::Interrupted => format!("kcacc run: to continue: kcacc run {dir} --resume"),
            Ending::Done => format!(
                "kcacc run: done; logs in {} (plots: kcacc report {dir})",
                out.display()
            ),
        }
    }
}

/// When the newest checkpoint cannot be used but the one before it is there, how to resume
/// from that one (kcacc never drops a checkpoint by itself: the user decides).
fn previous_checkpoint_hint(e: &RunError) -> Option<String> {
    let RunError::Resume { dir, .. } = e else {
        return None;
    };
    let (latest, previous) = (latest_dir(dir), previous_dir(dir));
    if !latest.exists() || !previous.join(STATE_JSON).is_file() {
        return None;
    }
    let latest = shell_word(&latest.display().to_string());
    Some(format!(
        "the checkpoint before it is in {}; to resume from that one, move the newest aside \
         (`mv {latest} {latest}.bad`) and run --resume again: the logs are cut back to it and \
         the episodes after it are trained again, identically",
        previous.display()
    ))
}
