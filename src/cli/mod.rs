//! One file per command family; each owns its clap arguments and its rendering.

pub mod check;
pub mod diagnostics;
pub mod plan;
pub mod report;
pub mod run;
pub mod sim;
pub mod sweep;

use std::process::ExitCode;

/// Placeholder used until a command is built; says so instead of pretending.
pub fn not_built(command: &str) -> ExitCode {
    eprintln!("kcacc {command}: not built yet in this version");
    ExitCode::from(2)
}
