//! From a `.kcac` file and a sweep's name to what expansion needs: the checked sweep as a
//! [`SweepSpec`] and the checked compilation the jobs are built from.

use super::spec::{Axis, AxisKind, StageRef, SweepSpec};
use crate::analysis::At;
use crate::check::model::{Loc, Program, Sweep, SweepAxisKind};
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

fn at(loc: Loc) -> At {
    At {
        file: loc.file,
        line: loc.line,
        span: (loc.span.start, loc.span.end),
    }
}

/// The checked sweep as expansion's plain data.
pub fn spec_of(sweep: &Sweep) -> SweepSpec {
    SweepSpec {
        name: sweep.name.clone(),
        doc: sweep.doc.clone(),
        at: at(sweep.loc),
        curriculum: sweep.curriculum.clone(),
        axes: sweep
            .axes
            .iter()
            .map(|a| Axis {
                at: at(a.loc),
                kind: match &a.kind {
                    SweepAxisKind::StageEpisodes {
                        stage,
                        task,
                        values,
                    } => AxisKind::StageEpisodes {
                        stage: StageRef {
                            index: *stage,
                            task: task.clone(),
                        },
                        values: values.clone(),
                    },
                    SweepAxisKind::StageParams {
                        stage,
                        task,
                        values,
                    } => AxisKind::StageParams {
                        stage: StageRef {
                            index: *stage,
                            task: task.clone(),
                        },
                        values: values.clone(),
                    },
                    SweepAxisKind::Rules { values } => AxisKind::Rules {
                        values: values.clone(),
                    },
                },
            })
            .collect(),
        seeds: sweep.seeds.as_ref().map(|s| s.values.clone()),
    }
}

/// Check `path` and find its sweep `name`.
pub fn load_sweep(path: &Path, name: &str) -> Result<(Program, SweepSpec), LoadError> {
    let program = crate::check::load_program(path).map_err(LoadError::Diagnostics)?;
    let spec = match program.sweep(name) {
        Some(s) => spec_of(s),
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
