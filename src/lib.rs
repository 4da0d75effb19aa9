//! kcac: the compiler and runner behind `kcacc`.
//!
//! One pipeline, one module per stage (see `HACKING.md`):
//! `syntax` (pest → AST with spans) → `check` (names, types, rules) → `analysis`
//! (similarity, M, G) → `plan` (the serde IR, the only thing the runner reads) →
//! `run` (simulator + SAC + stage executor) → `report`; `rundir` is the run directory's
//! contract (its files, rows and events), which `run` writes and the readers read.
//! `reward` is the expression IR shared by the plan and the runner; `env` is the narrow
//! environment interface that the simulator and the reference environments implement;
//! `atomic` is the one crash-safe whole-file write every module uses.
//! Nothing here prints (enforced below; `run`'s progress and signal layer is the one
//! exception): the CLI (`src/main.rs`, `src/cli/`) prints diagnostics in the text
//! `check::show` makes of them, and the Python bindings (`python/`) raise the same text.
#![warn(clippy::print_stdout, clippy::print_stderr)]

pub mod analysis;
pub mod atomic;
pub mod check;
pub mod env;
pub mod fit;
pub mod fmt;
pub mod lsp;
pub mod num;
pub mod plan;
pub mod render;
pub mod report;
pub mod reward;
pub mod rl;
pub mod run;
pub mod rundir;
pub mod sim;
pub mod sweep;
pub mod syntax;
pub mod text;
pub mod vocab;
