//! Resume checkpoints of one seed: the executor's position (stage, episode counts, metric
//! window, log lengths, an unfinished episode's actions) in `state.json`, and the learner's
//! complete state in `agent/`.
//!
//! A checkpoint is written to `checkpoints/latest.tmp-<pid>/` (with `state.json` last, so
//! its presence marks a complete checkpoint) and rotated in: `latest` becomes `previous`,
//! the new one becomes `latest`. A crash during the rotation leaves `previous` complete,
//! which [`load`] falls back to.

use super::agent::Agent;
use super::error::RunError;
use crate::rundir::{
    self, latest_dir, previous_dir, Fired, AGENT_DIR, PARTIAL_ACTIONS, STATE_JSON,
};
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::{Path, PathBuf};

/// Bumped when `state.json` changes incompatibly.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// Byte lengths of the logs when the checkpoint was taken; resume cuts the logs back to
/// these, so rows written after the checkpoint are produced again, identically.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogLengths {
    pub episodes: u64,
    pub evals: u64,
    pub events: u64,
}

/// Accumulators of an episode interrupted mid-way. Its actions are in
/// `partial_actions.f32`; resume resets the environment with the same seed and replays
/// them, which reproduces the world exactly (the simulator is deterministic), then checks
/// that the replayed return is bit-identical to `episode_return`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartialEpisode {
    pub steps: u32,
    pub episode_return: f64,
    pub updates: u64,
    pub env_s: f64,
    pub act_s: f64,
    pub learn_s: f64,
    pub wall_s: f64,
}

/// What the transition check said about the last logged episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AfterEpisode {
    pub fired: Option<Fired>,
}

/// Where a seed stands between two control steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedState {
    pub format: u32,
    pub seed: u64,
    /// SHA-256 of the run's `plan.json` when this seed started.
    pub plan_sha256: String,
    /// Current stage, 0-based.
    pub stage: usize,
    /// Episodes completed in the current stage.
    pub stage_episodes: u32,
    /// The transition's metric window (oldest first).
    pub recent: Vec<f64>,
    /// Training episodes completed over all stages.
    pub episodes: u64,
    pub env_steps: u64,
    /// Evaluation rounds completed.
    pub evals: u32,
    /// Seconds of running so far (over all sessions of this seed).
    pub elapsed_s: f64,
    /// Consecutive episodes that ended with an environment error.
    pub env_error_streak: u32,
    /// The last episode is logged but its evaluation and transition are still to do
    /// (an evaluation was interrupted).
    pub after_episode: Option<AfterEpisode>,
    pub partial: Option<PartialEpisode>,
    pub finished: bool,
    pub logs: LogLengths,
}

/// Write a checkpoint. `agent` is `None` for a finished seed (its weights are in the stage
/// checkpoints; a learner's replay buffer need not be kept).
pub fn save(
    checkpoints: &Path,
    state: &SeedState,
    agent: Option<&dyn Agent>,
    partial_actions: &[f32],
) -> Result<(), RunError> {
    rundir::create_dir_all(checkpoints)?;
    let tmp = checkpoints.join(format!("latest.tmp-{}", std::process::id()));
    if tmp.exists() {
        fs::remove_dir_all(&tmp).map_err(|e| RunError::io("remove", &tmp, e))?;
    }
    rundir::create_dir_all(&tmp)?;
    if let Some(agent) = agent {
        let agent_dir = tmp.join(AGENT_DIR);
        rundir::create_dir_all(&agent_dir)?;
        agent.save_checkpoint(&agent_dir).map_err(|e| {
            RunError::Agent(format!(
                "saving a checkpoint to {}: {e}",
                agent_dir.display()
            ))
        })?;
    }
    if state.partial.is_some() {
        let bytes: Vec<u8> = partial_actions
            .iter()
            .flat_map(|a| a.to_le_bytes())
            .collect();
        rundir::write_atomic(&tmp.join(PARTIAL_ACTIONS), &bytes)?;
    }
    let json = serde_json::to_vec_pretty(state).map_err(|e| RunError::Plan(e.to_string()))?;
    rundir::write_atomic(&tmp.join(STATE_JSON), &json)?;

    let latest = latest_dir(checkpoints);
    let previous = previous_dir(checkpoints);
    if latest.join(STATE_JSON).exists() {
        if previous.exists() {
            fs::remove_dir_all(&previous).map_err(|e| RunError::io("remove", &previous, e))?;
        }
        fs::rename(&latest, &previous).map_err(|e| RunError::io("rotate", &latest, e))?;
    } else if latest.exists() {
        // An incomplete `latest` (no state.json) is not a checkpoint.
        fs::remove_dir_all(&latest).map_err(|e| RunError::io("remove", &latest, e))?;
    }
    fs::rename(&tmp, &latest).map_err(|e| RunError::io("rename", &tmp, e))?;
    // The renames are durable once the directory is (the files in `tmp` were synced).
    crate::atomic::sync_dir(checkpoints).map_err(|e| RunError::io("sync", checkpoints, e))
}

