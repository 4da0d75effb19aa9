//! A preallocated f32 ring buffer of transitions with uniform sampling.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Transitions (s, a, r, s′, terminated) in flat row-major arrays; the oldest row is
/// overwritten once `capacity` rows are stored.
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
    /// 1.0 where the episode terminated (no bootstrapping), else 0.0.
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
        let (o, a, i) = (self.obs_dim, self.act_dim, self.pos);
        self.obs[i * o..(i + 1) * o].copy_from_slice(obs);
        self.act[i * a..(i + 1) * a].copy_from_slice(act);
        self.reward[i] = reward;
        self.next_obs[i * o..(i + 1) * o].copy_from_slice(next_obs);
        self.done[i] = if done { 1.0 } else { 0.0 };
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
