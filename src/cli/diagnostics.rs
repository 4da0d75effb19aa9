//! Writing diagnostics for people (`kcac::check::show`: miette's graphical boxes, styled for
//! this terminal) and for tools (one JSON object per line). Every command that reports
//! source errors (check, plan, run, sweep) goes through here so they all look the same.

use kcac::check::show::{self, Style};
use kcac::check::Diagnostic;
use std::io::{IsTerminal, Write};

/// How diagnostics are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// Boxes with the source line, labels and help, on stderr.
    #[default]
    Human,
    /// One JSON object per diagnostic per line, on stdout.
    Json,
}

/// The style on this terminal: colours only on a terminal (and not under `NO_COLOR`);
/// unicode box drawing either way; the terminal's width, 100 columns off a terminal.
fn style() -> Style {
    let stderr_tty = std::io::stderr().is_terminal();
    let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty() && v != "0");
    Style {
        color: stderr_tty && !no_color,
        width: if stderr_tty {
            terminal_width().unwrap_or(100)
        } else {
            100
        },
    }
}

fn terminal_width() -> Option<usize> {
    let (terminal_size::Width(w), _) = terminal_size::terminal_size_of(std::io::stderr())?;
    Some(usize::from(w))
}

/// Write every diagnostic: human ones to stderr, JSON lines to stdout.
pub fn emit(diagnostics: &[Diagnostic], format: Format) {
    match format {
        Format::Human => {
            let _ = write!(
                std::io::stderr().lock(),
                "{}",
                show::human(diagnostics, style())
            );
        }
        Format::Json => {
            let mut out = std::io::stdout().lock();
            for d in diagnostics {
                let _ = writeln!(out, "{}", d.json_line());
            }
        }
    }
}

pub use kcac::check::show::counts;

/// A file's diagnostics, then `FILE: 2 errors, 1 warning`; the failure left to return.
pub fn emit_with_counts(file: &std::path::Path, ds: &[Diagnostic]) -> super::Failure {
    emit(ds, Format::Human);
    let errors = ds.iter().filter(|d| d.is_error()).count();
    eprintln!("{}: {}", file.display(), counts(errors, ds.len() - errors));
    super::Failure::said(super::Exit::Findings)
}
