//! The checker: names across a file and its imports, types, the reward-shape rule, params
//! ranges, rule coverage, curricula; diagnostics as data; the checked model ([`model`]).
//!
//! Front doors: [`check_files`] (every diagnostic of every file), [`load_program`] (one
//! file's [`Program`]) and [`check_buffer`] (a buffer whose imports may be other buffers,
//! with the [`names::NameIndex`] the language server navigates by). `kcacc check`, `kcacc plan` and the language server go through
//! `plan::check_and_schedule`, which runs [`check_files`] and then schedules what checked:
//! whether a rule arm gives a stage its length is the schedule's to say, not the checker's.

mod checker;
pub mod codes;
mod curriculum;
pub mod diagnostic;
mod expr;
mod load;
pub mod model;
pub mod names;
mod params;
mod rules;
pub mod show;
mod sweep;
mod task;

pub use diagnostic::{Diagnostic, Label, Severity, SourceFile};
pub use load::{lexical as lexical_path, Overlay, MAX_FILE_BYTES};
pub use model::Program;

use load::{Closure, Session};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The result of checking one root file.
#[derive(Debug)]
pub struct FileCheck {
    pub path: PathBuf,
    /// The checked program, when the file (and its imports) had no errors.
    pub program: Option<Program>,
}

/// The result of [`check_files`].
#[derive(Debug, Default)]
pub struct CheckOutput {
    /// Every diagnostic of every file (imports included), each once, in the order found.
    pub diagnostics: Vec<Diagnostic>,
    /// One entry per input path, in order.
    pub files: Vec<FileCheck>,
    /// Input paths that could not be read (also in `diagnostics`), with a one-line message.
    pub io_errors: Vec<(PathBuf, String)>,
}

impl CheckOutput {
    pub fn error_count(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.is_error()).count()
    }
    pub fn warning_count(&self) -> usize {
        self.diagnostics.iter().filter(|d| !d.is_error()).count()
    }
}

fn check_root(
    session: &mut Session,
    root: usize,
    path: &Path,
) -> (Option<Program>, Vec<Diagnostic>) {
    let closure = session.closure(root);
    check_closure(session, &closure, path)
}

fn check_closure(
    session: &Session,
    closure: &Closure,
    path: &Path,
) -> (Option<Program>, Vec<Diagnostic>) {
    if !closure.complete {
        return (None, Vec::new());
    }
    // Program-local file indices: root first, then imports depth-first.
    let files: Vec<_> = closure
        .files
        .iter()
        .map(|&f| session.files[f].file.clone())
        .collect();
    let local = |f: usize| {
        closure
            .files
            .iter()
            .position(|&x| x == f)
            .expect("in the closure")
    };
    let asts: Vec<(usize, &crate::syntax::ast::File)> = closure
        .decl_order
        .iter()
        .map(|&f| {
            (
                local(f),
                session.files[f].ast.as_ref().expect("complete closure"),
            )
        })
        .collect();
    let checker = checker::Checker::new(files, &asts);
    checker.run(path.to_path_buf(), 0)
}

fn dedup_into(
    out: &mut Vec<Diagnostic>,
    seen: &mut HashSet<(
        Option<PathBuf>,
        Option<crate::syntax::Span>,
        &'static str,
        String,
    )>,
    ds: Vec<Diagnostic>,
) {
    for d in ds {
        if seen.insert(d.dedup_key()) {
            out.push(d);
        }
    }
}

/// Check every file (each with its imports): all diagnostics of all files in one run.
/// Files imported by several inputs are read and parsed once; a diagnostic reached twice
/// is reported once.
pub fn check_files(paths: &[PathBuf]) -> CheckOutput {
    let mut session = Session::default();
    let mut out = CheckOutput::default();
    let mut seen = HashSet::new();
    for path in paths {
        let root = session.load_root(path);
        let before = std::mem::take(&mut session.diagnostics);
        dedup_into(&mut out.diagnostics, &mut seen, before);
        let program = match root {
            Ok(root) => {
                let (program, diags) = check_root(&mut session, root, path);
                let import_diags = std::mem::take(&mut session.diagnostics);
                dedup_into(&mut out.diagnostics, &mut seen, import_diags);
                dedup_into(&mut out.diagnostics, &mut seen, diags);
                program
            }
            Err(message) => {
                out.io_errors.push((path.clone(), message));
                None
            }
        };
        out.files.push(FileCheck {
            path: path.clone(),
            program,
        });
    }
    out
}

/// Check one file: its program, or every error (and warning) found.
pub fn load_program(path: &Path) -> Result<Program, Vec<Diagnostic>> {
    let out = check_files(&[path.to_path_buf()]);
    match out.files.into_iter().next().and_then(|f| f.program) {
        Some(p) => Ok(p),
        None => Err(out.diagnostics),
    }
}

/// Check a root file whose text is given (imports are read from disk, relative to
/// `path`'s directory). Returns the program (if clean) and every diagnostic.
pub fn check_source(path: &Path, text: &str) -> (Option<Program>, Vec<Diagnostic>) {
    let (program, diagnostics, _) = check_text(path, text, &|_| None, false);
    (program, diagnostics)
}

/// What [`check_buffer`] found.
#[derive(Debug)]
pub struct BufferCheck {
    /// The checked program, when the buffer and its imports had no errors.
    pub program: Option<Program>,
    /// Every diagnostic of every file, each once.
    pub diagnostics: Vec<Diagnostic>,
    /// Declarations and uses in the buffer and its imports, errors or not.
    pub names: names::NameIndex,
}

/// Check a root file whose text is given; its imports are read through `overlay` first
/// (the editor's open buffers), then from disk, relative to `path`'s directory.
pub fn check_buffer(path: &Path, text: &str, overlay: Overlay<'_>) -> BufferCheck {
    let (program, diagnostics, names) = check_text(path, text, overlay, true);
    BufferCheck {
        program,
        diagnostics,
        names: names.unwrap_or_default(),
    }
}

/// A root text checked; the name index only when asked for (it costs a pass over every
/// file's tree, which `check_source`'s callers do not read).
fn check_text(
    path: &Path,
    text: &str,
    overlay: Overlay<'_>,
    want_names: bool,
) -> (Option<Program>, Vec<Diagnostic>, Option<names::NameIndex>) {
    let mut session = Session::with_overlay(overlay);
    let root = session.add_text(path, text.to_string());
    let closure = session.closure(root);
    let (program, diags) = check_closure(&session, &closure, path);
    let mut all = std::mem::take(&mut session.diagnostics);
    all.extend(diags);
    let mut seen = HashSet::new();
    let mut diagnostics = Vec::new();
    dedup_into(&mut diagnostics, &mut seen, all);
    let names = want_names.then(|| session.into_names(&closure));
    (program, diagnostics, names)
}
