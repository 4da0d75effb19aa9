//! The narrow environment interface between learners and worlds.
//!
//! The TriFinger world (`sim`, wrapped with a task's reward program by `run`) and the
//! reference environments (`rl::pendulum`) implement [`Env`]; a learner sees only this.
//! Observations are written into caller-owned buffers so that stepping allocates nothing.

use std::fmt;

/// What one control step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The scalar reward of this step (already scaled as the task says).
    pub reward: f64,
    /// The episode ended by reaching a terminal state (bootstrapping stops here).
    pub terminated: bool,
    /// The episode ended by a time limit (bootstrapping continues through it).
    pub truncated: bool,
}

/// Why an environment refused a call. Data, never a panic.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvError {
    /// The action had the wrong number of entries.
    ActionLength { expected: usize, got: usize },
    /// The action held a NaN or an infinity (index of the first one).
    NonFiniteAction { index: usize },
    /// The physics produced a non-finite state; the episode cannot go on.
    Diverged { what: String },
    /// The scene could not be set up (e.g. a goal outside the arena).
    Setup { what: String },
    /// `step` was called before `reset` or after the episode ended.
    NotRunning,
}

impl fmt::Display for EnvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EnvError::ActionLength { expected, got } => {
                write!(
                    f,
                    "action has {got} entries, the environment expects {expected}"
                )
            }
            EnvError::NonFiniteAction { index } => {
                write!(f, "action entry {index} is not finite (NaN or infinity)")
            }
            EnvError::Diverged { what } => write!(f, "physics diverged: {what}"),
            EnvError::Setup { what } => write!(f, "scene set-up failed: {what}"),
            EnvError::NotRunning => write!(f, "step called outside a running episode"),
        }
    }
}

impl std::error::Error for EnvError {}

/// A reinforcement-learning environment with a continuous action in [-1, 1]^n.
pub trait Env {
    fn observation_dim(&self) -> usize;
    fn action_dim(&self) -> usize;
    /// Start a new episode; `seed` drives every random choice of the set-up.
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError>;
    /// Apply `action` for one control step and write the next observation.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError>;
}

/// Check an action before it reaches any physics: right length, all finite.
pub fn validate_action(action: &[f32], expected: usize) -> Result<(), EnvError> {
    if action.len() != expected {
        return Err(EnvError::ActionLength {
            expected,
            got: action.len(),
        });
    }
    match action.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(EnvError::NonFiniteAction { index }),
        None => Ok(()),
    }
}
