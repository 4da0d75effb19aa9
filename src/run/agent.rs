//! The two things the executor drives, as small traits: a learner ([`Agent`]) and a task
//! environment ([`TrainingEnv`]). The real ones (SAC, the TriFinger task env) are adapted in
//! `backends`; tests use fakes.

use crate::env::{Env, EnvError};
use crate::plan::{Plan, Task, Transfer};
use crate::reward::Observables;
use crate::rl::SacConfig;
use crate::sim::ActionMode;
use std::fmt;
use std::path::Path;

/// How the learner picks an action: the learner's own (one definition).
pub use crate::rl::ActMode;

/// A learner refused or failed a call. Data, never a panic.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentError(pub String);

impl fmt::Display for AgentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for AgentError {}

/// The learner's latest training figures, logged once per episode.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrainingStats {
    /// Losses of the latest gradient update (`None` before the first).
    pub critic_loss: Option<f64>,
    pub actor_loss: Option<f64>,
    /// The current entropy coefficient.
    pub alpha: Option<f64>,
}

/// A learner the executor can drive: act, learn from a transition, change stage, save and
/// restore itself. `save_checkpoint`/`load_checkpoint` must capture *everything* that
/// influences later behaviour (weights, targets, optimizer state, α, replay buffer, random
/// state, counters) so that a resumed run reproduces an uninterrupted one.
pub trait Agent {
    /// Choose an action for `obs`; `observe` then returns the gradient updates it ran.
    fn act(&mut self, obs: &[f32], mode: ActMode, action: &mut [f32]) -> Result<(), AgentError>;
    fn observe(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f64,
        next_obs: &[f32],
        terminated: bool,
        truncated: bool,
    ) -> Result<usize, AgentError>;
    /// Store a demonstration transition (a scripted job's step) in the learner's
    /// demonstration buffer: no update, and not counted as the learner's own experience.
    fn observe_demo(
        &mut self,
        _obs: &[f32],
        _action: &[f32],
        _reward: f64,
        _next_obs: &[f32],
        _terminated: bool,
        _truncated: bool,
    ) -> Result<(), AgentError> {
        Err(AgentError("this learner takes no demonstrations".into()))
    }
    /// The latest losses and α (called at episode ends).
    fn training_stats(&self) -> Result<TrainingStats, AgentError>;
    /// Start a new stage with `config`, keeping what `transfer` says and resetting the rest.
    fn switch_stage(&mut self, config: &SacConfig, transfer: &Transfer) -> Result<(), AgentError>;
    fn save_checkpoint(&self, dir: &Path) -> Result<(), AgentError>;
    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), AgentError>;
    /// The network weights only (what a later stage or another run can start from).
    fn save_weights(&self, dir: &Path) -> Result<(), AgentError>;
    /// A digest of the network weights, logged at stage ends and starts so that a reader can
    /// see what crossed a boundary.
    fn weights_digest(&self) -> Result<String, AgentError>;
}

/// A plan task's environment as the executor needs it: the [`Env`] interface plus this
/// step's per-component reward and success value.
pub trait TrainingEnv: Env {
    /// Names of the components the task's reward uses, in the order of `contributions`.
    fn component_names(&self) -> Vec<String>;
    /// This step's weighted (and scaled) amount of each component.
    fn contributions(&self) -> &[f64];
    /// This step's value of the task's success expression.
    fn success(&self) -> f64;
    /// What a scripted job needs to act here (`None`: this environment has none, e.g. a
    /// test fake).
    fn script_view(&self) -> Option<ScriptView<'_>> {
        None
    }
}

/// A task environment as a scripted controller sees it: the world's snapshot and what the
/// environment's actions command.
pub struct ScriptView<'a> {
    pub observables: &'a Observables,
    pub mode: ActionMode,
    /// The scene's `action_rate` (`None`: the mode's default).
    pub rate: Option<f64>,
    /// Seconds per control step.
    pub control_dt: f64,
}

/// Builds the learner of one seed: `(obs_dim, act_dim, first stage's config, seed)`.
pub type AgentFactory<'a> =
    dyn Fn(usize, usize, &SacConfig, u64) -> Result<Box<dyn Agent>, AgentError> + Sync + 'a;

/// Builds a task's environment.
pub type EnvFactory<'a> =
    dyn Fn(&Plan, &Task) -> Result<Box<dyn TrainingEnv>, EnvError> + Sync + 'a;
