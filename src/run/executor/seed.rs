//! One seed's loop: training episodes and what follows each (an evaluation if due, the
//! stage's transition if it fired, a periodic checkpoint) until the last stage ends or a
//! stop is requested; and what every part of the worker shares (events, the clock, the
//! current stage, the progress line).

use super::episode::EpisodeEnd;
use super::{CheckpointEvery, SeedOutcome, Worker};
use crate::plan::{Stage, Task};
use crate::run::checkpoint::AfterEpisode;
use crate::run::error::RunError;
use crate::rundir::{CheckpointKind, Event, Fired, InterruptedAt, Phase};

impl<'a> Worker<'a> {
    /// Seconds since the seed started, over all its sessions.
    pub(super) fn elapsed(&self) -> f64 {
        self.elapsed_base + self.session_start.elapsed().as_secs_f64()
    }

    /// Append one event to `events.jsonl`, stamped with the time now.
    pub(super) fn emit(&mut self, event: Event) -> Result<(), RunError> {
        let elapsed = self.elapsed();
        Ok(self.events.emit(event, elapsed)?)
    }

    /// The plan's current stage.
    pub(super) fn stage(&self) -> &'a Stage {
        &self.ctx.plan.stages[self.state.stage]
    }

    /// The current stage's task.
    pub(super) fn task(&self) -> &'a Task {
        self.ctx.stage_tasks[self.state.stage]
    }

    /// The progress line: stage, the stage's episodes, environment steps.
    pub(super) fn describe(&self) {
        self.bar.describe(
            self.state.stage + 1,
            self.ctx.plan.stages.len(),
            &self.stage().task,
            self.tracker.episodes(),
            self.tracker.max_episodes(),
            self.state.env_steps,
        );
        self.bar.set_steps(self.state.env_steps);
    }

    /// The seed's run to its end, a stop request or a failure (logged as an `error` event,
    /// best effort, and returned).
    pub(super) fn run(mut self) -> Result<SeedOutcome, RunError> {
        let result = self.run_inner();
        if let Err(e) = &result {
            // Best effort: the error is returned either way.
            let _ = self.emit(Event::Error {
                message: e.to_string(),
            });
            self.bar.finish(&format!("failed: {e}"));
        }
        result
    }

    /// Episodes, each followed by what it calls for, until every stage has run (then a
    /// `finished` event and a final checkpoint) or a stop is requested (then a checkpoint).
    fn run_inner(&mut self) -> Result<SeedOutcome, RunError> {
        if let Some(pending) = self.state.after_episode.take() {
            if !self.after_episode(pending.fired)? {
                return Ok(self.interrupted());
            }
        }
        while !self.state.finished {
            if self.ctx.opts.stop.is_requested() {
                // Stopped after a resume but before replaying the episode the checkpoint had
                // interrupted: that episode goes back into the checkpoint, or the next resume
                // would start it over with its steps already counted.
                let partial_steps = self.replay.take().map(|(partial, actions)| {
                    let steps = partial.steps;
                    self.state.partial = Some(partial);
                    self.actions = actions;
                    steps
                });
                self.emit(Event::Interrupted {
                    episode: self.state.episodes,
                    during: InterruptedAt::Training {
                        env_steps: self.state.env_steps,
                        partial_steps,
                    },
                })?;
                self.checkpoint(CheckpointKind::Interrupt, partial_steps.is_some())?;
                return Ok(self.interrupted());
            }
            match self.train_episode()? {
                EpisodeEnd::Interrupted => return Ok(self.interrupted()),
                EpisodeEnd::Done(fired) => {
                    if !self.after_episode(fired)? {
                        return Ok(self.interrupted());
                    }
                }
            }
        }
        let elapsed_s = self.elapsed();
        self.emit(Event::Finished {
            episodes: self.state.episodes,
            env_steps: self.state.env_steps,
            wall_s: elapsed_s,
        })?;
        self.checkpoint(CheckpointKind::Final, false)?;
        self.bar.finish(&format!(
            "finished: {} episodes, {} env steps",
            self.state.episodes, self.state.env_steps
        ));
        Ok(SeedOutcome::Finished {
            episodes: self.state.episodes,
            env_steps: self.state.env_steps,
            elapsed_s,
        })
    }

    /// A seed stopped on request, its checkpoint written.
    fn interrupted(&self) -> SeedOutcome {
        self.bar.finish(&format!(
            "interrupted at episode {}; checkpoint written",
            self.state.episodes
        ));
        SeedOutcome::Interrupted {
            episodes: self.state.episodes,
            env_steps: self.state.env_steps,
        }
    }

    /// What follows a logged episode: evaluation if due, the stage transition if it fired,
    /// a periodic checkpoint. `false`: stopped on request (checkpoint written).
    fn after_episode(&mut self, fired: Option<Fired>) -> Result<bool, RunError> {
        if self.eval_due(&fired) && !self.evaluate()? {
            self.emit(Event::Interrupted {
                episode: self.state.episodes,
                during: InterruptedAt::Evaluation {
                    during: Phase::Evaluation,
                },
            })?;
            self.state.after_episode = Some(AfterEpisode { fired });
            self.checkpoint(CheckpointKind::Interrupt, false)?;
            return Ok(false);
        }
        match fired {
            Some(f) => self.end_stage(f)?,
            None => {
                let due = match self.ctx.opts.checkpoint_every {
                    CheckpointEvery::Episodes(n) => self.episodes_since_checkpoint >= n.max(1),
                    CheckpointEvery::Seconds(s) => {
                        self.last_checkpoint.elapsed().as_secs_f64() >= s
                    }
                };
                if due {
                    self.checkpoint(CheckpointKind::Periodic, false)?;
                }
            }
        }
        Ok(true)
    }
}
