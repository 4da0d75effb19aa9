//! `kcacc fmt`: one canonical layout for `.kcac` files (docs/editors.md, "Layout").
//!
//! The formatter works on the lexical grammar's lossless token scan
//! ([`crate::syntax::lex`]) of a file that parses: it only
//! changes the whitespace between tokens, so every token and every comment stays where it
//! was relative to the others. Before a result is returned it is scanned and parsed again
//! and compared with the input (same tokens, same comments, same doc comments on the same
//! declarations); a file that would differ is refused, never rewritten.
//!
//! Front doors: [`format_text`] (one text, for standard input and the language server) and
//! [`format_files`] (files on disk, in place or as a check).

mod layout;

use crate::check::{Diagnostic, SourceFile};
use crate::syntax::ast::{self, Expr, ExprKind, ItemKind, RewardItem, RewardSum, TaskItem};
use crate::syntax::lex;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest file the formatter reads (the checker's limit).
pub use crate::check::MAX_FILE_BYTES;

/// The canonical layout of `text`, or the diagnostics that keep it from being formatted (the
/// file's syntax errors, or a refusal when the layout would not preserve its tokens). `path`
/// only names the file in diagnostics.
pub fn format_text(path: &Path, text: &str) -> Result<String, Vec<Diagnostic>> {
    let file = Arc::new(SourceFile::new(path.to_path_buf(), text.to_string()));
    let ast = crate::syntax::parse(text).map_err(|errors| {
        errors
            .into_iter()
            .map(|e| {
                let mut d = Diagnostic::error(e.code, e.message).at(&file, e.span, e.label);
                d.help = e.help;
                d
            })
            .collect::<Vec<_>>()
    })?;
    let refuse = |what: &str, at: usize| {
        vec![Diagnostic::error(
            "kcac::fmt::internal",
            format!("the formatter cannot lay out this file without changing it ({what})"),
        )
        .at(&file, ast::Span::new(at, at), "here")
        .with_help("the file is left as it is; please report this as a bug with the file")]
    };
    let toks = lex::scan(text).map_err(|at| refuse("a byte it cannot read", at))?;
    let signs = binary_signs(&ast);
    let out = layout::layout(&toks, &signs);
    // The safety net: the same tokens, the same comments, the same documentation.
    let again = lex::scan(&out).map_err(|at| refuse("an unreadable result", at))?;
    let key = |t: &lex::Tok<'_>| (t.kind, normalize(t));
    if let Some(k) = toks
        .iter()
        .zip(&again)
        .position(|(a, b)| key(a) != key(b))
        .or((toks.len() != again.len()).then_some(toks.len().min(again.len())))
    {
        let at = toks.get(k).map_or(text.len(), |t| t.start);
        return Err(refuse("a token would change", at));
    }
    match crate::syntax::parse(&out) {
        Ok(re) if docs(&re) == docs(&ast) => Ok(out),
        Ok(_) => Err(refuse("a doc comment would move", 0)),
        Err(_) => Err(refuse("the result would not parse", 0)),
    }
}

fn normalize(t: &lex::Tok<'_>) -> String {
    match t.kind {
        lex::Kind::BlockComment => t
            .text
            .split('\n')
            .map(str::trim_end)
            .collect::<Vec<_>>()
            .join("\n"),
        _ => t.text.to_string(),
    }
}

fn docs(f: &ast::File) -> Vec<Option<String>> {
    f.items.iter().map(|i| i.doc.clone()).collect()
}

/// Offsets of the `+` and `-` tokens that are binary operators: those of binary
/// expressions and the signs between reward items. Every other sign is a prefix.
fn binary_signs(file: &ast::File) -> HashSet<usize> {
    let mut out = HashSet::new();
    for item in &file.items {
        match &item.kind {
            ItemKind::Component(c) => expr_signs(&c.expr, &mut out),
            ItemKind::Task(t) => {
                for ti in &t.items {
                    match ti {
                        TaskItem::Placement(p) => expr_signs(&p.expr, &mut out),
                        TaskItem::Reward(r) => sum_signs(&r.sum, &mut out),
                        TaskItem::Success(s) => expr_signs(&s.expr, &mut out),
                        TaskItem::Episode(_) => {}
                    }
                }
            }
            _ => {}
        }
    }
    out
}

fn sum_signs(sum: &RewardSum, out: &mut HashSet<usize>) {
    for (k, item) in sum.items.iter().enumerate() {
        if k > 0 {
            out.insert(item.span.start);
        }
        match &item.item {
            RewardItem::Term(t) => expr_signs(&t.body, out),
            RewardItem::Gate(g) => {
                expr_signs(&g.cond, out);
                sum_signs(&g.then, out);
                if let Some(o) = &g.otherwise {
                    sum_signs(o, out);
                }
            }
        }
    }
}

fn expr_signs(e: &Expr, out: &mut HashSet<usize>) {
    match &e.kind {
        ExprKind::Num(_) | ExprKind::Name(_) => {}
        ExprKind::Call { args, .. } | ExprKind::Vector(args) => {
            for a in args {
                expr_signs(a, out);
            }
        }
        ExprKind::Field { of, .. } => expr_signs(of, out),
        ExprKind::Unary { arg, .. } => expr_signs(arg, out),
        ExprKind::Binary {
            op_span, lhs, rhs, ..
        } => {
            out.insert(op_span.start);
            expr_signs(lhs, out);
            expr_signs(rhs, out);
        }
    }
}

/// What [`format_files`] does with each file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Rewrite files whose layout changes (through a temporary file and a rename).
    Write,
    /// Only say which files would change.
    Check,
}

