//! Why a run could not start or go on. Data; the CLI renders it.

use crate::env::EnvError;
use crate::rundir::DirError;
use std::io;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cannot {op} {}: {source}", path.display())]
    Io {
        op: &'static str,
        path: PathBuf,
        source: io::Error,
    },

    #[error("the plan is not runnable: {0}")]
    Plan(String),

    #[error("stage {stage} (task `{task}`): the environment cannot be set up: {source}")]
    EnvSetup {
        stage: usize,
        task: String,
        source: EnvError,
    },

    #[error("stage {stage} (task `{task}`), episode {episode}: {source}")]
    Env {
        stage: usize,
        task: String,
        episode: u32,
        source: EnvError,
    },

    #[error("learner: {0}")]
    Agent(String),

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

    #[error("device `{0}`: {1}")]
    Device(String, String),
}

impl RunError {
    /// A problem with the command or the machine (exit 2), not with the plan (exit 1).
    pub fn is_usage_or_io(&self) -> bool {
        !matches!(self, RunError::EnvSetup { .. } | RunError::Plan(_))
    }

    pub(crate) fn io(op: &'static str, path: impl Into<PathBuf>, source: io::Error) -> RunError {
        RunError::Io {
            op,
            path: path.into(),
            source,
        }
    }
}

impl From<crate::plan::NotRunnable> for RunError {
    fn from(e: crate::plan::NotRunnable) -> RunError {
        RunError::Plan(e.to_string())
    }
}

/// The run directory's refusals and failures, each as the variant of the same name and words
/// (rows and events that cannot be formed, as they always were, as a plan not runnable).
impl From<DirError> for RunError {
    fn from(e: DirError) -> RunError {
        match e {
            DirError::Io { op, path, source } => RunError::Io { op, path, source },
            DirError::Format(message) => RunError::Plan(message),
            DirError::DifferentRun { dir, differs } => RunError::DifferentRun { dir, differs },
            DirError::AlreadyStarted { dir } => RunError::AlreadyStarted { dir },
            DirError::NotARunDir { dir } => RunError::NotARunDir { dir },
            DirError::Resume { dir, what } => RunError::Resume { dir, what },
        }
    }
}
