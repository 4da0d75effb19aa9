//! A preallocated f32 ring buffer of transitions with uniform sampling.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Transitions (s, a, r, s′, done) in flat row-major arrays; the oldest row is overwritten
/// once `capacity` rows are stored.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    pub(crate) obs_dim: usize,
    pub(crate) act_dim: usize,
    pub(crate) capacity: usize,
    /// Rows stored (≤ capacity).
    pub(crate) len: usize,
    /// Row the next push writes.
    pub(crate) pos: usize,
    pub(crate) obs: Vec<f32>,
    pub(crate) act: Vec<f32>,
    pub(crate) reward: Vec<f32>,
    pub(crate) next_obs: Vec<f32>,
    /// 1 − the extra discount of the bootstrap: 1.0 where the episode terminated (no
    /// bootstrapping), 0.0 for a one-step transition, 1 − γ^(m−1) for an m-step one (the TD
    /// target r + γ(1 − done)V(s′) is then the m-step target).
    pub(crate) done: Vec<f32>,
}

impl ReplayBuffer {
    pub fn new(obs_dim: usize, act_dim: usize, capacity: usize) -> Self {
        ReplayBuffer {
            obs_dim,
            act_dim,
            capacity,
            len: 0,
            pos: 0,
            obs: vec![0.0; capacity * obs_dim],
            act: vec![0.0; capacity * act_dim],
            reward: vec![0.0; capacity],
            next_obs: vec![0.0; capacity * obs_dim],
            done: vec![0.0; capacity],
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Store one transition (lengths were checked by the caller).
    pub fn push(&mut self, obs: &[f32], act: &[f32], reward: f32, next_obs: &[f32], done: bool) {
        self.push_discounted(obs, act, reward, next_obs, if done { 1.0 } else { 0.0 });
    }

    /// Store one transition with its `done` value as [`ReplayBuffer::done`] defines it.
    pub fn push_discounted(
        &mut self,
        obs: &[f32],
        act: &[f32],
        reward: f32,
        next_obs: &[f32],
        done: f32,
    ) {
        let (o, a, i) = (self.obs_dim, self.act_dim, self.pos);
        self.obs[i * o..(i + 1) * o].copy_from_slice(obs);
        self.act[i * a..(i + 1) * a].copy_from_slice(act);
        self.reward[i] = reward;
        self.next_obs[i * o..(i + 1) * o].copy_from_slice(next_obs);
        self.done[i] = done;
        self.pos = (self.pos + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Draw `idx.len()` row indices uniformly with replacement (as SB3).
    pub fn sample_indices(&self, rng: &mut ChaCha8Rng, idx: &mut [usize]) {
        for i in idx.iter_mut() {
            *i = rng.random_range(0..self.len);
        }
    }

    /// Stored rows from oldest to newest.
    pub fn chronological(&self) -> impl Iterator<Item = usize> + '_ {
        let start = if self.len < self.capacity {
            0
        } else {
            self.pos
        };
        (0..self.len).map(move |k| (start + k) % self.capacity)
    }

    /// A copy holding the newest `min(len, capacity)` rows in a buffer of `capacity` rows.
    pub fn resized(&self, capacity: usize) -> ReplayBuffer {
        let mut out = ReplayBuffer::new(self.obs_dim, self.act_dim, capacity);
        let skip = self.len.saturating_sub(capacity);
        let (o, a) = (self.obs_dim, self.act_dim);
        for r in self.chronological().skip(skip) {
            out.push(
                &self.obs[r * o..(r + 1) * o],
                &self.act[r * a..(r + 1) * a],
                self.reward[r],
                &self.next_obs[r * o..(r + 1) * o],
                self.done[r] != 0.0,
            );
        }
        out
    }
}

/// The steps of the episode in progress not yet stored as n-step transitions (at most n).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PendingSteps {
    pub(crate) obs: Vec<f32>,
    pub(crate) act: Vec<f32>,
    pub(crate) reward: Vec<f32>,
}

impl PendingSteps {
    pub fn len(&self) -> usize {
        self.reward.len()
    }

    pub fn is_empty(&self) -> bool {
        self.reward.is_empty()
    }

    pub(crate) fn push(&mut self, obs: &[f32], act: &[f32], reward: f32) {
        self.obs.extend_from_slice(obs);
        self.act.extend_from_slice(act);
        self.reward.push(reward);
    }

    /// Move the oldest step into `buffer` as one transition to `next_obs`: its discounted
    /// return over the pending steps, and the bootstrap discount of their count.
    pub(crate) fn store_oldest(
        &mut self,
        buffer: &mut ReplayBuffer,
        next_obs: &[f32],
        terminated: bool,
        gamma: f64,
    ) {
        let (o, a, m) = (buffer.obs_dim, buffer.act_dim, self.len());
        let mut ret = 0.0f64;
        for r in self.reward.iter().rev() {
            ret = f64::from(*r) + gamma * ret;
        }
        let done = if terminated {
            1.0
        } else {
            1.0 - gamma.powi(m as i32 - 1)
        };
        buffer.push_discounted(
            &self.obs[..o],
            &self.act[..a],
            ret as f32,
            next_obs,
            done as f32,
        );
        self.obs.drain(..o);
        self.act.drain(..a);
        self.reward.remove(0);
    }
}
