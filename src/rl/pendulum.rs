//! Gymnasium's `Pendulum-v1` as an [`Env`]: swing a pendulum up and keep it upright.
//!
//! Same dynamics, reward, limits and 200-step truncation as gymnasium 1.x
//! (`classic_control/pendulum.py`); the action in [-1, 1] is scaled to the torque range
//! [-2, 2] the way SB3 rescales its squashed actions.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::env::{validate_action, Env, EnvError, Step};

pub const MAX_SPEED: f64 = 8.0;
pub const MAX_TORQUE: f64 = 2.0;
pub const DT: f64 = 0.05;
pub const G: f64 = 10.0;
pub const MASS: f64 = 1.0;
pub const LENGTH: f64 = 1.0;
/// Gymnasium's `TimeLimit` for Pendulum-v1.
pub const MAX_EPISODE_STEPS: usize = 200;

/// The pendulum's state: angle (0 = upright) and angular velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
    steps: usize,
    running: bool,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self::new()
    }
}

fn angle_normalize(x: f64) -> f64 {
    (x + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

impl Pendulum {
    pub fn new() -> Self {
        Pendulum {
            theta: 0.0,
            theta_dot: 0.0,
            steps: 0,
            running: false,
        }
    }

    /// Angle and angular velocity.
    pub fn state(&self) -> (f64, f64) {
        (self.theta, self.theta_dot)
    }

    /// Put the pendulum into a given state (tests, demonstrations).
    pub fn set_state(&mut self, theta: f64, theta_dot: f64) {
        self.theta = theta;
        self.theta_dot = theta_dot;
        self.steps = 0;
        self.running = true;
    }

    fn write_obs(&self, obs: &mut [f32]) {
        obs[0] = self.theta.cos() as f32;
        obs[1] = self.theta.sin() as f32;
        obs[2] = self.theta_dot as f32;
    }
}

impl Env for Pendulum {
    fn observation_dim(&self) -> usize {
        3
    }

    fn action_dim(&self) -> usize {
        1
    }

    /// Angle uniform in [-π, π], velocity uniform in [-1, 1].
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        if obs.len() != 3 {
            return Err(EnvError::Setup {
                what: format!("observation buffer has {} entries, expected 3", obs.len()),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.theta = rng.random_range(-std::f64::consts::PI..=std::f64::consts::PI);
        self.theta_dot = rng.random_range(-1.0..=1.0);
        self.steps = 0;
        self.running = true;
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        validate_action(action, 1)?;
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        if obs.len() != 3 {
            return Err(EnvError::Setup {
                what: format!("observation buffer has {} entries, expected 3", obs.len()),
            });
        }
        let u = (action[0] as f64 * MAX_TORQUE).clamp(-MAX_TORQUE, MAX_TORQUE);
        let (th, thdot) = (self.theta, self.theta_dot);
        let cost = angle_normalize(th).powi(2) + 0.1 * thdot * thdot + 0.001 * u * u;
        let new_thdot = (thdot
            + (3.0 * G / (2.0 * LENGTH) * th.sin() + 3.0 / (MASS * LENGTH * LENGTH) * u) * DT)
            .clamp(-MAX_SPEED, MAX_SPEED);
        self.theta = th + new_thdot * DT;
        self.theta_dot = new_thdot;
        self.steps += 1;
        let truncated = self.steps >= MAX_EPISODE_STEPS;
        if truncated {
            self.running = false;
        }
        self.write_obs(obs);
        Ok(Step {
            reward: -cost,
            terminated: false,
            truncated,
        })
    }
}
