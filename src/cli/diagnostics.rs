//! Rendering diagnostics for people (miette's graphical handler) and for tools (one JSON
//! object per line). Every command that reports source errors (check, plan, run, sweep)
//! goes through here so they all look the same.

use kcac::check::Diagnostic;
use miette::{GraphicalReportHandler, GraphicalTheme};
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

/// The graphical handler: colours only on a terminal (and not under `NO_COLOR`); unicode
/// box drawing either way.
fn handler() -> GraphicalReportHandler {
    let stderr_tty = std::io::stderr().is_terminal();
    let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty() && v != "0");
    let theme = if stderr_tty && !no_color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let width = if stderr_tty {
        terminal_width().unwrap_or(100)
    } else {
        100
    };
    GraphicalReportHandler::new_themed(theme).with_width(width)
}

fn terminal_width() -> Option<usize> {
    let (terminal_size::Width(w), _) = terminal_size::terminal_size_of(std::io::stderr())?;
    Some(usize::from(w))
}

/// The human rendering of one diagnostic (what `render` writes for it).
pub fn render_one(d: &Diagnostic, handler: &GraphicalReportHandler) -> String {
    let report = d.to_report();
    let mut out = String::new();
    if handler.render_report(&mut out, report.as_ref()).is_err() {
        out = format!("{d}\n");
    }
    out
}

/// Write every diagnostic: human ones to stderr, JSON lines to stdout.
pub fn emit(diagnostics: &[Diagnostic], format: Format) {
    match format {
        Format::Human => {
            let handler = handler();
            let mut err = std::io::stderr().lock();
            for d in diagnostics {
                if d.file.is_none() && d.primary.is_none() {
                    // Nothing to show but the message (e.g. an unreadable input): one line.
                    let _ = writeln!(err, "{}: {}", d.severity, d.message);
                } else {
                    let _ = write!(err, "{}", render_one(d, &handler));
                }
            }
        }
        Format::Json => {
            let mut out = std::io::stdout().lock();
            for d in diagnostics {
                let _ = writeln!(out, "{}", d.json_line());
            }
        }
    }
}

/// `2 errors, 1 warning`.
pub fn counts(errors: usize, warnings: usize) -> String {
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    format!(
        "{}, {}",
        plural(errors, "error"),
        plural(warnings, "warning")
    )
}

/// A file's diagnostics, then `FILE: 2 errors, 1 warning`; the failure left to return.
pub fn emit_with_counts(file: &std::path::Path, ds: &[Diagnostic]) -> super::Failure {
    emit(ds, Format::Human);
    let errors = ds.iter().filter(|d| d.is_error()).count();
    eprintln!("{}: {}", file.display(), counts(errors, ds.len() - errors));
    super::Failure::said(super::Exit::Findings)
}
