//! Why the run directory could not be set up, read back for resuming, or written. Data;
//! `run` turns each into its `RunError` of the same name and words (`From` in `run/error.rs`).

use std::io;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum DirError {
    #[error("cannot {op} {}: {source}", path.display())]
    Io {
        op: &'static str,
        path: PathBuf,
        source: io::Error,
    },

    /// A row or an event that cannot be formed (`run` words it as a plan that is not
    /// runnable, as it always has).
    #[error("{0}")]
    Format(String),

    #[error(
        "{} already holds a different run ({differs}); use another --out, or --force to replace it",
        dir.display()
    )]
    DifferentRun { dir: PathBuf, differs: String },

    #[error(
        "{} already holds a run of this plan; add --resume to continue it or --force to start over",
        dir.display()
    )]
    AlreadyStarted { dir: PathBuf },

    #[error("{} is not empty and holds no kcacc run (no plan.json); use another --out, or --force", dir.display())]
    NotARunDir { dir: PathBuf },

    #[error("cannot resume {}: {what}", dir.display())]
    Resume { dir: PathBuf, what: String },
}

impl DirError {
    pub(crate) fn io(op: &'static str, path: impl Into<PathBuf>, source: io::Error) -> DirError {
        DirError::Io {
            op,
            path: path.into(),
            source,
        }
    }
}
