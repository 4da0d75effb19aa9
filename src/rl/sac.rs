//! Soft Actor-Critic (Haarnoja et al. 2018) as Stable-Baselines3 defines it.

use candle_core::{DType, Device, Tensor};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::buffer::{PendingSteps, ReplayBuffer};
use super::error::{Result, RlError};
use super::kernels::{self, Kernels};
use super::nets::{Init, MlpShape, ParamGroup};
use super::{EntCoefConfig, SacConfig};

/// How [`Sac::act`] chooses an action.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActMode {
    /// Uniform random actions before `learning_starts` (counted in this stage), then a sample
    /// of the squashed Gaussian policy.
    Explore,
    /// The policy's mean action, `tanh(μ(s))` (evaluation).
    Deterministic,
}

/// What survives [`Sac::switch_stage`]; everything not kept starts fresh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transfer {
    /// Actor, critics and target critics (otherwise: a new initialisation).
    pub weights: bool,
    /// The entropy coefficient (otherwise: the new configuration's initial value).
    pub alpha: bool,
    /// Adam moments and step counts (otherwise: fresh optimisers).
    pub optimizer: bool,
    /// The replay buffer's transitions (otherwise: empty).
    pub buffer: bool,
}

impl Transfer {
    pub const NOTHING: Transfer = Transfer {
        weights: false,
        alpha: false,
        optimizer: false,
        buffer: false,
    };
    pub const EVERYTHING: Transfer = Transfer {
        weights: true,
        alpha: true,
        optimizer: true,
        buffer: true,
    };
}

/// What one [`Sac::observe`] call did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct UpdateInfo {
    /// Gradient updates run during this call (0 or `gradient_steps`).
    pub updates: usize,
}

/// Counters and the latest training figures.
#[derive(Debug, Clone, PartialEq)]
pub struct SacStats {
    /// Environment steps observed since construction (all stages).
    pub env_steps: u64,
    /// Environment steps observed in the current stage (drives `learning_starts`).
    pub stage_steps: u64,
    /// Gradient updates since construction.
    pub updates: u64,
    /// Current entropy coefficient α.
    pub alpha: f64,
    /// Losses of the latest update (`None` before the first one).
    pub critic_loss: Option<f64>,
    pub actor_loss: Option<f64>,
    /// Only with a learned α.
    pub alpha_loss: Option<f64>,
    /// Only with `demo_bc` > 0: the behaviour-cloning term of the latest update's actor
    /// loss (`demo_bc` · mean squared distance; 0 when its batch held no demonstrations).
    /// `actor_loss` is the SAC part without it.
    pub bc_loss: Option<f64>,
    pub buffer_len: usize,
}

/// Preallocated tensors of one gradient update at batch size `b`.
pub(crate) struct UpdateWs {
    pub b: usize,
    /// `[2b, obs]`: rows 0..b the sampled observations, rows b..2b the next observations.
    pub obs2: Tensor,
    pub act: Tensor,
    pub reward: Tensor,
    pub done: Tensor,
    /// `[2b, act]` policy noise for both halves.
    pub eps: Tensor,
    pub actor_acts: Vec<Tensor>,
    /// The same activations restricted to rows 0..b (what the actor loss differentiates).
    pub actor_acts_obs: Vec<Tensor>,
    pub actor_g: Vec<Tensor>,
    pub g_head: Tensor,
    /// `[2b, act+1]`: squashed policy action | log-probability.
    pub pi: Tensor,
    pub critic_acts: Vec<Tensor>,
    /// With critic LayerNorm: the hidden layers' values before normalisation.
    pub critic_pre: Vec<Tensor>,
    pub critic_g: Vec<Tensor>,
    /// `[2, b]` views of the critic output and of its gradient.
    pub q: Tensor,
    pub g_q: Tensor,
    pub y: Tensor,
    pub g_act: Tensor,
    /// (∂loss/∂log α, α loss).
    pub alpha_grad: Tensor,
    pub critic_loss: Tensor,
    pub actor_loss: Tensor,
    /// `[1]`: the behaviour-cloning term of the latest update (with `demo_bc` > 0).
    pub bc_loss: Tensor,
    pub idx: Vec<usize>,
    /// Rows `0..demo_rows` of the latest batch came from the demonstration buffer (their
    /// `idx` index it), the rest from the online buffer.
    pub demo_rows: usize,
    /// Updates run with these tensors (their losses are meaningless before the first).
    pub updates: u64,
}

