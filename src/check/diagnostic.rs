//! Diagnostics as data: what the checker found, where, and what to do about it. Rendering
//! (miette, JSON) happens at the CLI edge; [`Diagnostic::to_report`] builds the miette view.

use crate::syntax::Span;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One source file's text as the checker saw it, shared by its diagnostics.
#[derive(Debug)]
pub struct SourceFile {
    /// The path as given (root) or as resolved from an import (relative to the importer).
    pub path: PathBuf,
    /// The text; invalid UTF-8 is replaced with U+FFFD after the first bad byte's offset.
    pub text: String,
    /// Byte offset of each line's start.
    line_starts: Vec<usize>,
}

impl SourceFile {
    pub fn new(path: PathBuf, text: String) -> SourceFile {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        SourceFile {
            path,
            text,
            line_starts,
        }
    }

    /// The name shown in messages (the path with `/` separators).
    pub fn name(&self) -> String {
        self.path.display().to_string()
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (u32, u32) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let col = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        (line as u32 + 1, col as u32 + 1)
    }

    /// 1-based line of a byte offset.
    pub fn line(&self, offset: usize) -> u32 {
        self.line_col(offset).0
    }

    /// The source text of a span (empty if the span is not on char boundaries).
    pub fn slice(&self, span: Span) -> &str {
        self.text.get(span.start..span.end).unwrap_or("")
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    Error,
    Warning,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        })
    }
}

/// A labelled span.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Label {
    pub span: Span,
    pub text: String,
}

/// One finding. `file` is absent only for errors that have no file to point into (a
/// missing root file); such diagnostics have no labels.
#[derive(Debug, Clone)]
pub struct Diagnostic {
    /// Stable code, e.g. `kcac::name::unknown` (see docs/language.md).
    pub code: &'static str,
    pub severity: Severity,
    pub message: String,
    pub file: Option<Arc<SourceFile>>,
    /// The span the diagnostic is about.
    pub primary: Option<Label>,
    /// Other spans in the same file that explain it.
    pub secondary: Vec<Label>,
    pub help: Option<String>,
}

impl Diagnostic {
    pub fn error(code: &'static str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            severity: Severity::Error,
            message: message.into(),
            file: None,
            primary: None,
            secondary: Vec::new(),
            help: None,
        }
    }

    pub fn warning(code: &'static str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, message)
        }
    }

    pub fn at(
        mut self,
        file: &Arc<SourceFile>,
        span: Span,
        label: impl Into<String>,
    ) -> Diagnostic {
        self.file = Some(file.clone());
        self.primary = Some(Label {
            span,
            text: label.into(),
        });
        self
    }

    pub fn with_label(mut self, span: Span, label: impl Into<String>) -> Diagnostic {
        self.secondary.push(Label {
            span,
            text: label.into(),
        });
        self
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// 1-based line and column of the primary span, if any.
    pub fn line_col(&self) -> Option<(u32, u32)> {
        match (&self.file, &self.primary) {
            (Some(f), Some(l)) => Some(f.line_col(l.span.start)),
            _ => None,
        }
    }

    /// A key that identifies the same finding reached twice (through two root files).
    pub(crate) fn dedup_key(&self) -> (Option<PathBuf>, Option<Span>, &'static str, String) {
        (
            self.file.as_ref().map(|f| f.path.clone()),
            self.primary.as_ref().map(|l| l.span),
            self.code,
            self.message.clone(),
        )
    }

    /// One JSON line: code, severity, message, file, line, column (1-based), offset and length
    /// (bytes), label, help. Absent values are `null`.
    pub fn json_line(&self) -> String {
        let (line, column) = match self.line_col() {
            Some((l, c)) => (Some(l), Some(c)),
            None => (None, None),
        };
        let v = serde_json::json!({
            "code": self.code,
            "severity": match self.severity { Severity::Error => "error", Severity::Warning => "warning" },
            "message": self.message,
            "file": self.file.as_ref().map(|f| f.name()),
            "line": line,
            "column": column,
            "offset": self.primary.as_ref().map(|l| l.span.start),
            "length": self.primary.as_ref().map(|l| l.span.len()),
            "label": self.primary.as_ref().map(|l| l.text.clone()),
            "help": self.help,
        });
        v.to_string()
    }

    /// A miette report of this diagnostic, with its file as source code.
    pub fn to_report(&self) -> miette::Report {
        let severity = match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        };
        let mut labels = Vec::new();
        if let Some(l) = &self.primary {
            labels.push(miette::LabeledSpan::new_primary_with_span(
                Some(l.text.clone()),
                (l.span.start, l.span.len()),
            ));
        }
        for l in &self.secondary {
            labels.push(miette::LabeledSpan::new_with_span(
                Some(l.text.clone()),
                (l.span.start, l.span.len()),
            ));
        }
        let mut d = miette::MietteDiagnostic::new(self.message.clone())
            .with_code(self.code)
            .with_severity(severity);
        if !labels.is_empty() {
            d = d.with_labels(labels);
        }
        if let Some(h) = &self.help {
            d = d.with_help(h.clone());
        }
        let report = miette::Report::new(d);
        match &self.file {
            Some(f) => report.with_source_code(miette::NamedSource::new(f.name(), f.text.clone())),
            None => report,
        }
    }
}

impl fmt::Display for Diagnostic {
    /// One line: `file:line:col: error[code]: message`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}", file.name())?;
            if let Some((line, col)) = self.line_col() {
                write!(f, ":{line}:{col}")?;
            }
            write!(f, ": ")?;
        }
        write!(f, "{}[{}]: {}", self.severity, self.code, self.message)
    }
}
