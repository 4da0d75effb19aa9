//! The front doors: a `.kcac` file to a checked [`Compilation`] or a [`Plan`]; a path of
//! either kind to a plan.

use super::checked::{build_diagnostics, check_and_schedule, CheckedFile};
use super::compilation::{BuildError, Compilation};
use super::ir::Plan;
use super::load::{load_plan, PlanLoadError, PlanLoadErrorKind};
use crate::check::{Diagnostic, SourceFile};
use std::fmt;
use std::path::Path;
use std::sync::Arc;

/// Why a `.kcac` file gave no plan: the diagnostics of checking and scheduling it, or
/// problems found while building the plan, as diagnostics at their source spans where they
/// have one.
#[derive(Debug, Clone)]
pub enum CompileFailure {
    /// The file (or an import) has errors, the schedule's included; every diagnostic found,
    /// warnings included.
    Check {
        diagnostics: Vec<Diagnostic>,
        io: bool,
    },
    /// The program checked but no plan could be built from it.
    Build {
        error: BuildError,
        diagnostics: Vec<Diagnostic>,
    },
}

impl CompileFailure {
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            CompileFailure::Check { diagnostics, .. }
            | CompileFailure::Build { diagnostics, .. } => diagnostics,
        }
    }

    /// The root file could not be read at all (a usage or I/O problem, not a finding).
    pub fn is_io(&self) -> bool {
        matches!(self, CompileFailure::Check { io: true, .. })
    }
}

impl fmt::Display for CompileFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for d in self.diagnostics().iter().filter(|d| d.is_error()) {
            if !first {
                writeln!(f)?;
            }
            first = false;
            write!(f, "{d}")?;
            if let Some(h) = &d.help {
                write!(f, "\n  help: {h}")?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for CompileFailure {}

/// A checked file: its compilation, the source texts (for diagnostics) and any warnings.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub compilation: Compilation,
    pub sources: Vec<Arc<SourceFile>>,
    pub warnings: Vec<Diagnostic>,
}

impl Loaded {
    /// The plan of a curriculum (see [`Compilation::plan`]), with build errors as
    /// diagnostics.
    pub fn plan(&self, curriculum: Option<&str>) -> Result<Plan, CompileFailure> {
        self.compilation.plan(curriculum).map_err(|error| {
            let diagnostics = self.diagnose(&error);
            CompileFailure::Build { error, diagnostics }
        })
    }

    /// Diagnostics for a build error, placed at their source spans.
    pub fn diagnose(&self, e: &BuildError) -> Vec<Diagnostic> {
        build_diagnostics(e, &self.sources)
    }
}

/// Check `path` (with its imports), schedule every curriculum and sweep grid point it holds
/// ([`check_and_schedule`]), and lower it. The path is recorded as given. A file with any
/// error, the schedule's included, gives no compilation: what `kcacc check` reports is what
/// stops `kcacc plan`, and the other way round.
pub fn load_compilation(path: &Path) -> Result<Loaded, CompileFailure> {
    let out = check_and_schedule(&[path.to_path_buf()]);
    let io = !out.io_errors.is_empty();
    match out.files.into_iter().next() {
        Some(CheckedFile {
            compilation: Some(compilation),
            clean: true,
            ..
        }) => Ok(Loaded {
            sources: compilation.program.files.clone(),
            compilation,
            warnings: out.diagnostics,
        }),
        _ => Err(CompileFailure::Check {
            diagnostics: out.diagnostics,
            io,
        }),
    }
}

/// The plan of `curriculum` in a `.kcac` file: by name, or the only one; with no curriculum
/// in the file and `None`, a plan with every task and no stages.
pub fn compile_file(path: &Path, curriculum: Option<&str>) -> Result<Plan, CompileFailure> {
    load_compilation(path)?.plan(curriculum)
}

/// A plan from either a `.kcac` file (compiled) or a plan `.json` (loaded and validated).
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlanSourceError {
    #[error(transparent)]
    Compile(CompileFailure),
    #[error(transparent)]
    Load(PlanLoadError),
}

/// The tasks' presence vectors of a `.kcac` file (with its warnings) or of a plan `.json`
/// (no warnings).
pub fn vectors_from_path(
    path: &Path,
) -> Result<(crate::analysis::similarity::TaskVectors, Vec<Diagnostic>), PlanSourceError> {
    if is_json(path) {
        let plan = plan_from_path(path, None)?;
        return Ok((super::explain::vectors_of_plan(&plan), Vec::new()));
    }
    let loaded = load_compilation(path).map_err(PlanSourceError::Compile)?;
    Ok((loaded.compilation.vectors(), loaded.warnings))
}

fn is_json(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

/// By extension: `.json` is a plan, anything else is `.kcac` source. For a plan,
/// `curriculum` (when given) must be the one it holds.
pub fn plan_from_path(path: &Path, curriculum: Option<&str>) -> Result<Plan, PlanSourceError> {
    if !is_json(path) {
        return compile_file(path, curriculum).map_err(PlanSourceError::Compile);
    }
    let plan = load_plan(path).map_err(PlanSourceError::Load)?;
    if let Some(want) = curriculum {
        if plan.curriculum != want {
            return Err(PlanSourceError::Load(PlanLoadError {
                file: path.to_path_buf(),
                kind: PlanLoadErrorKind::Inconsistent,
                json_path: Some("curriculum".into()),
                line: None,
                column: None,
                message: format!(
                    "this plan is for curriculum `{}`, not `{want}`",
                    plan.curriculum
                ),
            }));
        }
    }
    Ok(plan)
}