/// A loaded checkpoint: its state, the directory it came from, and the partial episode's
/// actions.
pub struct Loaded {
    pub state: SeedState,
    pub dir: PathBuf,
    pub partial_actions: Vec<f32>,
    /// Set when `latest` was missing and `previous` was used.
    pub fell_back: bool,
}

fn resume_error(dir: &Path, what: String) -> RunError {
    RunError::Resume {
        dir: dir.to_path_buf(),
        what,
    }
}

/// Read the newest complete checkpoint of a seed and check it.
pub fn load(checkpoints: &Path, seed: u64, act_dim: usize) -> Result<Loaded, RunError> {
    let latest = latest_dir(checkpoints);
    let previous = previous_dir(checkpoints);
    let (dir, fell_back) = if latest.join(STATE_JSON).exists() {
        (latest, false)
    } else if previous.join(STATE_JSON).exists() {
        (previous, true)
    } else {
        return Err(resume_error(
            checkpoints,
            format!(
                "no checkpoint found ({} is missing)",
                latest.join(STATE_JSON).display()
            ),
        ));
    };
    let path = dir.join(STATE_JSON);
    let bytes = fs::read(&path).map_err(|e| RunError::io("read", &path, e))?;
    let state: SeedState = serde_json::from_slice(&bytes)
        .map_err(|e| resume_error(checkpoints, format!("{} is corrupt: {e}", path.display())))?;
    if state.format != CHECKPOINT_FORMAT {
        return Err(resume_error(
            checkpoints,
            format!(
                "{} has checkpoint format {}, this kcacc reads format {CHECKPOINT_FORMAT}",
                path.display(),
                state.format
            ),
        ));
    }
    if state.seed != seed {
        return Err(resume_error(
            checkpoints,
            format!(
                "{} belongs to seed {}, not seed {seed}",
                path.display(),
                state.seed
            ),
        ));
    }
    if !state.finished && !dir.join(AGENT_DIR).is_dir() {
        return Err(resume_error(
            checkpoints,
            format!(
                "{} is missing (the learner's state)",
                dir.join(AGENT_DIR).display()
            ),
        ));
    }
    let mut partial_actions = Vec::new();
    if let Some(p) = &state.partial {
        let ap = dir.join(PARTIAL_ACTIONS);
        let bytes = fs::read(&ap).map_err(|e| RunError::io("read", &ap, e))?;
        if bytes.len() != p.steps as usize * act_dim * 4 {
            return Err(resume_error(
                checkpoints,
                format!(
                    "{} holds {} bytes, expected {} ({} steps of {act_dim} actions)",
                    ap.display(),
                    bytes.len(),
                    p.steps as usize * act_dim * 4,
                    p.steps
                ),
            ));
        }
        partial_actions = bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
    }
    Ok(Loaded {
        state,
        dir,
        partial_actions,
        fell_back,
    })
}
