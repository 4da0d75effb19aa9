//! From a `.kcac` file and a sweep's name to what expansion needs: the checked sweep and the
//! checked program the jobs are built from.

use crate::check::model::{Program, Sweep};
use crate::check::Diagnostic;
use std::fmt;
use std::path::Path;

#[derive(Debug)]
pub enum LoadError {
    /// The file (or an import) has errors; nothing else was looked at.
    Diagnostics(Vec<Diagnostic>),
    /// The file is clean but declares no sweep of that name.
    NoSweep {
        file: String,
        name: String,
        available: Vec<String>,
        suggestion: Option<String>,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Diagnostics(ds) => {
                let errors = ds.iter().filter(|d| d.is_error()).count();
                write!(
                    f,
                    "{errors} error{} in the file",
                    if errors == 1 { "" } else { "s" }
                )
            }
            LoadError::NoSweep {
                file,
                name,
                available,
                suggestion,
            } => {
                write!(f, "{file} declares no sweep `{name}`")?;
                if let Some(s) = suggestion {
                    write!(f, "; did you mean `{s}`?")?;
                }
                if available.is_empty() {
                    write!(f, " (it declares no sweeps)")
                } else {
                    write!(f, " (its sweeps: {})", available.join(", "))
                }
            }
        }
    }
}

impl std::error::Error for LoadError {}

/// Check `path` and find its sweep `name`.
pub fn load_sweep(path: &Path, name: &str) -> Result<(Program, Sweep), LoadError> {
    let program = crate::check::load_program(path).map_err(LoadError::Diagnostics)?;
    let spec = match program.sweep(name) {
        Some(s) => s.clone(),
        None => {
            let available: Vec<String> = program.sweeps.iter().map(|s| s.name.clone()).collect();
            let suggestion = available
                .iter()
                .map(|a| (strsim::jaro_winkler(name, a), a))
                .filter(|(score, _)| *score >= 0.8)
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, a)| a.clone());
            return Err(LoadError::NoSweep {
                file: path.display().to_string(),
                name: name.to_string(),
                available,
                suggestion,
            });
        }
    };
    Ok((program, spec))
}

/// Why a sweep could not be prepared: the file's diagnostics (for the caller to render), no
/// such sweep (a usage problem), or grid points that make no valid curriculum.
#[derive(Debug, thiserror::Error)]
pub enum PrepareError {
    #[error(transparent)]
    Load(LoadError),
    #[error(transparent)]
    Expand(super::ExpandError),
}

impl PrepareError {
    pub fn is_usage_or_io(&self) -> bool {
        matches!(self, PrepareError::Load(LoadError::NoSweep { .. }))
    }
}

/// The front door: check `path`, find its sweep `name` and expand it into jobs. The root
/// file is named in the plans as given (as `kcacc plan` names it).
pub fn prepare(path: &Path, name: &str) -> Result<super::Expansion, PrepareError> {
    let (program, spec) = load_sweep(path, name).map_err(PrepareError::Load)?;
    let compilation =
        crate::plan::Compilation::new(program, &path.to_string_lossy().replace('\\', "/"));
    super::expand(
        &spec,
        &super::FromCompilation {
            compilation: &compilation,
        },
    )
    .map_err(PrepareError::Expand)
}
