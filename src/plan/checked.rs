//! The front door of `kcacc check`, `kcacc plan` and the language server: check a file, then
//! schedule (M) every curriculum it holds and every grid point of every sweep, each failure
//! a typed diagnostic at its span. So a file that checks clean plans every one of its
//! curricula, and what `kcacc plan` refuses `kcacc check` reports
//! (`tests/check_plans.rs` holds that over the shipped curricula and the hostile inputs).
//!
//! The schedule's failure kinds ([`ScheduleErrorKind`]) have a code each ([`schedule_code`]):
//! the two only the schedule can find (`kcac::schedule::no_length`, `kcac::schedule::no_cap`:
//! the arm that fires gives no `after N episodes`) and, for the kinds the checker reports
//! first, the checker's own code for the same failure.

use super::compilation::{BuildError, Compilation};
use super::grid::{apply, settings_text};
use crate::analysis::{ScheduleError, ScheduleErrorKind};
use crate::check::model::Loc;
use crate::check::{self, Diagnostic, SourceFile};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What [`check_and_schedule`] found.
#[derive(Debug, Default)]
pub struct Checked {
    /// Every diagnostic of every file (imports included), each once: the checker's in the
    /// order found, then the schedule's, file by file.
    pub diagnostics: Vec<Diagnostic>,
    /// One entry per input path, in order.
    pub files: Vec<CheckedFile>,
    /// Input paths that could not be read (also in `diagnostics`), with a one-line message.
    pub io_errors: Vec<(PathBuf, String)>,
}

impl Checked {
    pub fn error_count(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.is_error()).count()
    }
    pub fn warning_count(&self) -> usize {
        self.diagnostics.iter().filter(|d| !d.is_error()).count()
    }
}

/// One input of [`check_and_schedule`].
#[derive(Debug)]
pub struct CheckedFile {
    pub path: PathBuf,
    /// The compilation, when the checker found no errors (the root named as given).
    pub compilation: Option<Compilation>,
    /// No errors at all: it checked, and every curriculum and grid point scheduled.
    pub clean: bool,
}

/// The root file's name as plans record it: as given, with `/` separators.
fn shown(path: &Path) -> String {
    path.to_string_lossy().replace('\\', "/")
}

/// Check every file (with its imports, as `check::check_files`), then schedule what each
/// that checked declares ([`schedule_diagnostics`]).
pub fn check_and_schedule(paths: &[PathBuf]) -> Checked {
    let out = check::check_files(paths);
    let mut seen: HashSet<_> = out.diagnostics.iter().map(Diagnostic::dedup_key).collect();
    let mut diagnostics = out.diagnostics;
    let files = out
        .files
        .into_iter()
        .map(|f| {
            let compilation = f.program.map(|p| Compilation::new(p, &shown(&f.path)));
            let clean = match &compilation {
                None => false,
                Some(c) => {
                    let found = schedule_diagnostics(c);
                    let clean = !found.iter().any(Diagnostic::is_error);
                    diagnostics.extend(found.into_iter().filter(|d| seen.insert(d.dedup_key())));
                    clean
                }
            };
            CheckedFile {
                path: f.path,
                compilation,
                clean,
            }
        })
        .collect();
    Checked {
        diagnostics,
        files,
        io_errors: out.io_errors,
    }
}

/// [`check_and_schedule`] for a root file whose text is given (an editor's buffer; imports
/// are read through `overlay`, the other open buffers, then from disk): the compilation
/// when the checker found no errors, every diagnostic, and the name index.
pub fn check_and_schedule_source(
    path: &Path,
    text: &str,
    overlay: check::Overlay<'_>,
) -> SourceChecked {
    let b = check::check_buffer(path, text, overlay);
    let mut diagnostics = b.diagnostics;
    let compilation = b.program.map(|p| Compilation::new(p, &shown(path)));
    if let Some(c) = &compilation {
        let mut seen: HashSet<_> = diagnostics.iter().map(Diagnostic::dedup_key).collect();
        let found = schedule_diagnostics(c);
        diagnostics.extend(found.into_iter().filter(|d| seen.insert(d.dedup_key())));
    }
    SourceChecked {
        compilation,
        diagnostics,
        names: b.names,
    }
}

