//! The command-line edge: one file per command family; each owns its clap arguments, calls
//! the library and renders the result. Every command returns an [`Outcome`]; `main` turns it
//! into the process's exit code with [`finish`], the one place where exit codes are chosen.

pub mod check;
pub mod diagnostics;
pub mod fmt;
pub mod lsp;
pub mod plan;
pub mod render;
pub mod report;
pub mod rules;
pub mod run;
pub mod sim;
pub mod sweep;

use std::process::ExitCode;

/// The exit codes other than success (docs/running.md): 1 the input has errors or there is
/// no answer, 2 usage or I/O, 130 interrupted (checkpointed; `--resume` continues).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    Findings = 1,
    Usage = 2,
    Interrupted = 130,
}

impl Exit {
    /// `Usage` for a usage or I/O problem, else `Findings`.
    pub fn usage_or_findings(usage_or_io: bool) -> Exit {
        if usage_or_io {
            Exit::Usage
        } else {
            Exit::Findings
        }
    }
}

/// A command that did not succeed: its exit code and what is left to say (`None` when the
/// command already rendered it, e.g. as diagnostics).
#[derive(Debug)]
pub struct Failure {
    pub code: Exit,
    pub message: Option<String>,
}

pub type Outcome = Result<(), Failure>;

impl Failure {
    pub fn new(code: Exit, message: impl std::fmt::Display) -> Failure {
        Failure {
            code,
            message: Some(message.to_string()),
        }
    }
    /// Bad input content, or no answer: exit 1.
    pub fn findings(message: impl std::fmt::Display) -> Failure {
        Failure::new(Exit::Findings, message)
    }
    /// A usage or I/O problem: exit 2.
    pub fn usage(message: impl std::fmt::Display) -> Failure {
        Failure::new(Exit::Usage, message)
    }
    /// Already reported (diagnostics, a table of failures): only the code is left.
    pub fn said(code: Exit) -> Failure {
        Failure {
            code,
            message: None,
        }
    }
}

/// A library error that knows whether it is a usage or I/O problem (exit 2) or a finding
/// about the input (exit 1); `?` turns it into a [`Failure`] with its message.
pub trait Classified: std::fmt::Display {
    fn usage_or_io(&self) -> bool;
}

impl<E: Classified> From<E> for Failure {
    fn from(e: E) -> Failure {
        Failure::new(Exit::usage_or_findings(e.usage_or_io()), e)
    }
}

macro_rules! classified {
    ($($t:ty => |$e:ident| $usage:expr;)*) => {
        $(impl Classified for $t {
            fn usage_or_io(&self) -> bool {
                let $e = self;
                $usage
            }
        })*
    };
}

classified! {
    kcac::run::RunError => |e| e.is_usage_or_io();
    kcac::run::trace::TraceError => |e| e.is_io();
    kcac::run::rollout::RolloutError => |e| matches!(e, kcac::run::rollout::RolloutError::Consumer(_));
    kcac::render::front::RenderError => |e| e.is_usage_or_io();
    kcac::render::report::ReportRenderError => |e| e.is_usage_or_io();
    kcac::fit::FitError => |e| e.is_usage_or_io();
    kcac::sweep::PrepareError => |e| e.is_usage_or_io();
    kcac::plan::PlanLoadError => |e| e.kind == kcac::plan::PlanLoadErrorKind::Io;
}

/// A `--threshold`: a fraction of episodes solved, 0 to 1.
pub fn fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if (0.0..=1.0).contains(&x) => Ok(x),
        _ => Err(format!(
            "`{s}` is not a fraction of episodes solved (0 to 1)"
        )),
    }
}

/// Print what a failure has left to say, as `error: ...` on stderr, and give its exit code.
pub fn finish(outcome: Outcome) -> ExitCode {
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            if let Some(m) = f.message {
                eprintln!("error: {m}");
            }
            ExitCode::from(f.code as u8)
        }
    }
}
