//! One episode of a plan task with a fixed policy: the scripted controller, random, zero or
//! hold actions, or a trained policy's mean action from a stage's weights file. `kcacc sim`,
//! `kcacc render` and `kcacc report`'s episode animations all drive their episodes here.

use super::task_env::TaskEnv;
use crate::env::{Env, EnvError};
use crate::rl::{ActMode, Sac};
use crate::sim::scripted::{Phase, ScriptParams};
use crate::sim::{ScriptGoal, ScriptedController};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// What chooses an episode's actions.
#[derive(Debug, Clone, PartialEq)]
pub enum Policy {
    /// The inverse-kinematics script doing this job.
    Scripted(ScriptGoal),
    /// The same script through the plan's action mode (the numbers a learner emits).
    ScriptedActions(ScriptGoal),
    /// Uniform random actions in [-1, 1], from a stream seeded by the episode's seed.
    Random,
    /// The all-zero action in the plan's action mode.
    Zero,
    /// The joint targets of the reset pose: a robot that does nothing.
    Hold,
    /// A stage's `weights.safetensors`; its mean (deterministic) action is used.
    Weights(PathBuf),
}

/// A trained policy's weights file named by a user: a stage's `weights.safetensors`, or the
/// stage checkpoint directory that holds one. `None`: no such file.
pub fn weights_file(path: &Path) -> Option<PathBuf> {
    let file = if path.is_dir() {
        path.join(super::STAGE_WEIGHTS)
    } else {
        path.to_path_buf()
    };
    file.is_file().then_some(file)
}

/// Why an episode could not be run.
#[derive(Debug, thiserror::Error)]
pub enum RolloutError {
    /// The weights file could not be read or is not a policy's weights.
    #[error("cannot use the policy {}: {message}", path.display())]
    Policy { path: PathBuf, message: String },
    /// The policy was trained for other observation or action sizes.
    #[error(
        "the policy {} was trained for {obs} observations and {act} actions, this task has {task_obs} and {task_act}",
        path.display()
    )]
    PolicyShape {
        path: PathBuf,
        obs: usize,
        act: usize,
        task_obs: usize,
        task_act: usize,
    },
    #[error("{0}")]
    Reset(EnvError),
    /// A control step failed (1-based step number).
    #[error("step {step}: {what}")]
    Step { step: u32, what: String },
    /// The per-step consumer (a trace writer, a recorder) failed.
    #[error("{0}")]
    Consumer(String),
}

/// What happened at one control step, for whoever records the episode.
pub struct StepInfo<'a> {
    /// 1-based.
    pub step: u32,
    /// The environment after the step: observables, contributions, success.
    pub env: &'a TaskEnv,
    /// The action the policy chose.
    pub action: &'a [f32],
    /// The observation after the step (what the policy sees next).
    pub observation: &'a [f32],
    pub reward: f64,
    /// The scripted controller's phase (None for the other policies).
    pub phase: Option<Phase>,
}

/// What an episode added up to.
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutSummary {
    /// Control steps taken.
    pub steps: u32,
    /// The steps the episode was run for (the request capped at the task's length).
    pub planned_steps: u32,
    /// Episode sum of each reward component's contribution, in `component_names` order.
    pub component_sums: Vec<f64>,
    pub episode_return: f64,
    /// The scripted controller's phase at the end.
    pub final_phase: Option<Phase>,
}

/// The live actor of a policy, after the environment was reset (one per episode, so the
/// variants' sizes do not matter).
#[allow(clippy::large_enum_variant)]
enum Actor {
    Scripted(ScriptedController),
    ScriptedActions(ScriptedController),
    /// The `joint_positions` action of the reset pose.
    Hold(Vec<f32>),
    /// A stream of its own, so the actions do not depend on how many draws the reset made.
    Random(ChaCha8Rng),
    Zero,
    Learned(Sac),
}