/// What [`check_and_schedule_source`] found in a buffer.
#[derive(Debug)]
pub struct SourceChecked {
    /// When the checker found no errors (some curricula may still fail to schedule: their
    /// failures are among the diagnostics).
    pub compilation: Option<Compilation>,
    /// The checker's and the schedule's diagnostics, each once.
    pub diagnostics: Vec<Diagnostic>,
    /// Declarations and uses, from the same files the checker read.
    pub names: check::names::NameIndex,
}

/// The code of each kind of schedule failure.
pub fn schedule_code(kind: ScheduleErrorKind) -> &'static str {
    use ScheduleErrorKind as K;
    match kind {
        K::NoLength => "kcac::schedule::no_length",
        K::NoCap => "kcac::schedule::no_cap",
        // Reported by the checker first; the same failure, the same code.
        K::UnknownRules | K::UnknownTask | K::UnknownParams => "kcac::name::unknown",
        K::NoStages => "kcac::curriculum::no_stages",
        K::NoArm => "kcac::rules::gap",
        K::NoRules => "kcac::curriculum::length",
        K::LastLength => "kcac::curriculum::last_length",
    }
}

/// A diagnostic at `at` in its source file, when the span is known (hand-built models have
/// none: the diagnostic then names no file).
fn placed(d: Diagnostic, sources: &[Arc<SourceFile>], at: Loc, label: &str) -> Diagnostic {
    match sources.get(at.file) {
        Some(f) if at.span.end > at.span.start => d.at(f, trimmed(f, at).span, label),
        _ => d,
    }
}

/// A span without the blanks it ends in: a model's span can reach over the whitespace
/// before an optional part that is not there (`until ... over 20 episodes` without
/// `, at most N`), and a label should end where the text does.
fn trimmed(f: &SourceFile, mut at: Loc) -> Loc {
    let kept = f.slice(at.span).trim_end().len();
    if kept > 0 {
        at.span.end = at.span.start + kept;
    }
    at
}

/// One schedule failure as a diagnostic: its code, at its span with its label, the arm that
/// fired as a second label (when in the same file), and the help.
pub fn schedule_diagnostic(e: &ScheduleError, sources: &[Arc<SourceFile>]) -> Diagnostic {
    let mut d = placed(
        Diagnostic::error(schedule_code(e.kind), e.message.clone()),
        sources,
        e.loc,
        &e.label,
    );
    if let Some((at, label)) = &e.related {
        if let Some(f) = d.file.clone() {
            if at.file == e.loc.file && at.span.end > at.span.start {
                d = d.with_label(trimmed(&f, *at).span, label.clone());
            }
        }
    }
    if let Some(h) = &e.help {
        d = d.with_help(h.clone());
    }
    d
}

/// A build error of a checked compilation as diagnostics, at their source spans.
pub(super) fn build_diagnostics(e: &BuildError, sources: &[Arc<SourceFile>]) -> Vec<Diagnostic> {
    match e {
        BuildError::Schedule { errors, .. } => errors
            .iter()
            .map(|s| schedule_diagnostic(s, sources))
            .collect(),
        BuildError::Episode { task, loc, message } => {
            let d = Diagnostic::error("kcac::plan::episode", format!("task `{task}`: {message}"));
            vec![placed(d, sources, *loc, "this task")]
        }
        BuildError::UnknownCurriculum { name, available } => {
            let mut d = Diagnostic::error(
                "kcac::plan::unknown_curriculum",
                format!("no curriculum `{name}`"),
            );
            d.file = sources.first().cloned();
            vec![d.with_help(if available.is_empty() {
                "the file declares no curricula".to_string()
            } else {
                format!("the file declares: {}", available.join(", "))
            })]
        }
        BuildError::AmbiguousCurriculum { available } => {
            let mut d = Diagnostic::error(
                "kcac::plan::which_curriculum",
                format!(
                    "the file declares {} curricula; pick one with --curriculum NAME",
                    available.len()
                ),
            );
            d.file = sources.first().cloned();
            vec![d.with_help(format!("the file declares: {}", available.join(", ")))]
        }
    }
}

/// How many grid points a diagnostic names before it counts the rest.
const POINTS_SHOWN: usize = 3;