/// Preallocated tensors of a one-row policy evaluation.
pub(crate) struct ActWs {
    pub obs: Tensor,
    pub eps: Tensor,
    pub acts: Vec<Tensor>,
    pub pi: Tensor,
    pub mean: Tensor,
}

/// A SAC learner: actor, twin critics with Polyak targets, entropy coefficient, replay buffer.
pub struct Sac {
    pub(crate) obs_dim: usize,
    pub(crate) act_dim: usize,
    pub(crate) config: SacConfig,
    pub(crate) seed: u64,
    pub(crate) device: Device,
    pub(crate) kernels: Kernels,
    pub(crate) actor_shape: MlpShape,
    pub(crate) critic_shape: MlpShape,
    pub(crate) actor: ParamGroup,
    pub(crate) critic: ParamGroup,
    /// `[n_critic]` target critic values and their views.
    pub(crate) target: Tensor,
    pub(crate) target_views: Vec<Tensor>,
    /// log α with its Adam state (`[3, 1]`), used when α is learned.
    pub(crate) log_alpha: ParamGroup,
    /// `[1]`: the α of the current update.
    pub(crate) alpha: Tensor,
    pub(crate) buffer: ReplayBuffer,
    /// With `n_step` > 1: the episode's latest steps, not yet in the buffer.
    pub(crate) pending: PendingSteps,
    /// Demonstrations ([`Sac::observe_demo`]), sampled by `demo_ratio`; emptied by every
    /// stage switch. Same capacity as the online buffer (pages are touched only when written).
    pub(crate) demo: ReplayBuffer,
    /// The demonstration episode's steps not yet stored (its own n-step accumulator).
    pub(crate) demo_pending: PendingSteps,
    pub(crate) rng: ChaCha8Rng,
    pub(crate) env_steps: u64,
    pub(crate) stage_steps: u64,
    pub(crate) updates: u64,
    pub(crate) ws: UpdateWs,
    pub(crate) act_ws: ActWs,
}

/// The configuration against the key table's ranges (`vocab::keys`): the learner refuses
/// what the language refuses, in the same words.
pub(crate) fn validate_config(c: &SacConfig) -> Result<()> {
    use crate::vocab::keys::Param;
    let bad = |what: String| Err(RlError::InvalidConfig { what });
    let counts = [
        (Param::BatchSize, c.batch_size),
        (Param::BufferSize, c.buffer_size),
        (Param::LearningStarts, c.learning_starts),
        (Param::TrainFreq, c.train_freq),
        (Param::GradientSteps, c.gradient_steps),
        (Param::NStep, c.n_step),
    ];
    let numbers = [
        (Param::LearningRate, c.learning_rate),
        (Param::Tau, c.tau),
        (Param::Gamma, c.gamma),
        (Param::DemoRatio, c.demo_ratio),
        (Param::DemoBc, c.demo_bc),
    ]
    .into_iter()
    .chain(counts.map(|(p, n)| (p, n as f64)))
    .chain(c.target_entropy.map(|h| (Param::TargetEntropy, h)))
    .chain(c.hidden.iter().map(|&w| (Param::Hidden, w as f64)));
    for (param, x) in numbers {
        if let Some(what) = param.refusal(x) {
            return bad(what);
        }
    }
    let ent_coef = match c.ent_coef {
        EntCoefConfig::Fixed(a) => Param::EntCoef.refusal(a),
        EntCoefConfig::Auto { init } => Param::EntCoef.init_refusal(init, &init.to_string()),
    };
    if let Some(what) = ent_coef {
        return bad(what);
    }
    if c.hidden.is_empty() {
        return bad("`hidden` lists at least one layer width".into());
    }
    Ok(())
}

