//! The built-in TriFinger two-block world on rapier3d (see docs/simulator.md).
//!
//! - [`action`]: the action modes (what the 9 action numbers command).
//! - [`robot`]: geometry, limits and PD law of the benchmark's robot; fingertip kinematics.
//! - [`layout`]: where blocks and goals start; the arena.
//! - [`world`]: the rapier world, stepped by control actions; fills [`crate::reward::Observables`].
//! - [`observation`]: the benchmark's 84-value structured observation.
//! - [`scripted`]: a scripted pick-and-stack controller (inverse kinematics).
//!
//! This module knows nothing about plans: `run::task_env` joins a world with a task.

pub mod action;
pub mod layout;
pub mod observation;
pub mod robot;
pub mod scripted;
pub mod world;

pub use action::ActionMode;
pub use layout::{CubePose, Layout, BLOCK_SIZE};
pub use observation::{write_observation, OBS_DIM};
pub use robot::JOINTS as ACTION_DIM;
pub use scripted::{ScriptGoal, ScriptedController};
pub use world::{SimConfig, World};
