//! Resume checkpoints: the executor's position with the logs' lengths (synced first) and the
//! learner's state, rotated in by `checkpoint::save`.

use super::Worker;
use crate::run::checkpoint::{self, LogLengths};
use crate::run::error::RunError;
use crate::rundir::{self, CheckpointKind, Event};
use std::time::Instant;

impl Worker<'_> {
    /// Write a resume checkpoint of the current state (`with_partial`: the episode in
    /// progress, whose actions are in `self.actions`).
    pub(super) fn checkpoint(
        &mut self,
        kind: CheckpointKind,
        with_partial: bool,
    ) -> Result<(), RunError> {
        self.state.stage_episodes = self.tracker.episodes();
        self.state.recent = self.tracker.recent();
        self.state.elapsed_s = self.elapsed();
        if !with_partial {
            self.state.partial = None;
        }
        let cps = self.ctx.dir.checkpoints(self.seed);
        self.emit(Event::Checkpoint {
            kind,
            path: self.ctx.dir.relative(&rundir::latest_dir(&cps)),
            stage: self.state.stage + 1,
            episode: self.state.episodes,
            env_steps: self.state.env_steps,
            partial_steps: self.state.partial.as_ref().map(|p| p.steps),
        })?;
        for log in [&self.episodes_log, &self.evals_log, &self.events.log] {
            log.sync()?;
        }
        self.state.logs = LogLengths {
            episodes: self.episodes_log.len(),
            evals: self.evals_log.len(),
            events: self.events.log.len(),
        };
        let agent = if self.state.finished {
            None
        } else {
            Some(self.agent.as_ref())
        };
        checkpoint::save(&cps, &self.state, agent, &self.actions)?;
        self.last_checkpoint = Instant::now();
        self.episodes_since_checkpoint = 0;
        Ok(())
    }
}
