//! Stage boundaries: a stage's start (its event with the learner's configuration), its
//! demonstrations, and its end (the transition, the stage's weights, the switch to the
//! next stage's parameters, environment and transition).

use super::{agent_err, EpisodeAcc, Worker};
use crate::env::EnvError;
use crate::run::error::RunError;
use crate::run::params::sac_config;
use crate::run::scripted::ScriptDriver;
use crate::run::seeds::demo_seed;
use crate::run::transition::TransitionTracker;
use crate::rundir::{self, CheckpointKind, Event, Fired, LoggedParams};

impl Worker<'_> {
    /// The current stage's `stage_start` event (`transfer_applied`: `None` at the first
    /// stage, which has nothing carried over).
    pub(super) fn emit_stage_start(
        &mut self,
        transfer_applied: Option<bool>,
    ) -> Result<(), RunError> {
        let stage = self.stage();
        let digest = self
            .agent
            .weights_digest()
            .map_err(agent_err("weights digest"))?;
        self.emit(Event::StageStart {
            stage: self.state.stage + 1,
            stages: self.ctx.plan.stages.len(),
            task: stage.task.clone(),
            episode: self.state.episodes,
            env_steps: self.state.env_steps,
            transition: stage.transition.clone(),
            max_episodes: stage.max_episodes,
            params: stage.params.name.clone(),
            config: LoggedParams::Plan(stage.params.clone()),
            transfer: transfer_applied.map(|_| stage.transfer),
            weights_digest: digest,
        })?;
        self.bar.stage_changed();
        self.describe();
        Ok(())
    }

    /// The stage's transition fired: its `transition` event and the stage's weights; then the
    /// seed is finished (the last stage) or the next stage begins (the learner switched to its
    /// parameters and transfer, its environment, its start event, its demonstrations, a
    /// checkpoint).
    pub(super) fn end_stage(&mut self, fired: Fired) -> Result<(), RunError> {
        let k = self.state.stage;
        let task_name = self.stage().task.clone();
        self.emit(Event::Transition {
            stage: k + 1,
            task: task_name.clone(),
            stage_episode: self.tracker.episodes(),
            episode: self.state.episodes,
            env_steps: self.state.env_steps,
            reason: fired.describe(),
            condition: fired,
        })?;
        let weights_dir = self.ctx.dir.stage_weights(self.seed, k + 1, &task_name);
        rundir::create_dir_all(&weights_dir)?;
        self.agent.save_weights(&weights_dir).map_err(|e| {
            RunError::Agent(format!(
                "saving the stage weights to {}: {e}",
                weights_dir.display()
            ))
        })?;
        let digest = self
            .agent
            .weights_digest()
            .map_err(agent_err("weights digest"))?;
        self.emit(Event::StageEnd {
            stage: k + 1,
            task: task_name,
            episodes: self.tracker.episodes(),
            episode: self.state.episodes,
            env_steps: self.state.env_steps,
            weights: self.ctx.dir.relative(&weights_dir),
            weights_digest: digest,
        })?;
        if k + 1 == self.ctx.plan.stages.len() {
            self.state.finished = true;
            return Ok(());
        }
        let next = &self.ctx.plan.stages[k + 1];
        let config = sac_config(&next.params);
        self.agent
            .switch_stage(&config, &next.transfer)
            .map_err(agent_err("switching stage"))?;
        self.env = Self::make_env(self.ctx, k + 1)?;
        self.component_map = Self::component_map(self.ctx, self.env.as_ref());
        self.state.stage = k + 1;
        self.tracker = TransitionTracker::new(&next.transition);
        self.emit_stage_start(Some(true))?;
        self.seed_demonstrations()?;
        self.checkpoint(CheckpointKind::Stage, false)
    }

    /// The stage's demonstrations (`demos N` of its `script`), into the learner's
    /// demonstration buffer before its first training episode. Every step counts in the
    /// seed's `env_steps`; an environment error in one is fatal (a script that cannot run
    /// is a broken set-up, not a bad episode).
    pub(super) fn seed_demonstrations(&mut self) -> Result<(), RunError> {
        let params = &self.stage().params;
        let (Some(script), n) = (params.script, params.demos) else {
            return Ok(());
        };
        if n == 0 {
            return Ok(());
        }
        let stage = self.state.stage;
        let task = self.task();
        let env_error = |source: EnvError, episode: u32| RunError::Env {
            stage: stage + 1,
            task: task.name.clone(),
            episode,
            source,
        };
        let mut steps = 0u64;
        let mut success = 0.0;
        for j in 0..n {
            self.reset(demo_seed(self.seed, stage, j), 0)?;
            let mut driver =
                ScriptDriver::new(self.env.as_ref(), script).map_err(|e| env_error(e, 0))?;
            let mut acc = EpisodeAcc::new();
            while acc.tally.steps < task.episode_steps {
                let step = driver
                    .step(self.env.as_mut(), &mut self.action, &mut self.next_obs)
                    .map_err(|e| env_error(e, 0))?;
                acc.add_step(step.reward, self.env.success());
                self.agent
                    .observe_demo(
                        &self.obs,
                        &self.action,
                        step.reward,
                        &self.next_obs,
                        step.terminated,
                        step.truncated,
                    )
                    .map_err(agent_err("demonstrations"))?;
                std::mem::swap(&mut self.obs, &mut self.next_obs);
                if step.terminated || step.truncated {
                    break;
                }
            }
            steps += u64::from(acc.tally.steps);
            success += acc.success(task.success.reduce);
        }
        self.state.env_steps += steps;
        self.emit(Event::Demonstrations {
            stage: stage + 1,
            task: task.name.clone(),
            script,
            episodes: n,
            steps,
            env_steps: self.state.env_steps,
            success: success / f64::from(n),
        })?;
        self.bar.set_steps(self.state.env_steps);
        Ok(())
    }
}
