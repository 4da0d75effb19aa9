//! Soft Actor-Critic on candle, its replay buffer, checkpoints, and reference environments.
//!
//! Knows nothing of plans or physics: `run` converts a stage's resolved plan parameters
//! into a [`SacConfig`] and drives a learner through the [`crate::env::Env`] interface.
//! See `docs/learner.md` for what the learner does, what crosses a stage boundary, the
//! checkpoint format and the measured figures.

mod buffer;
mod checkpoint;
mod error;
pub mod kernels;
mod nets;
pub mod pendulum;
mod sac;

pub use buffer::ReplayBuffer;
pub use checkpoint::{CHECKPOINT_META, CHECKPOINT_TENSORS};
pub use error::RlError;
pub use kernels::Kernels;
pub use sac::{ActMode, Sac, SacStats, Transfer, UpdateInfo};

use serde::{Deserialize, Serialize};

/// Entropy coefficient: fixed, or learned from a start value toward a target entropy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum EntCoefConfig {
    Fixed(f64),
    Auto { init: f64 },
}

/// Every SAC hyper-parameter a stage can set (the paper's Table 2). Ranges: the key table's
/// (`vocab::keys`), checked by [`Sac::new`] and [`Sac::switch_stage`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SacConfig {
    /// One learning rate for actor, critics and α (as SB3).
    pub learning_rate: f64,
    pub tau: f64,
    pub gamma: f64,
    pub ent_coef: EntCoefConfig,
    /// `None` = −dim(action).
    pub target_entropy: Option<f64>,
    pub batch_size: usize,
    pub buffer_size: usize,
    pub learning_starts: usize,
    pub train_freq: usize,
    pub gradient_steps: usize,
    pub hidden: Vec<usize>,
    /// Steps summed into each stored transition's return (n-step returns; 1 = SB3's SAC).
    #[serde(default = "one")]
    pub n_step: usize,
    /// Every hidden layer of the twin critics (and their targets) is Linear → LayerNorm
    /// (learned gain and bias, ε 1e-5) → ReLU, as RLPD's critics (Ball et al. 2023). The
    /// actor is unchanged. Not written when false, so default configurations serialise as
    /// before.
    #[serde(default, skip_serializing_if = "is_false")]
    pub critic_layer_norm: bool,
    /// Share of each batch drawn from the demonstration buffer ([`Sac::observe_demo`]) while
    /// it holds transitions: round(demo_ratio · batch_size) rows, the rest from the online
    /// buffer (RLPD's symmetric sampling at 0.5). In [0, 1]; 0 = no demonstrations sampled.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub demo_ratio: f64,
    /// Weight of a behaviour-cloning term on the demonstration rows of each batch (Nair et
    /// al. 2018; TD3+BC, Fujimoto & Gu 2021): the actor's loss gains
    /// `demo_bc · mean over the batch's demonstration rows of Σ_j (tanh(μ(s))_j − a_j)²`,
    /// the policy's deterministic action against the demonstrated one. Finite and ≥ 0;
    /// 0 = no such term (the update is then exactly the one without it). Has an effect only
    /// where a batch holds demonstration rows (`demo_ratio` > 0 and demonstrations stored).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub demo_bc: f64,
}

fn one() -> usize {
    1
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl SacConfig {
    /// Stable-Baselines3's SAC settings (learning rate 3e-4, tau 0.005, gamma 0.99, learned
    /// α from 1, learning_starts 100): the reference the learner is measured and tested
    /// against (docs/learner.md). Not kcac's default: a stage's configuration always comes
    /// from its plan's parameters, whose defaults are the key table's (`vocab::keys`).
    pub fn sb3() -> Self {
        SacConfig {
            learning_rate: 3e-4,
            tau: 0.005,
            gamma: 0.99,
            ent_coef: EntCoefConfig::Auto { init: 1.0 },
            target_entropy: None,
            batch_size: 256,
            buffer_size: 1_000_000,
            learning_starts: 100,
            train_freq: 1,
            gradient_steps: 1,
            hidden: vec![256, 256],
            n_step: 1,
            critic_layer_norm: false,
            demo_ratio: 0.0,
            demo_bc: 0.0,
        }
    }
}

#[cfg(test)]
mod tests;
