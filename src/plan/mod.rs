//! The plan IR (the contract), its building from the checked model, and its loader.
//!
//! Front doors: [`compile_file`] (a `.kcac` file to a plan), [`load_compilation`] (to the
//! checked compilation, for similarity and G), [`load_plan`] (read and validate a plan
//! file), [`plan_from_path`] (either, by extension), [`plan_to_json`] (the byte-stable text).

mod compilation;
pub mod explain;
mod front;
pub mod generated;
pub mod ir;
pub mod json_pos;
mod load;
mod tagged;
mod write;

pub use crate::check::model::{DEFAULT_EVALUATION, DEFAULT_SEEDS};
pub use compilation::{
    benchmark_scene, normalize, ordered_placements, scene, sha256_of, BuildError, Compilation,
};
pub use front::{
    compile_file, load_compilation, plan_from_path, vectors_from_path, CompileFailure, Loaded,
    PlanSourceError,
};
pub use ir::*;
pub use load::{
    load_plan, parse_plan, validate, Issue, NotRunnable, PlanLoadError, PlanLoadErrorKind,
    RunnablePlan,
};
pub use write::{plan_to_json, value_to_json};