/// One file's outcome.
#[derive(Debug)]
pub enum FileOutcome {
    /// Already in the canonical layout.
    Unchanged,
    /// Rewritten ([`Mode::Write`]) or would be ([`Mode::Check`]).
    Changed,
    /// Left as it is: its syntax errors (or the formatter's refusal).
    Rejected(Vec<Diagnostic>),
    /// Could not be read or written (a one-line message naming the path).
    Io(String),
}

/// The result of [`format_files`]: one outcome per path, in order.
#[derive(Debug, Default)]
pub struct FmtReport {
    pub files: Vec<(PathBuf, FileOutcome)>,
}

impl FmtReport {
    /// `3 files: 1 changed` (`would change` under `--check`).
    pub fn tally(&self, mode: Mode) -> String {
        let n = self.files.len();
        let verb = match mode {
            Mode::Check => "would change",
            Mode::Write => "changed",
        };
        let s = if n == 1 { "" } else { "s" };
        format!("{n} file{s}: {} {verb}", self.changed().count())
    }

    pub fn changed(&self) -> impl Iterator<Item = &Path> {
        self.files
            .iter()
            .filter(|(_, o)| matches!(o, FileOutcome::Changed))
            .map(|(p, _)| p.as_path())
    }

    pub fn has_io_errors(&self) -> bool {
        self.files
            .iter()
            .any(|(_, o)| matches!(o, FileOutcome::Io(_)))
    }

    pub fn has_rejections(&self) -> bool {
        self.files
            .iter()
            .any(|(_, o)| matches!(o, FileOutcome::Rejected(_)))
    }
}

/// Read a file as the checker does: at most [`MAX_FILE_BYTES`], UTF-8.
pub fn read_source(path: &Path) -> Result<Result<String, Vec<Diagnostic>>, String> {
    let meta =
        std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if meta.is_dir() {
        return Err(format!("cannot read {}: it is a directory", path.display()));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!(
            "cannot read {}: larger than {MAX_FILE_BYTES} bytes",
            path.display()
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Ok(from_bytes(path, bytes))
}

/// UTF-8 text, or the `kcac::io::utf8` diagnostic at the first bad byte.
/// Standard input for editors: the bytes formatted (only valid syntax is needed), and
/// whether that changed them.
pub fn format_bytes(path: &Path, bytes: Vec<u8>) -> Result<(bool, String), Vec<Diagnostic>> {
    let text = from_bytes(path, bytes)?;
    let out = format_text(path, &text)?;
    Ok((out != text, out))
}

pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<String, Vec<Diagnostic>> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
        let file = Arc::new(SourceFile::new(path.to_path_buf(), text));
        vec![
            Diagnostic::error("kcac::io::utf8", "this file is not valid UTF-8")
                .at(
                    &file,
                    ast::Span::new(at, at + '\u{FFFD}'.len_utf8()),
                    "the first invalid byte is here",
                )
                .with_help("save the file as UTF-8"),
        ]
    })
}

/// Format every file. A file with syntax errors is left untouched (its diagnostics are in
/// its outcome); a changed file is written to a temporary file beside it and renamed over
/// it, so a failure never leaves half a file.
/// The checker's diagnostics for `text` as the file at `path` when it has errors.
fn checked(path: &Path, text: &str) -> Result<(), Vec<Diagnostic>> {
    let (program, diagnostics) = crate::check::check_source(path, text);
    if program.is_some() {
        Ok(())
    } else {
        Err(diagnostics)
    }
}

pub fn format_files(paths: &[PathBuf], mode: Mode) -> FmtReport {
    let mut report = FmtReport::default();
    for path in paths {
        let outcome = match read_source(path) {
            Err(message) => FileOutcome::Io(message),
            Ok(Err(diags)) => FileOutcome::Rejected(diags),
            // A file with errors (syntax or checker) is left as it is, its diagnostics
            // shown; editors format buffers through `format_text`, which needs only syntax.
            Ok(Ok(text)) => match checked(path, &text).and_then(|()| format_text(path, &text)) {
                Err(diags) => FileOutcome::Rejected(diags),
                Ok(out) if out == text => FileOutcome::Unchanged,
                Ok(out) => match mode {
                    Mode::Check => FileOutcome::Changed,
                    Mode::Write => match write_atomic(path, &out) {
                        Ok(()) => FileOutcome::Changed,
                        Err(message) => FileOutcome::Io(message),
                    },
                },
            },
        };
        report.files.push((path.clone(), outcome));
    }
    report
}

fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    crate::atomic::write(path, text.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests;
