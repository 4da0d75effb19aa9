//! The plan IR (the contract), its building from the checked model, and its loader.
//!
//! Front doors: [`check_and_schedule`] (check every file, then schedule every curriculum and
//! sweep grid point, failures as typed diagnostics: `kcacc check`, and through
//! [`load_compilation`] `kcacc plan`; [`check_and_schedule_source`] for the language
//! server), [`compile_file`] (a `.kcac` file to a plan), [`load_compilation`] (to the
//! checked compilation, for similarity and G), [`load_plan`] (read and validate a plan
//! file), [`plan_from_path`] (either, by extension), [`plan_to_json`] (the byte-stable text).

mod checked;
mod compilation;
pub mod explain;
mod front;
pub mod generated;
pub mod grid;
pub mod ir;
pub mod json_pos;
mod load;
mod tagged;
mod write;

pub use crate::check::model::{DEFAULT_EVALUATION, DEFAULT_SEEDS};
pub use checked::{
    check_and_schedule, check_and_schedule_source, schedule_code, schedule_diagnostic,
    schedule_diagnostics, Checked, CheckedFile, SourceChecked,
};
pub use compilation::{
    benchmark_scene, ordered_placements, scene, sha256_of, BuildError, Compilation,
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
