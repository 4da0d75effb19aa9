//! The run directory's contract, one typed definition each for the writer (`run`, the
//! executor) and the readers (`report`, `sweep`, `fit`, `render`, the CLI): no reader
//! needs the executor to read a run.
//!
//! Layout of a run directory (see `docs/running.md`):
//!
//! ```text
//! RUN_DIR/plan.json                     the exact plan run (seeds included)
//! RUN_DIR/seed_<s>/episodes.csv         one row per training episode
//! RUN_DIR/seed_<s>/evals.csv            one row per deterministic evaluation episode
//! RUN_DIR/seed_<s>/events.jsonl         stage starts, transitions, checkpoints, errors
//! RUN_DIR/seed_<s>/checkpoints/latest/  everything needed to resume
//! RUN_DIR/seed_<s>/checkpoints/stage_<k>_<task>/weights.safetensors  weights at stage end
//! ```
//!
//! [`RunDir`] names every file and path (`layout.rs`); [`EpisodeRow`] / [`EvalRow`] are the
//! CSV rows, by header name (`logs.rs`); [`Event`] / [`Record`] are the lines of
//! `events.jsonl` (`events.rs`), with [`Fired`], the condition that ended a stage, and
//! [`LoggedParams`], a stage's parameters as a stage start logs them; `files.rs` is
//! the crash-safe writing the logs and checkpoints go through. `run` re-exports all of it
//! (`kcac::run::RunDir` is this `RunDir`).

mod error;
mod events;
mod files;
mod layout;
mod logs;

pub use error::DirError;
pub use events::{
    complete_text, finished, parse_events, CheckpointKind, EntCoefLog, EnvErrorAt, Event, Fired,
    InterruptedAt, LearnerConfig, LogError, LoggedParams, Phase, Record, FINISHED_KIND,
};
pub use layout::{
    latest_dir, previous_dir, Prepared, RunDir, AGENT_DIR, CHECKPOINTS_DIR, EPISODES_CSV,
    EVALS_CSV, EVENTS_JSONL, LATEST_CHECKPOINT, PARTIAL_ACTIONS, PLAN_JSON, PREVIOUS_CHECKPOINT,
    REPORT_DIR, SEED_DIR_PREFIX, STAGE_WEIGHTS, STATE_JSON,
};
pub use logs::{
    component_column, episode_columns, episodes_header, eval_columns, evals_header, read_episodes,
    read_evals, Ended, EpisodeLog, EpisodeRow, EvalRow, LogReadError, EPISODE_TIMING_COLUMNS,
};

// The writer's side, for `run` alone.
pub(crate) use events::Events;
pub(crate) use files::{create_dir_all, sha256_hex, write_atomic, AppendLog};
pub(crate) use logs::{has_scripted_starts, plan_episodes_header};
