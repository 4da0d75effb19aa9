//! The scripted jobs driven through a task environment's own action interface: the 9
//! numbers a policy of the scene's action mode would emit, clipped to [-1, 1]. What this
//! drives is what a learner can express, so the same path gives demonstrations in the
//! learner's action space and the scripted prefixes of instructive start states.

use super::agent::TrainingEnv;
use crate::env::{EnvError, Step};
use crate::plan::Script;
use crate::sim::scripted::ScriptParams;
use crate::sim::{ScriptGoal, ScriptedController};

/// The simulator's controller for a plan's script.
pub fn goal_of(script: Script) -> ScriptGoal {
    match script {
        Script::Grasp => ScriptGoal::Grasp,
        Script::Lift => ScriptGoal::Lift,
        Script::Stack => ScriptGoal::Stack,
    }
}

/// A scripted job acting on one episode of a [`TrainingEnv`] (make one per episode,
/// after the reset).
pub struct ScriptDriver {
    controller: ScriptedController,
}

impl ScriptDriver {
    /// The controller for `script`, timed by `env`'s control period; an environment
    /// without a scripted interface (a test fake) is refused.
    pub fn new(env: &dyn TrainingEnv, script: Script) -> Result<ScriptDriver, EnvError> {
        let view = env.script_view().ok_or_else(|| EnvError::Setup {
            what: "this environment cannot run a scripted job".into(),
        })?;
        Ok(ScriptDriver {
            controller: ScriptedController::new(
                ScriptParams {
                    goal: goal_of(script),
                    ..Default::default()
                },
                view.control_dt,
            ),
        })
    }

    /// The script's next action for the environment's current state, in its action mode.
    pub fn action(&mut self, env: &dyn TrainingEnv, action: &mut [f32]) -> Result<(), EnvError> {
        let view = env.script_view().ok_or_else(|| EnvError::Setup {
            what: "this environment cannot run a scripted job".into(),
        })?;
        self.controller
            .act_in(view.mode, view.rate, view.observables, action);
        Ok(())
    }

    /// Choose the next action and take the step: `(step, action)` in `action`.
    pub fn step(
        &mut self,
        env: &mut dyn TrainingEnv,
        action: &mut [f32],
        obs: &mut [f32],
    ) -> Result<Step, EnvError> {
        self.action(env, action)?;
        env.step(action, obs)
    }
}
