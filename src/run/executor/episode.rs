//! One training episode: the reset, a scripted start's prefix, the replay of an episode
//! interrupted mid-way, the steps (act, step, learn), the row of `episodes.csv`.

use super::{agent_err, EpisodeAcc, Worker, MAX_ENV_ERROR_STREAK};
use crate::env::EnvError;
use crate::run::agent::ActMode;
use crate::run::checkpoint::PartialEpisode;
use crate::run::error::RunError;
use crate::run::scripted::ScriptDriver;
use crate::run::seeds::{episode_seed, scripted_start};
use crate::rundir::{CheckpointKind, Ended, EnvErrorAt, EpisodeRow, Event, Fired, InterruptedAt};
use std::time::Instant;

/// How a training episode ended: logged (and whether the stage's transition fired), or
/// interrupted by a stop request (checkpoint written).
pub(super) enum EpisodeEnd {
    Done(Option<Fired>),
    Interrupted,
}

/// How a training step left its episode.
enum Stepped {
    /// The episode goes on.
    On,
    /// It ended, `how`; `error`: an environment error one too many, which stops the seed
    /// once the episode is logged.
    Ended { how: Ended, error: Option<RunError> },
}

impl Worker<'_> {
    /// Reset the environment for an episode; errors here are fatal (the set-up itself fails).
    pub(super) fn reset(&mut self, reset_seed: u64, episode: u32) -> Result<(), RunError> {
        let task = self.task();
        self.env
            .reset(reset_seed, &mut self.obs)
            .map_err(|source| match source {
                EnvError::Setup { .. } => RunError::EnvSetup {
                    stage: self.state.stage + 1,
                    task: task.name.clone(),
                    source,
                },
                source => RunError::Env {
                    stage: self.state.stage + 1,
                    task: task.name.clone(),
                    episode,
                    source,
                },
            })
    }

    /// Add the step's reward per component to the episode's sums.
    fn add_contributions(&mut self) {
        for (i, &c) in self.env.contributions().iter().enumerate() {
            if let Some(&b) = self.component_map.get(i) {
                self.component_sums[b] += c;
            }
        }
    }

    /// One training episode, logged; or, on a stop request in its middle, an interrupt
    /// checkpoint holding it so far.
    pub(super) fn train_episode(&mut self) -> Result<EpisodeEnd, RunError> {
        let started = Instant::now();
        let episode = self.state.episodes + 1;
        let stage_episode = self.tracker.episodes() + 1;
        let start = self.begin_episode(episode, stage_episode)?;
        let mut acc = self.episode_sums(stage_episode)?;
        let max_steps = self.task().episode_steps - start.unwrap_or(0);
        let mut ended = Ended::TimeLimit;
        let mut fatal = None;
        while acc.tally.steps < max_steps {
            if self.ctx.opts.stop.is_requested() {
                let wall_s = acc.wall_before + started.elapsed().as_secs_f64();
                return self.interrupt_episode(episode, &acc, wall_s);
            }
            if let Stepped::Ended { how, error } =
                self.training_step(&mut acc, episode, stage_episode)?
            {
                ended = how;
                fatal = error;
                break;
            }
        }
        if ended != Ended::EnvError {
            self.state.env_error_streak = 0;
        }
        let success = self.log_episode(&acc, ended, episode, stage_episode, start, started)?;
        if let Some(e) = fatal {
            return Err(e);
        }
        self.state.episodes = episode;
        self.episodes_since_checkpoint += 1;
        let fired = self.tracker.record(success, acc.tally.episode_return);
        self.bar.episode_done(success);
        self.describe();
        Ok(EpisodeEnd::Done(fired))
    }

    /// The world at the episode's start: reset with the episode's seed, then, for a scripted
    /// start, the script's first steps. Where the learner takes over: `Some(k)` after `k`
    /// scripted steps.
    fn begin_episode(&mut self, episode: u64, stage_episode: u32) -> Result<Option<u32>, RunError> {
        self.reset(episode_seed(self.seed, episode), stage_episode)?;
        let start = self.start_of(episode);
        if let Some(k) = start {
            self.scripted_prefix(k, stage_episode)?;
            // The script's steps are world steps like any other (an interrupted episode
            // being replayed counted them when it first ran).
            if self.replay.is_none() {
                self.state.env_steps += u64::from(k);
            }
        }
        Ok(start)
    }

    /// The episode's running sums: from zero, or, for the episode a checkpoint interrupted,
    /// its steps replayed and its counts and timings as they were.
    fn episode_sums(&mut self, stage_episode: u32) -> Result<EpisodeAcc, RunError> {
        let mut acc = EpisodeAcc::new();
        self.component_sums.iter_mut().for_each(|c| *c = 0.0);
        self.actions.clear();
        if let Some((partial, actions)) = self.replay.take() {
            self.replay_partial(&partial, &actions, &mut acc, stage_episode)?;
            acc.updates = partial.updates;
            acc.env_s = partial.env_s;
            acc.act_s = partial.act_s;
            acc.learn_s = partial.learn_s;
            acc.wall_before = partial.wall_s;
            self.actions = actions;
        }
        Ok(acc)
    }

    /// A stop requested inside an episode: the episode so far into the state (its actions
    /// are in `self.actions`), an `interrupted` event and an interrupt checkpoint.
    fn interrupt_episode(
        &mut self,
        episode: u64,
        acc: &EpisodeAcc,
        wall_s: f64,
    ) -> Result<EpisodeEnd, RunError> {
        let partial = PartialEpisode {
            steps: acc.tally.steps,
            episode_return: acc.tally.episode_return,
            updates: acc.updates,
            env_s: acc.env_s,
            act_s: acc.act_s,
            learn_s: acc.learn_s,
            wall_s,
        };
        self.emit(Event::Interrupted {
            episode,
            during: InterruptedAt::Training {
                env_steps: self.state.env_steps,
                partial_steps: Some(acc.tally.steps),
            },
        })?;
        self.state.partial = Some(partial);
        self.checkpoint(CheckpointKind::Interrupt, true)?;
        Ok(EpisodeEnd::Interrupted)
    }

    /// One control step: the learner acts, the world steps, the learner observes (and
    /// learns). An environment error ends the episode; one too many in a row is fatal.
    fn training_step(
        &mut self,
        acc: &mut EpisodeAcc,
        episode: u64,
        stage_episode: u32,
    ) -> Result<Stepped, RunError> {
        let t = Instant::now();
        self.agent
            .act(&self.obs, ActMode::Explore, &mut self.action)
            .map_err(agent_err("act"))?;
        let t_act = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let step = self.env.step(&self.action, &mut self.next_obs);
        acc.env_s += t.elapsed().as_secs_f64();
        acc.act_s += t_act;
        let step = match step {
            Ok(step) => step,
            Err(e) => {
                self.emit(Event::EnvError {
                    during: EnvErrorAt::Training {
                        episode,
                        stage_episode,
                    },
                    step: acc.tally.steps,
                    message: e.to_string(),
                })?;
                self.state.env_error_streak += 1;
                let error =
                    (self.state.env_error_streak >= MAX_ENV_ERROR_STREAK).then(|| RunError::Env {
                        stage: self.state.stage + 1,
                        task: self.task().name.clone(),
                        episode: stage_episode,
                        source: e,
                    });
                return Ok(Stepped::Ended {
                    how: Ended::EnvError,
                    error,
                });
            }
        };
        acc.add_step(step.reward, self.env.success());
        self.add_contributions();
        let t = Instant::now();
        let updates = self
            .agent
            .observe(
                &self.obs,
                &self.action,
                step.reward,
                &self.next_obs,
                step.terminated,
                step.truncated,
            )
            .map_err(agent_err("learning"))?;
        acc.learn_s += t.elapsed().as_secs_f64();
        acc.updates += updates as u64;
        self.actions.extend_from_slice(&self.action);
        std::mem::swap(&mut self.obs, &mut self.next_obs);
        self.state.env_steps += 1;
        if let Some(at) = self.ctx.opts.stop_at {
            if !at.in_evaluation && self.state.env_steps >= at.env_steps {
                self.ctx.opts.stop.request();
            }
        }
        if self.state.env_steps % 256 == 0 {
            self.bar.set_steps(self.state.env_steps);
        }
        Ok(if step.terminated {
            Stepped::Ended {
                how: Ended::Terminal,
                error: None,
            }
        } else if step.truncated {
            Stepped::Ended {
                how: Ended::TimeLimit,
                error: None,
            }
        } else {
            Stepped::On
        })
    }

    /// The episode's row of `episodes.csv` (with the learner's figures after its last
    /// update), appended; its success as the task reduces it.
    fn log_episode(
        &mut self,
        acc: &EpisodeAcc,
        ended: Ended,
        episode: u64,
        stage_episode: u32,
        start: Option<u32>,
        started: Instant,
    ) -> Result<f64, RunError> {
        let task = self.task();
        let stats = self
            .agent
            .training_stats()
            .map_err(agent_err("training figures"))?;
        let success = acc.success(task.success.reduce);
        let row = EpisodeRow {
            seed: self.seed,
            stage: self.state.stage + 1,
            task: task.name.clone(),
            stage_episode,
            episode,
            env_steps: self.state.env_steps,
            steps: acc.tally.steps,
            episode_return: acc.tally.episode_return,
            success,
            ended,
            components: self.component_sums.clone(),
            updates: acc.updates,
            critic_loss: stats.critic_loss.unwrap_or(f64::NAN),
            actor_loss: stats.actor_loss.unwrap_or(f64::NAN),
            alpha: stats.alpha.unwrap_or(f64::NAN),
            env_s: acc.env_s,
            act_s: acc.act_s,
            learn_s: acc.learn_s,
            wall_s: acc.wall_before + started.elapsed().as_secs_f64(),
            elapsed_s: self.elapsed(),
            start_step: self.ctx.scripted_starts.then_some(start.unwrap_or(0)),
        }
        .record()?;
        self.episodes_log.append(&row)?;
        Ok(success)
    }

    /// Bring the environment back to where an interrupted episode stopped by replaying its
    /// actions, and check that it really is the same episode.
    fn replay_partial(
        &mut self,
        partial: &PartialEpisode,
        actions: &[f32],
        acc: &mut EpisodeAcc,
        stage_episode: u32,
    ) -> Result<(), RunError> {
        let act_dim = self.ctx.act_dim;
        for a in actions.chunks_exact(act_dim) {
            let step = self
                .env
                .step(a, &mut self.next_obs)
                .map_err(|source| RunError::Resume {
                    dir: self.ctx.dir.checkpoints(self.seed),
                    what: format!(
                    "replaying the interrupted episode {stage_episode} failed at step {}: {source}",
                    acc.tally.steps + 1
                ),
                })?;
            acc.add_step(step.reward, self.env.success());
            self.add_contributions();
            std::mem::swap(&mut self.obs, &mut self.next_obs);
        }
        if acc.tally.episode_return.to_bits() != partial.episode_return.to_bits() {
            return Err(RunError::Resume {
                dir: self.ctx.dir.checkpoints(self.seed),
                what: format!(
                    "replaying the interrupted episode gave return {} after {} steps, the checkpoint says {}: \
                     the environment is not deterministic",
                    acc.tally.episode_return, acc.tally.steps, partial.episode_return
                ),
            });
        }
        Ok(())
    }

    /// Play the script's first `k` steps of a scripted start (no learning from them); the
    /// episode's own step count goes on from there. The script runs in a world it was
    /// tested in, so an environment error here is fatal, as in the demonstrations.
    fn scripted_prefix(&mut self, k: u32, stage_episode: u32) -> Result<(), RunError> {
        let Some(script) = self.stage().params.script else {
            return Ok(());
        };
        let stage = self.state.stage;
        let task_name = self.task().name.clone();
        let env_error = |source: EnvError| RunError::Env {
            stage: stage + 1,
            task: task_name.clone(),
            episode: stage_episode,
            source,
        };
        let mut driver = ScriptDriver::new(self.env.as_ref(), script).map_err(env_error)?;
        for _ in 0..k {
            driver
                .step(self.env.as_mut(), &mut self.action, &mut self.obs)
                .map_err(env_error)?;
        }
        Ok(())
    }

    /// Where training episode `episode` of the current stage begins: `Some(k)` after `k`
    /// steps of the script (`scripted_starts`), `None` at the reset state.
    fn start_of(&self, episode: u64) -> Option<u32> {
        let share = self
            .stage()
            .params
            .scripted_starts
            .as_ref()
            .map_or(0.0, |s| s.value);
        self.stage().params.script?;
        scripted_start(self.seed, episode, share, self.task().episode_steps)
    }
}
