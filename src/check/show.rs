//! Diagnostics as text for people: miette's graphical boxes (source line, labels, help), one
//! line for a diagnostic with nothing to point at. Pure (a `String`, never printed): the CLI
//! writes it to stderr, the Python bindings put it into their exceptions, so both say the
//! same words.

use super::Diagnostic;
use miette::{GraphicalReportHandler, GraphicalTheme};

/// How the boxes are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    /// ANSI colours (the CLI: only on a terminal, never under `NO_COLOR`).
    pub color: bool,
    /// Line width the boxes wrap at.
    pub width: usize,
}

impl Style {
    /// What `kcacc` writes when standard error is not a terminal: no colours, 100 columns.
    pub const PLAIN: Style = Style {
        color: false,
        width: 100,
    };
}

fn handler(style: Style) -> GraphicalReportHandler {
    let theme = if style.color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    GraphicalReportHandler::new_themed(theme).with_width(style.width)
}

/// The human rendering of one diagnostic with a source position (its box).
fn boxed(d: &Diagnostic, handler: &GraphicalReportHandler) -> String {
    let report = d.to_report();
    let mut out = String::new();
    if handler.render_report(&mut out, report.as_ref()).is_err() {
        out = format!("{d}\n");
    }
    out
}

/// Every diagnostic as `kcacc` shows it: a box each, or `error: MESSAGE` for one with
/// nothing to show but its message (e.g. an unreadable input).
pub fn human(diagnostics: &[Diagnostic], style: Style) -> String {
    let handler = handler(style);
    let mut out = String::new();
    for d in diagnostics {
        if d.file.is_none() && d.primary.is_none() {
            out.push_str(&format!("{}: {}\n", d.severity, d.message));
        } else {
            out.push_str(&boxed(d, &handler));
        }
    }
    out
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
