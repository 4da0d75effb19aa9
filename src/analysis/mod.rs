//! Analyses over the checked model: presence vectors and similarity (the paper's §4.2), the
//! rules' M (stage lengths and learning parameters with provenance) and G (ranked chains of
//! sub-tasks for a target). They read the checked model (`check::model`), and return plain
//! data; nothing here prints.

pub mod generate;
pub mod schedule;
pub mod similarity;
#[cfg(test)]
mod test_support;

pub use generate::{generate, Chain, GenerateError, GenerateRequest, Generated, Rejection};
pub use schedule::{
    curriculum_metric, schedule, ScheduleContext, ScheduleError, ScheduleErrorKind,
};
pub use similarity::{Metric, TaskVectors};
