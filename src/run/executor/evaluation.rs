//! Evaluation rounds: when one is due, and one round (the policy's mean action, no
//! learning, the same reset seeds every round) into `evals.csv` and an `evaluation` event.

use super::{agent_err, EpisodeAcc, Worker};
use crate::run::agent::ActMode;
use crate::run::error::RunError;
use crate::run::seeds::eval_seed;
use crate::rundir::{EnvErrorAt, EvalRow, Event, Fired};
use std::time::Instant;

impl Worker<'_> {
    /// Whether an evaluation round follows the episode just logged: every `every_episodes`
    /// episodes of the stage, and at the stage's end.
    pub(super) fn eval_due(&self, fired: &Option<Fired>) -> bool {
        let every = self.ctx.plan.evaluation.every_episodes;
        every > 0
            && self.ctx.plan.evaluation.episodes > 0
            && (self.tracker.episodes() % every == 0 || fired.is_some())
    }

    /// One evaluation round: the policy mean, no learning, the same reset seeds every round.
    /// `false`: stopped on request before it completed (nothing logged).
    pub(super) fn evaluate(&mut self) -> Result<bool, RunError> {
        let task = self.task();
        let round = self.state.evals + 1;
        let mut records = Vec::new();
        let (mut sum_success, mut sum_return) = (0.0, 0.0);
        let n = self.ctx.plan.evaluation.episodes;
        for j in 0..n {
            let started = Instant::now();
            self.reset(eval_seed(self.seed, j), self.tracker.episodes())?;
            let mut acc = EpisodeAcc::new();
            while acc.tally.steps < task.episode_steps {
                if let Some(at) = self.ctx.opts.stop_at {
                    if at.in_evaluation && self.state.env_steps >= at.env_steps {
                        self.ctx.opts.stop.request();
                    }
                }
                if self.ctx.opts.stop.is_requested() {
                    return Ok(false);
                }
                self.agent
                    .act(&self.obs, ActMode::Deterministic, &mut self.action)
                    .map_err(agent_err("act"))?;
                match self.env.step(&self.action, &mut self.next_obs) {
                    Ok(step) => {
                        acc.add_step(step.reward, self.env.success());
                        std::mem::swap(&mut self.obs, &mut self.next_obs);
                        if step.terminated || step.truncated {
                            break;
                        }
                    }
                    Err(e) => {
                        self.emit(Event::EnvError {
                            during: EnvErrorAt::Evaluation {
                                evaluation: round,
                                eval_episode: j,
                            },
                            step: acc.tally.steps,
                            message: e.to_string(),
                        })?;
                        break;
                    }
                }
            }
            let success = acc.success(task.success.reduce);
            sum_success += success;
            sum_return += acc.tally.episode_return;
            records.extend(
                EvalRow {
                    seed: self.seed,
                    stage: self.state.stage + 1,
                    task: task.name.clone(),
                    stage_episode: self.tracker.episodes(),
                    episode: self.state.episodes,
                    env_steps: self.state.env_steps,
                    eval: round,
                    eval_episode: j,
                    steps: acc.tally.steps,
                    episode_return: acc.tally.episode_return,
                    success,
                    wall_s: started.elapsed().as_secs_f64(),
                }
                .record()?,
            );
        }
        self.evals_log.append(&records)?;
        self.state.evals = round;
        self.emit(Event::Evaluation {
            evaluation: round,
            stage: self.state.stage + 1,
            stage_episode: self.tracker.episodes(),
            episode: self.state.episodes,
            episodes: n,
            mean_success: sum_success / n as f64,
            mean_return: sum_return / n as f64,
        })?;
        Ok(true)
    }
}
