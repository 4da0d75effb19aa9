//! The plan IR (the contract), its building from the checked model, and its loader.
//!
//! Front doors: [`load_plan`] reads and validates a plan file; [`Compilation::plan`] builds
//! one from a checked compilation.

mod compilation;
pub mod ir;
pub mod json_pos;
mod load;
mod tagged;
mod write;

pub use compilation::{
    benchmark_scene, ordered_placements, scene, seconds_to_steps, BuildError, Compilation,
    ComponentDecl, EpisodeLength, TaskDecl,
};
pub use ir::*;
pub use load::{load_plan, parse_plan, validate, Issue, PlanLoadError, PlanLoadErrorKind};
pub use write::{plan_to_json, value_to_json};
