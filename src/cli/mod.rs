//! One file per command family; each owns its clap arguments and its rendering.

pub mod check;
pub mod diagnostics;
pub mod fmt;
pub mod lsp;
pub mod plan;
pub mod report;
pub mod run;
pub mod sim;
pub mod sweep;