impl UpdateWs {
    fn new(
        b: usize,
        actor: &MlpShape,
        critic: &MlpShape,
        obs: usize,
        act: usize,
        dev: &Device,
    ) -> Result<Self> {
        let z = |shape: &[usize]| -> Result<Tensor> { Ok(Tensor::zeros(shape, DType::F32, dev)?) };
        let actor_acts = actor.activations(2 * b, dev)?;
        let actor_acts_obs = actor_acts
            .iter()
            .map(|t| Ok(t.narrow(1, 0, b)?))
            .collect::<Result<Vec<_>>>()?;
        let actor_g = actor.activations(b, dev)?;
        let g_head = actor_g.last().cloned().expect("an MLP has an output layer");
        let critic_acts = critic.activations(b, dev)?;
        let critic_pre = critic.pre_activations(b, dev)?;
        let critic_g = critic.activations(b, dev)?;
        let q = critic_acts
            .last()
            .expect("an MLP has an output layer")
            .reshape((2, b))?;
        let g_q = critic_g
            .last()
            .expect("an MLP has an output layer")
            .reshape((2, b))?;
        Ok(UpdateWs {
            b,
            obs2: z(&[2 * b, obs])?,
            act: z(&[b, act])?,
            reward: z(&[b])?,
            done: z(&[b])?,
            eps: z(&[2 * b, act])?,
            actor_acts,
            actor_acts_obs,
            actor_g,
            g_head,
            pi: z(&[2 * b, act + 1])?,
            critic_acts,
            critic_pre,
            critic_g,
            q,
            g_q,
            y: z(&[b])?,
            g_act: z(&[b, act])?,
            alpha_grad: z(&[2])?,
            critic_loss: z(&[1])?,
            actor_loss: z(&[1])?,
            bc_loss: z(&[1])?,
            idx: vec![0; b],
            demo_rows: 0,
            updates: 0,
        })
    }
}

impl ActWs {
    fn new(actor: &MlpShape, obs: usize, act: usize, dev: &Device) -> Result<Self> {
        Ok(ActWs {
            obs: Tensor::zeros((1, obs), DType::F32, dev)?,
            eps: Tensor::zeros((1, act), DType::F32, dev)?,
            acts: actor.activations(1, dev)?,
            pi: Tensor::zeros((1, act + 1), DType::F32, dev)?,
            mean: Tensor::zeros((1, act), DType::F32, dev)?,
        })
    }
}

fn shapes(obs: usize, act: usize, config: &SacConfig) -> (MlpShape, MlpShape) {
    let actor = MlpShape {
        name: "actor",
        blocks: 1,
        inputs: vec![("obs", obs)],
        hidden: config.hidden.clone(),
        out: 2 * act,
        layer_norm: false,
    };
    let critic = MlpShape {
        name: "critic",
        blocks: 2,
        inputs: vec![("obs", obs), ("act", act)],
        hidden: config.hidden.clone(),
        out: 1,
        layer_norm: config.critic_layer_norm,
    };
    (actor, critic)
}

/// Check one transition's lengths and values.
fn check_transition(
    sac: &Sac,
    obs: &[f32],
    action: &[f32],
    reward: f32,
    next_obs: &[f32],
) -> Result<()> {
    check_len("observation", obs, sac.obs_dim)?;
    check_len("action", action, sac.act_dim)?;
    check_len("next observation", next_obs, sac.obs_dim)?;
    if !reward.is_finite() {
        return Err(RlError::NonFinite {
            what: "reward",
            index: 0,
        });
    }
    Ok(())
}

/// Store one step into `buffer`, through `pending` with n-step returns: a transition is
/// stored once `n_step` steps are pending, and an episode's end flushes the rest.
#[allow(clippy::too_many_arguments)]
fn store_step(
    buffer: &mut ReplayBuffer,
    pending: &mut PendingSteps,
    config: &SacConfig,
    obs: &[f32],
    action: &[f32],
    reward: f32,
    next_obs: &[f32],
    terminated: bool,
    truncated: bool,
) {
    if config.n_step <= 1 {
        buffer.push(obs, action, reward, next_obs, terminated);
    } else {
        pending.push(obs, action, reward);
        let gamma = config.gamma;
        if terminated || truncated {
            while !pending.is_empty() {
                pending.store_oldest(buffer, next_obs, terminated, gamma);
            }
        } else if pending.len() >= config.n_step {
            pending.store_oldest(buffer, next_obs, false, gamma);
        }
    }
}