/// Schedule every curriculum of a checked compilation and every grid point of its sweeps:
/// every failure, as diagnostics. A sweep whose base curriculum fails is not expanded (the
/// failure is the curriculum's, reported once); a failure that several grid points share is
/// one diagnostic naming them.
pub fn schedule_diagnostics(c: &Compilation) -> Vec<Diagnostic> {
    let sources = &c.program.files;
    let mut out = Vec::new();
    // Every plan needs every task's episode length (the checker bounds them; this is the
    // planner's own word on it).
    let mut steps = Vec::with_capacity(c.program.tasks.len());
    for t in &c.program.tasks {
        match c.episode_steps(t) {
            Ok(s) => steps.push(s),
            Err(e) => out.extend(build_diagnostics(&e, sources)),
        }
    }
    if !out.is_empty() {
        return out;
    }
    let vectors = c.vectors();
    let mut failed = HashSet::new();
    for cur in &c.program.curricula {
        if let Err(e) = c.schedule_with(cur, &vectors, &steps) {
            failed.insert(cur.name.as_str());
            out.extend(build_diagnostics(&e, sources));
        }
    }
    for sweep in &c.program.sweeps {
        if failed.contains(sweep.curriculum.as_str()) {
            continue;
        }
        let Some(base) = c
            .program
            .curricula
            .iter()
            .find(|x| x.name == sweep.curriculum)
        else {
            continue; // the checker reports an unknown base curriculum
        };
        // Each distinct failure with the grid points that give it, in grid order.
        let mut found: Vec<(ScheduleError, Vec<String>)> = Vec::new();
        for point in sweep.points() {
            let mut cur = base.clone();
            let settings = settings_text(&sweep.settings(&point));
            if let Err(errors) = apply(sweep, &point, &mut cur) {
                // The checker locates every axis in its base curriculum; a hand-built sweep
                // may not.
                for message in errors {
                    let d = Diagnostic::error(
                        "kcac::sweep::unknown_stage",
                        format!("sweep `{}` at {settings}: {message}", sweep.name),
                    );
                    out.push(placed(d, sources, sweep.loc, "this sweep"));
                }
                continue;
            }
            match c.schedule_with(&cur, &vectors, &steps) {
                Ok(_) => {}
                Err(BuildError::Schedule { errors, .. }) => {
                    for e in errors {
                        match found.iter_mut().find(|(f, _)| *f == e) {
                            Some((_, points)) => points.push(settings.clone()),
                            None => found.push((e, vec![settings.clone()])),
                        }
                    }
                }
                Err(other) => out.extend(build_diagnostics(&other, sources)),
            }
        }
        for (e, points) in found {
            out.push(grid_diagnostic(sweep, &e, &points, sources));
        }
    }
    out
}

/// A schedule failure of some of a sweep's grid points: the schedule's diagnostic, its
/// message saying which sweep and grid points, and the sweep's name as a second label when
/// it is in the same file.
fn grid_diagnostic(
    sweep: &crate::check::model::Sweep,
    e: &ScheduleError,
    points: &[String],
    sources: &[Arc<SourceFile>],
) -> Diagnostic {
    let mut d = schedule_diagnostic(e, sources);
    let mut named: Vec<String> = points
        .iter()
        .take(POINTS_SHOWN)
        .map(|p| {
            if p.is_empty() {
                "of the base curriculum".to_string()
            } else {
                format!("`{p}`")
            }
        })
        .collect();
    if points.len() > POINTS_SHOWN {
        named.push(format!("{} more", points.len() - POINTS_SHOWN));
    }
    let which = if points.len() == 1 {
        format!("grid point {}", named[0])
    } else {
        format!("grid points {}", named.join(", "))
    };
    d.message = format!("sweep `{}`, {which}: {}", sweep.name, d.message);
    let at = sweep.loc;
    let same_file = d
        .file
        .as_ref()
        .is_some_and(|f| sources.get(at.file).is_some_and(|s| Arc::ptr_eq(s, f)));
    if let (true, Some(f)) = (same_file && at.span.end > at.span.start, d.file.clone()) {
        d = d.with_label(trimmed(&f, at).span, "in this sweep's grid");
    } else if d.file.is_none() {
        d = placed(d, sources, at, "in this sweep's grid");
    }
    d
}
