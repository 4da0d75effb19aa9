//! Running a plan: for each seed, the stages in order (the paper's Table 1), each stage's
//! task environment driving a learner with the stage's parameters, transitions exactly as the
//! plan says, the plan's transfer at each boundary, and everything logged so that a run can
//! be interrupted, resumed and reported.
//!
//! The executor ([`executor`]) talks to the learner through [`Agent`] and to the world
//! through [`TrainingEnv`], so it is tested with small fakes; `backends` adapts the real
//! SAC learner and the TriFinger task environment to those traits.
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
//! The typed contracts of that directory, shared with `report` and `sweep`: [`RunDir`] (every
//! file name and path), [`EpisodeRow`] / [`EvalRow`] (the CSV rows, by header name) and
//! [`Event`] / [`Record`] (the lines of `events.jsonl`).

mod agent;
pub mod backends;
mod checkpoint;
mod error;
mod events;
pub mod executor;
mod files;
mod layout;
mod logs;
mod outcome;
mod params;
mod progress;
pub mod rollout;
pub mod scripted;
mod seeds;
mod signal;
pub mod task_env;
pub mod trace;
mod transition;

pub use agent::{ActMode, Agent, AgentError, AgentFactory, EnvFactory, TrainingEnv, TrainingStats};
pub use error::RunError;
pub use events::{
    complete_text, finished, parse_events, CheckpointKind, EntCoefLog, EnvErrorAt, Event,
    InterruptedAt, LearnerConfig, LogError, Phase, Record, FINISHED_KIND,
};
pub use executor::{run, CheckpointEvery, RunOptions, RunSummary, SeedOutcome, StopAt};
pub use layout::{
    latest_dir, previous_dir, RunDir, AGENT_DIR, CHECKPOINTS_DIR, EPISODES_CSV, EVALS_CSV,
    EVENTS_JSONL, LATEST_CHECKPOINT, PARTIAL_ACTIONS, PLAN_JSON, PREVIOUS_CHECKPOINT, REPORT_DIR,
    SEED_DIR_PREFIX, STAGE_WEIGHTS, STATE_JSON,
};
pub use logs::{
    component_column, episode_columns, episodes_header, eval_columns, evals_header, read_episodes,
    read_evals, Ended, EpisodeLog, EpisodeRow, EvalRow, LogReadError, EPISODE_TIMING_COLUMNS,
};
pub use outcome::Ending;
pub use params::sac_config;
pub use progress::Progress;
pub use seeds::{episode_seed, eval_seed};
pub use signal::StopFlag;
pub use transition::{EpisodeTally, Fired, TransitionTracker};