fn check_len(what: &'static str, v: &[f32], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(RlError::Length {
            what,
            expected,
            got: v.len(),
        });
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(RlError::NonFinite { what, index }),
        None => Ok(()),
    }
}

impl Sac {
    /// A fresh learner for `obs_dim`-dimensional observations and actions in [-1, 1]^act_dim.
    /// `seed` drives every random choice (initial weights, exploration, sampling).
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        config: &SacConfig,
        seed: u64,
        device: &Device,
    ) -> Result<Sac> {
        validate_config(config)?;
        if obs_dim == 0 || act_dim == 0 {
            return Err(RlError::InvalidConfig {
                what: format!(
                    "observation and action need at least one entry (got {obs_dim}, {act_dim})"
                ),
            });
        }
        let kernels = Kernels::Fused;
        let (actor_shape, critic_shape) = shapes(obs_dim, act_dim, config);
        let actor = ParamGroup::new(actor_shape.param_shapes(), device)?;
        let critic = ParamGroup::new(critic_shape.param_shapes(), device)?;
        let target = Tensor::zeros(critic.n, DType::F32, device)?;
        let target_views = critic.views_of(&target)?;
        let log_alpha = ParamGroup::new(
            vec![("log_alpha".into(), vec![1], Init::Uniform { fan_in: 1 })],
            device,
        )?;
        let alpha = Tensor::zeros(1, DType::F32, device)?;
        let ws = UpdateWs::new(
            config.batch_size,
            &actor_shape,
            &critic_shape,
            obs_dim,
            act_dim,
            device,
        )?;
        let act_ws = ActWs::new(&actor_shape, obs_dim, act_dim, device)?;
        let mut sac = Sac {
            obs_dim,
            act_dim,
            config: config.clone(),
            seed,
            device: device.clone(),
            kernels,
            actor_shape,
            critic_shape,
            actor,
            critic,
            target,
            target_views,
            log_alpha,
            alpha,
            buffer: ReplayBuffer::new(obs_dim, act_dim, config.buffer_size),
            pending: PendingSteps::default(),
            demo: ReplayBuffer::new(obs_dim, act_dim, config.buffer_size),
            demo_pending: PendingSteps::default(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            env_steps: 0,
            stage_steps: 0,
            updates: 0,
            ws,
            act_ws,
        };
        sac.init_weights()?;
        sac.reset_alpha()?;
        Ok(sac)
    }

    /// Use the composite (plain candle ops) or fused CPU kernels. Both compute the same
    /// update; the composite path is the reference and the one other devices use.
    pub fn set_kernels(&mut self, kernels: Kernels) {
        self.kernels = kernels;
    }

    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    pub fn config(&self) -> &SacConfig {
        &self.config
    }

    pub fn device(&self) -> &Device {
        &self.device
    }

    fn init_weights(&mut self) -> Result<()> {
        self.actor.init_uniform(self.kernels, &mut self.rng)?;
        self.critic.init_uniform(self.kernels, &mut self.rng)?;
        self.copy_target()
    }

    fn copy_target(&self) -> Result<()> {
        kernels::polyak(self.kernels, &self.target, &self.critic.flat_values()?, 1.0)
    }

    fn target_entropy(&self) -> f64 {
        self.config.target_entropy.unwrap_or(-(self.act_dim as f64))
    }

    /// α back to the configuration's value (learned: its initial value, fresh Adam state).
    fn reset_alpha(&mut self) -> Result<()> {
        let a = match self.config.ent_coef {
            EntCoefConfig::Fixed(a) => a,
            EntCoefConfig::Auto { init } => init,
        };
        let la = (a.max(f64::MIN_POSITIVE)).ln() as f32;
        kernels::write_host(self.kernels, &self.log_alpha.state, |d| {
            d.fill(0.0);
            d[0] = la;
        })?;
        self.log_alpha.adam_t = 0;
        kernels::write_host(self.kernels, &self.alpha, |d| d[0] = a as f32)
    }

    /// Choose an action for `obs` into `action` (entries in [-1, 1]).
    pub fn act(&mut self, obs: &[f32], mode: ActMode, action: &mut [f32]) -> Result<()> {
        check_len("observation", obs, self.obs_dim)?;
        if action.len() != self.act_dim {
            return Err(RlError::Length {
                what: "action buffer",
                expected: self.act_dim,
                got: action.len(),
            });
        }
        if mode == ActMode::Explore && self.stage_steps < self.config.learning_starts as u64 {
            for a in action.iter_mut() {
                *a = self.rng.random_range(-1.0f32..1.0);
            }
            return Ok(());
        }
        let k = self.kernels;
        let ws = &self.act_ws;
        kernels::write_host(k, &ws.obs, |d| d.copy_from_slice(obs))?;
        self.actor_shape
            .forward(k, &self.actor.values, &[&ws.obs], &ws.acts, &[])?;
        let head = ws
            .acts
            .last()
            .expect("an MLP has an output layer")
            .reshape((1, 2 * self.act_dim))?;
        match mode {
            ActMode::Deterministic => {
                kernels::squash_mean(k, &ws.mean, &head)?;
                action.copy_from_slice(&kernels::to_host(&ws.mean)?);
            }
            ActMode::Explore => {
                let rng = &mut self.rng;
                kernels::write_host(k, &ws.eps, |d| {
                    for v in d.iter_mut() {
                        *v = rng.sample(StandardNormal);
                    }
                })?;
                kernels::squash_fwd(k, &ws.pi, &head, &ws.eps)?;
                let pi = kernels::to_host(&ws.pi)?;
                action.copy_from_slice(&pi[..self.act_dim]);
            }
        }
        Ok(())
    }

    /// Store a transition; every `train_freq` steps past `learning_starts` (in this stage)
    /// run `gradient_steps` updates. `truncated` (the episode ended without terminating)
    /// matters with `n_step` > 1: an n-step return never reaches into the next episode.
    pub fn observe(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
        truncated: bool,
    ) -> Result<UpdateInfo> {
        check_transition(self, obs, action, reward, next_obs)?;
        store_step(
            &mut self.buffer,
            &mut self.pending,
            &self.config,
            obs,
            action,
            reward,
            next_obs,
            terminated,
            truncated,
        );
        self.env_steps += 1;
        self.stage_steps += 1;
        let mut info = UpdateInfo::default();
        if self.stage_steps > self.config.learning_starts as u64
            && self.stage_steps % self.config.train_freq as u64 == 0
        {
            for _ in 0..self.config.gradient_steps {
                self.update()?;
                info.updates += 1;
            }
        }
        Ok(info)
    }

    /// Store a demonstration transition in the demonstration buffer, through its own n-step
    /// accumulator (as [`Sac::observe`] does for online steps). Runs no update and counts
    /// no step: `learning_starts`, `train_freq` and the step counters see online steps only.
    /// Updates sample demonstrations by `demo_ratio`; a stage switch empties the buffer.
    pub fn observe_demo(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
        truncated: bool,
    ) -> Result<()> {
        check_transition(self, obs, action, reward, next_obs)?;
        store_step(
            &mut self.demo,
            &mut self.demo_pending,
            &self.config,
            obs,
            action,
            reward,
            next_obs,
            terminated,
            truncated,
        );
        Ok(())
    }

    /// Transitions in the demonstration buffer.
    pub fn demo_len(&self) -> usize {
        self.demo.len()
    }

    /// The demonstration buffer (read-only).
    pub fn demo_buffer(&self) -> &ReplayBuffer {
        &self.demo
    }

    /// Rows of a batch of `b` drawn from the demonstration buffer.
    fn demo_rows(&self, b: usize) -> usize {
        if self.demo.is_empty() || self.config.demo_ratio <= 0.0 {
            0
        } else if self.buffer.is_empty() {
            // Sampling is with replacement (as SB3), so any non-empty online buffer can give
            // its share; only an empty one (an update before the first online step, e.g.
            // pre-training on demonstrations as RLPD's `pretrain_steps`) takes the whole
            // batch from the demonstrations.
            b
        } else {
            ((self.config.demo_ratio * b as f64).round() as usize).min(b)
        }
    }

    /// Run one gradient update now (critics, actor, α, targets) on a sampled batch: with
    /// demonstrations and `demo_ratio` > 0, its first round(demo_ratio · batch) rows from
    /// the demonstration buffer, the rest from the online buffer. With `demo_bc` > 0 the
    /// actor's loss gains the behaviour-cloning term on those rows.
    pub fn update(&mut self) -> Result<()> {
        let nd = self.demo_rows(self.ws.b);
        if nd < self.ws.b && self.buffer.is_empty() {
            return Err(RlError::InvalidConfig {
                what: "cannot update from an empty replay buffer".into(),
            });
        }
        let k = self.kernels;
        let (o, a) = (self.obs_dim, self.act_dim);
        let target_entropy = self.target_entropy();
        let ws = &mut self.ws;
        let b = ws.b;
        // Demonstration rows first (RLPD interleaves the two parts; the order of a batch's
        // rows does not change the update).
        if nd > 0 {
            self.demo.sample_indices(&mut self.rng, &mut ws.idx[..nd]);
        }
        if nd < b {
            self.buffer.sample_indices(&mut self.rng, &mut ws.idx[nd..]);
        }
        ws.demo_rows = nd;
        let (online, demo, idx) = (&self.buffer, &self.demo, &ws.idx);
        let row = |r: usize| {
            if r < nd {
                (demo, idx[r])
            } else {
                (online, idx[r])
            }
        };
        kernels::write_host(k, &ws.obs2, |d| {
            let (first, second) = d.split_at_mut(b * o);
            for r in 0..b {
                let (buf, i) = row(r);
                first[r * o..(r + 1) * o].copy_from_slice(&buf.obs[i * o..(i + 1) * o]);
                second[r * o..(r + 1) * o].copy_from_slice(&buf.next_obs[i * o..(i + 1) * o]);
            }
        })?;
        kernels::write_host(k, &ws.act, |d| {
            for r in 0..b {
                let (buf, i) = row(r);
                d[r * a..(r + 1) * a].copy_from_slice(&buf.act[i * a..(i + 1) * a]);
            }
        })?;
        kernels::write_host(k, &ws.reward, |d| {
            for (r, v) in d.iter_mut().enumerate() {
                let (buf, i) = row(r);
                *v = buf.reward[i];
            }
        })?;
        kernels::write_host(k, &ws.done, |d| {
            for (r, v) in d.iter_mut().enumerate() {
                let (buf, i) = row(r);
                *v = buf.done[i];
            }
        })?;
        let rng = &mut self.rng;
        kernels::write_host(k, &ws.eps, |d| {
            for v in d.iter_mut() {
                *v = rng.sample(StandardNormal);
            }
        })?;

        // Policy on s and s′ at once (the actor does not change until its own step).
        let obs = ws.obs2.narrow(0, 0, b)?;
        let next_obs = ws.obs2.narrow(0, b, b)?;
        self.actor_shape
            .forward(k, &self.actor.values, &[&ws.obs2], &ws.actor_acts, &[])?;
        let head = ws
            .actor_acts
            .last()
            .expect("output layer")
            .reshape((2 * b, 2 * a))?;
        kernels::squash_fwd(k, &ws.pi, &head, &ws.eps)?;
        let pi_obs = ws.pi.narrow(0, 0, b)?.narrow(1, 0, a)?;
        let logp_obs = ws.pi.narrow(0, 0, b)?.narrow(1, a, 1)?.squeeze(1)?;
        let pi_next = ws.pi.narrow(0, b, b)?.narrow(1, 0, a)?;
        let logp_next = ws.pi.narrow(0, b, b)?.narrow(1, a, 1)?.squeeze(1)?;

        // Entropy coefficient: this update uses α before its own step (as SB3).
        if let EntCoefConfig::Auto { .. } = self.config.ent_coef {
            kernels::exp_into(k, &self.alpha, &self.log_alpha.values[0])?;
            kernels::alpha_grad(
                k,
                &ws.alpha_grad,
                &logp_obs,
                &self.log_alpha.values[0],
                target_entropy,
            )?;
            self.log_alpha.adam_t += 1;
            kernels::adam(
                k,
                &self.log_alpha.state,
                &ws.alpha_grad.narrow(0, 0, 1)?,
                kernels::AdamStep {
                    lr: self.config.learning_rate,
                    beta1: 0.9,
                    beta2: 0.999,
                    eps: 1e-8,
                    t: self.log_alpha.adam_t,
                },
            )?;
        }

        // Soft TD target from the target critics.
        let cs = &self.critic_shape;
        cs.forward(
            k,
            &self.target_views,
            &[&next_obs, &pi_next],
            &ws.critic_acts,
            &ws.critic_pre,
        )?;
        kernels::td_target(
            k,
            &ws.y,
            &ws.q,
            &logp_next,
            &ws.reward,
            &ws.done,
            &self.alpha,
            self.config.gamma,
        )?;

        // Critic step.
        cs.forward(
            k,
            &self.critic.values,
            &[&obs, &ws.act],
            &ws.critic_acts,
            &ws.critic_pre,
        )?;
        kernels::critic_loss_grad(k, &ws.g_q, &ws.critic_loss, &ws.q, &ws.y)?;
        let g_out = ws.critic_g.last().expect("output layer");
        cs.backward(
            k,
            &self.critic.values,
            Some(&self.critic.grads),
            &[&obs, &ws.act],
            &ws.critic_acts,
            &ws.critic_pre,
            g_out,
            &ws.critic_g[..cs.layers() - 1],
            &[],
        )?;
        self.critic.adam_step(k, self.config.learning_rate)?;

        // Actor step through the updated critics (only ∂Q/∂action is needed from them).
        cs.forward(
            k,
            &self.critic.values,
            &[&obs, &pi_obs],
            &ws.critic_acts,
            &ws.critic_pre,
        )?;
        kernels::actor_q_grad(k, &ws.g_q, &ws.actor_loss, &ws.q, &logp_obs, &self.alpha)?;
        cs.backward(
            k,
            &self.critic.values,
            None,
            &[&obs, &pi_obs],
            &ws.critic_acts,
            &ws.critic_pre,
            g_out,
            &ws.critic_g[..cs.layers() - 1],
            &[None, Some(&ws.g_act)],
        )?;
        let g_head = ws.g_head.reshape((b, 2 * a))?;
        let head_obs = head.narrow(0, 0, b)?;
        let eps_obs = ws.eps.narrow(0, 0, b)?;
        kernels::squash_bwd(k, &g_head, &ws.g_act, &head_obs, &eps_obs, &self.alpha)?;
        // Behaviour cloning on the demonstration rows (the batch's first `nd`).
        if self.config.demo_bc > 0.0 {
            if nd > 0 {
                let bc = self.config.demo_bc;
                kernels::bc_grad(k, &g_head, &ws.bc_loss, &head_obs, &ws.act, nd, bc)?;
            } else {
                kernels::write_host(k, &ws.bc_loss, |d| d[0] = 0.0)?;
            }
        }
        let asz = &self.actor_shape;
        asz.backward(
            k,
            &self.actor.values,
            Some(&self.actor.grads),
            &[&obs],
            &ws.actor_acts_obs,
            &[],
            &ws.g_head,
            &ws.actor_g[..asz.layers() - 1],
            &[],
        )?;
        self.actor.adam_step(k, self.config.learning_rate)?;

        // Polyak averaging of the target critics.
        kernels::polyak(
            k,
            &self.target,
            &self.critic.flat_values()?,
            self.config.tau,
        )?;
        self.updates += 1;
        self.ws.updates += 1;
        Ok(())
    }

    /// Start a new curriculum stage with `config`; `transfer` says what carries over.
    /// Every new hyper-parameter takes effect from the next call on. The demonstration
    /// buffer always starts empty (a stage seeds its own demonstrations).
    pub fn switch_stage(&mut self, config: &SacConfig, transfer: &Transfer) -> Result<()> {
        validate_config(config)?;
        if transfer.weights && config.hidden != self.config.hidden {
            return Err(RlError::Transfer {
                what: format!(
                    "weights cannot carry over from hidden sizes {:?} to {:?}",
                    self.config.hidden, config.hidden
                ),
            });
        }
        if transfer.weights && config.critic_layer_norm != self.config.critic_layer_norm {
            return Err(RlError::Transfer {
                what: format!(
                    "weights cannot carry over from critic_layer_norm {} to {}",
                    self.config.critic_layer_norm, config.critic_layer_norm
                ),
            });
        }
        let reshape = config.hidden != self.config.hidden
            || config.critic_layer_norm != self.config.critic_layer_norm;
        self.config = config.clone();
        // Stages end at episode ends, where nothing is pending; a caller that never said an
        // episode ended must not leak its steps into the next stage's returns.
        self.pending = PendingSteps::default();
        self.demo = ReplayBuffer::new(self.obs_dim, self.act_dim, config.buffer_size);
        self.demo_pending = PendingSteps::default();
        if reshape {
            let (actor_shape, critic_shape) = shapes(self.obs_dim, self.act_dim, config);
            self.actor = ParamGroup::new(actor_shape.param_shapes(), &self.device)?;
            self.critic = ParamGroup::new(critic_shape.param_shapes(), &self.device)?;
            self.target = Tensor::zeros(self.critic.n, DType::F32, &self.device)?;
            self.target_views = self.critic.views_of(&self.target)?;
            self.act_ws = ActWs::new(&actor_shape, self.obs_dim, self.act_dim, &self.device)?;
            self.actor_shape = actor_shape;
            self.critic_shape = critic_shape;
        }
        self.ws = UpdateWs::new(
            config.batch_size,
            &self.actor_shape,
            &self.critic_shape,
            self.obs_dim,
            self.act_dim,
            &self.device,
        )?;
        if !transfer.weights {
            self.init_weights()?;
        } else if !transfer.optimizer {
            self.actor.reset_moments(self.kernels)?;
            self.critic.reset_moments(self.kernels)?;
        }
        if !transfer.alpha {
            self.reset_alpha()?;
        } else {
            if let EntCoefConfig::Fixed(_) = config.ent_coef {
                // A fixed coefficient is part of the new configuration, not learned state.
                self.reset_alpha()?;
            } else if !transfer.optimizer {
                let la = kernels::to_host(&self.log_alpha.flat_values()?)?[0];
                kernels::write_host(self.kernels, &self.log_alpha.state, |d| {
                    d.fill(0.0);
                    d[0] = la;
                })?;
                self.log_alpha.adam_t = 0;
            }
        }
        self.buffer = if transfer.buffer {
            if self.buffer.capacity() == config.buffer_size {
                std::mem::replace(&mut self.buffer, ReplayBuffer::new(0, 0, 0))
            } else {
                self.buffer.resized(config.buffer_size)
            }
        } else {
            ReplayBuffer::new(self.obs_dim, self.act_dim, config.buffer_size)
        };
        self.stage_steps = 0;
        Ok(())
    }

    /// Counters, α and the latest losses.
    pub fn stats(&self) -> Result<SacStats> {
        let trained = self.ws.updates > 0;
        let scalar = |t: &Tensor| -> Result<Option<f64>> {
            Ok(if trained {
                Some(kernels::to_host(t)?[0] as f64)
            } else {
                None
            })
        };
        let auto = matches!(self.config.ent_coef, EntCoefConfig::Auto { .. });
        let alpha = if auto {
            (kernels::to_host(&self.log_alpha.values[0])?[0] as f64).exp()
        } else {
            kernels::to_host(&self.alpha)?[0] as f64
        };
        Ok(SacStats {
            env_steps: self.env_steps,
            stage_steps: self.stage_steps,
            updates: self.updates,
            alpha,
            critic_loss: scalar(&self.ws.critic_loss)?,
            actor_loss: scalar(&self.ws.actor_loss)?,
            alpha_loss: if auto {
                scalar(&self.ws.alpha_grad.narrow(0, 1, 1)?)?
            } else {
                None
            },
            bc_loss: if self.config.demo_bc > 0.0 {
                scalar(&self.ws.bc_loss)?
            } else {
                None
            },
            buffer_len: self.buffer.len(),
        })
    }

    /// The replay buffer (read-only).
    pub fn buffer(&self) -> &ReplayBuffer {
        &self.buffer
    }
}
