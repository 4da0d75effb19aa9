//! Running a plan: for each seed, the stages in order (the paper's Table 1), each stage's
//! task environment driving a learner with the stage's parameters, transitions exactly as the
//! plan says, the plan's transfer at each boundary, and everything logged so that a run can
//! be interrupted, resumed and reported.
//!
//! The executor ([`executor`]) talks to the learner through [`Agent`] and to the world
//! through [`TrainingEnv`], so it is tested with small fakes; `backends` adapts the real
//! SAC learner and the TriFinger task environment to those traits.
//!
//! The run directory it writes, and every reader reads, is [`crate::rundir`]'s contract;
//! its types are re-exported here (`run::RunDir`, `run::EpisodeRow`, `run::Event`, ...).

mod agent;
pub mod backends;
mod checkpoint;
mod error;
pub mod executor;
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

pub use crate::rundir::{
    complete_text, component_column, episode_columns, episodes_header, eval_columns, evals_header,
    finished, latest_dir, parse_events, previous_dir, read_episodes, read_evals, CheckpointKind,
    Ended, EntCoefLog, EnvErrorAt, EpisodeLog, EpisodeRow, EvalRow, Event, Fired, InterruptedAt,
    LearnerConfig, LogError, LogReadError, LoggedParams, Phase, Record, RunDir, AGENT_DIR,
    CHECKPOINTS_DIR, EPISODES_CSV, EPISODE_TIMING_COLUMNS, EVALS_CSV, EVENTS_JSONL, FINISHED_KIND,
    LATEST_CHECKPOINT, PARTIAL_ACTIONS, PLAN_JSON, PREVIOUS_CHECKPOINT, REPORT_DIR,
    SEED_DIR_PREFIX, STAGE_WEIGHTS, STATE_JSON,
};
pub use agent::{ActMode, Agent, AgentError, AgentFactory, EnvFactory, TrainingEnv, TrainingStats};
pub use error::RunError;
pub use executor::{run, CheckpointEvery, RunOptions, RunSummary, SeedOutcome, StopAt};
pub use outcome::Ending;
pub use params::sac_config;
pub use progress::Progress;
pub use seeds::{episode_seed, eval_seed};
pub use signal::StopFlag;
pub use transition::{EpisodeTally, TransitionTracker};
