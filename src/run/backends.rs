//! The real learner and world behind the executor's traits: SAC ([`crate::rl::Sac`]) as an
//! [`Agent`], and the TriFinger task environment as a [`super::TrainingEnv`].

use super::agent::{ActMode, Agent, AgentError, ScriptView, TrainingEnv, TrainingStats};
use super::task_env::TaskEnv;
use crate::env::EnvError;
use crate::plan::{Plan, Task, Transfer};
use crate::rl::{self, Sac, SacConfig};
use candle_core::Device;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// File name of a stage's weights inside its `stage_<k>_<task>/` directory.
pub use crate::rundir::STAGE_WEIGHTS;

/// The compute device named on the command line.
pub fn device(name: &str) -> Result<Device, super::RunError> {
    match name {
        "cpu" => Ok(Device::Cpu),
        "cuda" => Device::new_cuda(0).map_err(|e| {
            super::RunError::Device(
                name.into(),
                format!("{e} (this kcacc must be built with `--features cuda` and see a GPU)"),
            )
        }),
        other => Err(super::RunError::Device(
            other.into(),
            "expected `cpu` or `cuda`".into(),
        )),
    }
}

/// SAC as the executor's learner.
pub struct SacAgent {
    pub sac: Sac,
}

impl SacAgent {
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        config: &SacConfig,
        seed: u64,
        device: &Device,
    ) -> Result<SacAgent, AgentError> {
        Sac::new(obs_dim, act_dim, config, seed, device)
            .map(|sac| SacAgent { sac })
            .map_err(err)
    }
}

fn err(e: rl::RlError) -> AgentError {
    AgentError(e.to_string())
}

/// The plan's transfer policy in the learner's terms (the two are kept apart so that `rl`
/// knows nothing of plans).
pub fn rl_transfer(t: &Transfer) -> rl::Transfer {
    rl::Transfer {
        weights: t.weights,
        alpha: t.alpha,
        optimizer: t.optimizer,
        buffer: t.buffer,
    }
}

impl Agent for SacAgent {
    fn act(&mut self, obs: &[f32], mode: ActMode, action: &mut [f32]) -> Result<(), AgentError> {
        self.sac.act(obs, mode, action).map_err(err)
    }

    fn observe(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f64,
        next_obs: &[f32],
        terminated: bool,
        truncated: bool,
    ) -> Result<usize, AgentError> {
        self.sac
            .observe(obs, action, reward as f32, next_obs, terminated, truncated)
            .map(|i| i.updates)
            .map_err(err)
    }

    fn observe_demo(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f64,
        next_obs: &[f32],
        terminated: bool,
        truncated: bool,
    ) -> Result<(), AgentError> {
        self.sac
            .observe_demo(obs, action, reward as f32, next_obs, terminated, truncated)
            .map_err(err)
    }

    fn training_stats(&self) -> Result<TrainingStats, AgentError> {
        let s = self.sac.stats().map_err(err)?;
        Ok(TrainingStats {
            critic_loss: s.critic_loss,
            actor_loss: s.actor_loss,
            alpha: Some(s.alpha),
        })
    }

    fn switch_stage(&mut self, config: &SacConfig, transfer: &Transfer) -> Result<(), AgentError> {
        self.sac
            .switch_stage(config, &rl_transfer(transfer))
            .map_err(err)
    }

    fn save_checkpoint(&self, dir: &Path) -> Result<(), AgentError> {
        self.sac.save_checkpoint(dir).map_err(err)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), AgentError> {
        self.sac.load_checkpoint(dir).map_err(err)
    }

    fn save_weights(&self, dir: &Path) -> Result<(), AgentError> {
        self.sac.save_weights(dir.join(STAGE_WEIGHTS)).map_err(err)
    }

    /// SHA-256 over the network tensors (actor, critics, targets) by name; α is left out
    /// because the default transfer resets it while keeping the weights.
    fn weights_digest(&self) -> Result<String, AgentError> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let tmp = std::env::temp_dir().join(format!(
            "kcac-digest-{}-{}.safetensors",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        self.sac.save_weights(&tmp).map_err(err)?;
        let bytes = std::fs::read(&tmp).map_err(|e| AgentError(format!("{}: {e}", tmp.display())));
        let _ = std::fs::remove_file(&tmp);
        weights_digest_of(&bytes?)
    }
}

/// The digest [`SacAgent::weights_digest`] computes, from a weights file's bytes.
pub fn weights_digest_of(safetensors_bytes: &[u8]) -> Result<String, AgentError> {
    use sha2::{Digest, Sha256};
    let st = safetensors::SafeTensors::deserialize(safetensors_bytes)
        .map_err(|e| AgentError(e.to_string()))?;
    let mut names: Vec<String> = st
        .names()
        .into_iter()
        .filter(|n| !n.contains("log_alpha"))
        .map(String::from)
        .collect();
    names.sort();
    let mut h = Sha256::new();
    for n in &names {
        let t = st.tensor(n).map_err(|e| AgentError(e.to_string()))?;
        h.update(n.as_bytes());
        h.update(t.data());
    }
    Ok(h.finalize()
        .iter()
        .take(12)
        .map(|b| format!("{b:02x}"))
        .collect())
}

impl TrainingEnv for TaskEnv {
    fn component_names(&self) -> Vec<String> {
        TaskEnv::component_names(self).to_vec()
    }

    fn contributions(&self) -> &[f64] {
        TaskEnv::contributions(self)
    }

    fn success(&self) -> f64 {
        TaskEnv::success(self)
    }

    fn script_view(&self) -> Option<ScriptView<'_>> {
        Some(ScriptView {
            observables: self.observables(),
            mode: self.action_mode(),
            rate: self.action_rate(),
            control_dt: self.control_dt(),
        })
    }
}

/// The TriFinger environment of a plan task (the executor's environment factory).
pub fn task_env(plan: &Plan, task: &Task) -> Result<Box<dyn TrainingEnv>, EnvError> {
    Ok(Box::new(TaskEnv::new(plan, &task.name)?))
}
