//! Why the learner refused a call: data for the caller to render, never a panic.

use std::path::PathBuf;

/// Every way a [`super::Sac`] call can fail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RlError {
    /// A configuration value is out of its range (e.g. a batch size of 0).
    #[error("invalid SAC configuration: {what}")]
    InvalidConfig { what: String },
    /// An observation, action or other vector had the wrong length.
    #[error("{what} has {got} entries, the learner expects {expected}")]
    Length {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// An input held a NaN or an infinity.
    #[error("{what} entry {index} is not finite (NaN or infinity)")]
    NonFinite { what: &'static str, index: usize },
    /// A file could not be read or written.
    #[error("{}: {what}", path.display())]
    Io { path: PathBuf, what: String },
    /// A weights or checkpoint file exists but its content is unusable.
    #[error("{}: corrupt or unreadable learner file: {what}", path.display())]
    Corrupt { path: PathBuf, what: String },
    /// A tensor the learner needs is absent from a file.
    #[error("{}: tensor `{name}` is missing", path.display())]
    MissingTensor { path: PathBuf, name: String },
    /// A stored tensor's shape differs from the learner's (another network size).
    #[error("{}: tensor `{name}` has shape {got:?}, the learner expects {expected:?}", path.display())]
    ShapeMismatch {
        path: PathBuf,
        name: String,
        expected: Vec<usize>,
        got: Vec<usize>,
    },
    /// A checkpoint was written for a different learner (dimensions, network sizes, version).
    #[error("{}: checkpoint does not fit this learner: {what}", path.display())]
    Incompatible { path: PathBuf, what: String },
    /// A stage switch asked for something the new configuration cannot hold.
    #[error("cannot switch stage: {what}")]
    Transfer { what: String },
    /// The tensor backend failed (device, allocation, kernel).
    #[error("tensor backend: {0}")]
    Backend(String),
}

impl From<candle_core::Error> for RlError {
    fn from(e: candle_core::Error) -> Self {
        RlError::Backend(e.to_string())
    }
}

pub type Result<T, E = RlError> = std::result::Result<T, E>;