/// Load a trained policy's weights and check them against the task's sizes.
pub fn load_policy(path: &Path, env: &TaskEnv) -> Result<Sac, RolloutError> {
    let sac =
        Sac::from_weights(path, &candle_core::Device::Cpu).map_err(|e| RolloutError::Policy {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    if (sac.obs_dim(), sac.act_dim()) != (env.observation_dim(), env.action_dim()) {
        return Err(RolloutError::PolicyShape {
            path: path.to_path_buf(),
            obs: sac.obs_dim(),
            act: sac.act_dim(),
            task_obs: env.observation_dim(),
            task_act: env.action_dim(),
        });
    }
    Ok(sac)
}

impl Actor {
    fn new(policy: &Policy, env: &TaskEnv, seed: u64) -> Result<Actor, RolloutError> {
        Ok(match policy {
            Policy::Scripted(goal) | Policy::ScriptedActions(goal) => {
                let c = ScriptedController::new(
                    ScriptParams {
                        goal: *goal,
                        ..Default::default()
                    },
                    env.control_dt(),
                );
                if matches!(policy, Policy::Scripted(_)) {
                    Actor::Scripted(c)
                } else {
                    Actor::ScriptedActions(c)
                }
            }
            Policy::Hold => {
                let mut a = vec![0.0; env.action_dim()];
                crate::sim::action::joint_position_action(env.world().joint_targets(), &mut a);
                Actor::Hold(a)
            }
            Policy::Random => Actor::Random(ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_0fa1_1ac7)),
            Policy::Zero => Actor::Zero,
            Policy::Weights(path) => Actor::Learned(load_policy(path, env)?),
        })
    }

    fn act(&mut self, env: &TaskEnv, obs: &[f32], action: &mut [f32]) -> Result<(), String> {
        match self {
            Actor::Scripted(c) => c.act(env.observables(), action),
            Actor::ScriptedActions(c) => c.act_in(
                env.action_mode(),
                env.action_rate(),
                env.observables(),
                action,
            ),
            Actor::Hold(a) => action.copy_from_slice(a),
            Actor::Random(rng) => action
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..=1.0)),
            Actor::Zero => action.fill(0.0),
            Actor::Learned(sac) => sac
                .act(obs, ActMode::Deterministic, action)
                .map_err(|e| format!("the policy failed: {e}"))?,
        }
        Ok(())
    }

    /// Whether the actions are the benchmark's joint positions whatever the plan's mode.
    fn commands_joints(&self) -> bool {
        matches!(self, Actor::Scripted(_) | Actor::Hold(_))
    }

    fn phase(&self) -> Option<Phase> {
        match self {
            Actor::Scripted(c) | Actor::ScriptedActions(c) => Some(c.phase()),
            _ => None,
        }
    }
}

/// Reset `env` with `seed` and run `policy` for `steps` control steps (default and maximum:
/// the task's episode length), calling `on_step` after every step.
pub fn rollout(
    env: &mut TaskEnv,
    policy: &Policy,
    seed: u64,
    steps: Option<u32>,
    mut on_step: impl FnMut(&StepInfo) -> Result<(), String>,
) -> Result<RolloutSummary, RolloutError> {
    let planned = steps
        .unwrap_or(env.episode_steps())
        .min(env.episode_steps());
    let mut obs = vec![0.0f32; env.observation_dim()];
    let mut action = vec![0.0f32; env.action_dim()];
    env.reset(seed, &mut obs).map_err(RolloutError::Reset)?;
    let mut actor = Actor::new(policy, env, seed)?;
    let mut sums = vec![0.0; env.component_names().len()];
    let mut total = 0.0;
    let mut taken = 0;
    for _ in 0..planned {
        let failed = |what: String| RolloutError::Step {
            step: taken + 1,
            what,
        };
        actor.act(env, &obs, &mut action).map_err(failed)?;
        let step = if actor.commands_joints() {
            env.step_joint_positions(&action, &mut obs)
        } else {
            env.step(&action, &mut obs)
        }
        .map_err(|e| failed(e.to_string()))?;
        taken += 1;
        total += step.reward;
        for (s, c) in sums.iter_mut().zip(env.contributions()) {
            *s += c;
        }
        on_step(&StepInfo {
            step: taken,
            env,
            action: &action,
            observation: &obs,
            reward: step.reward,
            phase: actor.phase(),
        })
        .map_err(RolloutError::Consumer)?;
        if step.truncated || step.terminated {
            break;
        }
    }
    Ok(RolloutSummary {
        steps: taken,
        planned_steps: planned,
        component_sums: sums,
        episode_return: total,
        final_phase: actor.phase(),
    })
}
