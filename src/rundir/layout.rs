//! The run directory: every file name of a run (see `docs/running.md`), the paths built
//! from them, and whether an output directory may take this run. `run` writes through
//! [`RunDir`]; `report`, `sweep` and the CLI read through it.

use super::error::DirError;
use super::events;
use super::files;
use crate::plan::Plan;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

/// The exact plan run (seeds included).
pub const PLAN_JSON: &str = "plan.json";
/// Per seed: one row per training episode.
pub const EPISODES_CSV: &str = "episodes.csv";
/// Per seed: one row per evaluation episode.
pub const EVALS_CSV: &str = "evals.csv";
/// Per seed: what happened, one JSON object per line.
pub const EVENTS_JSONL: &str = "events.jsonl";
/// Per seed: resume checkpoints and stage weights.
pub const CHECKPOINTS_DIR: &str = "checkpoints";
/// The newest resume checkpoint, in `checkpoints/`.
pub const LATEST_CHECKPOINT: &str = "latest";
/// The checkpoint before the newest, in `checkpoints/`.
pub const PREVIOUS_CHECKPOINT: &str = "previous";
/// In a resume checkpoint: the executor's position; its presence marks a complete one.
pub const STATE_JSON: &str = "state.json";
/// In a resume checkpoint: the learner's complete state.
pub const AGENT_DIR: &str = "agent";
/// In a resume checkpoint: the actions of an episode interrupted mid-way.
pub const PARTIAL_ACTIONS: &str = "partial_actions.f32";
/// In a stage's directory under `checkpoints/`: the policy at the end of the stage.
pub const STAGE_WEIGHTS: &str = "weights.safetensors";
/// Written by `kcacc report RUN_DIR`.
pub const REPORT_DIR: &str = "report";
/// A seed's directory is this and the seed: `seed_<s>`.
pub const SEED_DIR_PREFIX: &str = "seed_";

/// A run directory: `plan.json` and one `seed_<s>/` per seed.
#[derive(Debug, Clone)]
pub struct RunDir {
    root: PathBuf,
}

/// The newest checkpoint of a seed's `checkpoints/` directory.
pub fn latest_dir(checkpoints: &Path) -> PathBuf {
    checkpoints.join(LATEST_CHECKPOINT)
}

/// The checkpoint before the newest (kept by the rotation; resume falls back to it when
/// `latest` is missing).
pub fn previous_dir(checkpoints: &Path) -> PathBuf {
    checkpoints.join(PREVIOUS_CHECKPOINT)
}

/// What [`RunDir::prepare`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prepared {
    /// A new run (the directory was absent, empty, or cleared by `--force`).
    Fresh,
    /// The directory holds a run of the same plan, to be continued.
    Resume,
}

impl RunDir {
    pub fn new(root: impl Into<PathBuf>) -> RunDir {
        RunDir { root: root.into() }
    }

    /// `kcacc run INPUT`: a directory is a run directory to continue (its plan.json is the
    /// plan), anything else is a plan or curriculum file. The plan's path, and the run
    /// directory when INPUT is one.
    pub fn of_input(input: &Path) -> Result<(PathBuf, Option<RunDir>), String> {
        if !input.is_dir() {
            return Ok((input.to_path_buf(), None));
        }
        let dir = RunDir::new(input);
        let plan = dir.plan_path();
        if !plan.exists() {
            return Err(format!(
                "{} is a directory without a plan.json (not a kcacc run directory)",
                input.display()
            ));
        }
        Ok((plan, Some(dir)))
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn plan_path(&self) -> PathBuf {
        self.root.join(PLAN_JSON)
    }

    /// `seed_<s>`: the name of a seed's directory.
    pub fn seed_dir_name(seed: u64) -> String {
        format!("{SEED_DIR_PREFIX}{seed}")
    }

    pub fn seed_dir(&self, seed: u64) -> PathBuf {
        self.root.join(Self::seed_dir_name(seed))
    }

    pub fn episodes(&self, seed: u64) -> PathBuf {
        self.seed_dir(seed).join(EPISODES_CSV)
    }

    pub fn evals(&self, seed: u64) -> PathBuf {
        self.seed_dir(seed).join(EVALS_CSV)
    }

    pub fn events(&self, seed: u64) -> PathBuf {
        self.seed_dir(seed).join(EVENTS_JSONL)
    }

    pub fn checkpoints(&self, seed: u64) -> PathBuf {
        self.seed_dir(seed).join(CHECKPOINTS_DIR)
    }

    /// The directory of the weights at the end of stage `stage` (1-based); the file in it
    /// is [`STAGE_WEIGHTS`].
    pub fn stage_weights(&self, seed: u64, stage: usize, task: &str) -> PathBuf {
        self.checkpoints(seed).join(format!("stage_{stage}_{task}"))
    }

    /// Where `kcacc report RUN_DIR` writes by default.
    pub fn report_dir(&self) -> PathBuf {
        self.root.join(REPORT_DIR)
    }

    /// `path` relative to the run directory (as events name files), or as it is.
    pub fn relative(&self, path: &Path) -> PathBuf {
        path.strip_prefix(&self.root).unwrap_or(path).to_path_buf()
    }

    /// Whether the directory holds a run (its `plan.json` is a file).
    pub fn is_run(&self) -> bool {
        self.plan_path().is_file()
    }

    /// Whether the seed has finished: the directory holds a run and the seed's complete
    /// events end finished (see [`events::finished`]). Unreadable events: not finished.
    pub fn seed_finished(&self, seed: u64) -> bool {
        let path = self.events(seed);
        self.is_run()
            && events::complete_text(&path)
                .ok()
                .and_then(|text| events::parse_events(&text, &path).ok())
                .is_some_and(|records| events::finished(&records).is_some())
    }

    /// Check that this directory may hold `plan`, and set it up.
    ///
    /// - absent or empty: a fresh run (`plan.json` written);
    /// - holds the same plan (`source` aside: the same curriculum compiled from another
    ///   working directory is the same run): continued with `resume`, refused without
    ///   (unless `force`);
    /// - holds a different plan, or unrelated files: refused unless `force`, which removes
    ///   the previous run's files (`plan.json`, `seed_*/`, `report/`) and nothing else.
    pub fn prepare(&self, plan: &Plan, resume: bool, force: bool) -> Result<Prepared, DirError> {
        let root = &self.root;
        if root.exists() && !root.is_dir() {
            return Err(DirError::io(
                "use as the output directory",
                root,
                std::io::Error::other("it is not a directory"),
            ));
        }
        let entries: Vec<PathBuf> = match fs::read_dir(root) {
            Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
            Err(_) => Vec::new(),
        };
        if !entries.is_empty() {
            let existing = self.plan_path();
            let verdict: Result<(), DirError> = if existing.exists() {
                match fs::read(&existing)
                    .map_err(|e| e.to_string())
                    .and_then(|b| serde_json::from_slice::<Value>(&b).map_err(|e| e.to_string()))
                {
                    Ok(old) => match plan_difference(&old, plan) {
                        None if resume && !force => return Ok(Prepared::Resume),
                        None => Err(DirError::AlreadyStarted { dir: root.clone() }),
                        Some(differs) => Err(DirError::DifferentRun {
                            dir: root.clone(),
                            differs,
                        }),
                    },
                    Err(e) => Err(DirError::DifferentRun {
                        dir: root.clone(),
                        differs: format!("its plan.json cannot be read: {e}"),
                    }),
                }
            } else {
                Err(DirError::NotARunDir { dir: root.clone() })
            };
            match verdict {
                Err(e) if !force => return Err(e),
                _ => self.clear(&entries)?,
            }
        }
        files::create_dir_all(root)?;
        let json = crate::plan::plan_to_json(plan);
        files::write_atomic(&self.plan_path(), json.as_bytes())?;
        Ok(Prepared::Fresh)
    }

    fn clear(&self, entries: &[PathBuf]) -> Result<(), DirError> {
        for p in entries {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let ours = name == PLAN_JSON || name == REPORT_DIR || name.starts_with(SEED_DIR_PREFIX);
            if !ours {
                continue;
            }
            let r = if p.is_dir() {
                fs::remove_dir_all(p)
            } else {
                fs::remove_file(p)
            };
            r.map_err(|e| DirError::io("remove", p, e))?;
        }
        Ok(())
    }
}

/// `None` when two plans describe the same run; else which parts differ, for people.
///
/// Compared as JSON values (numbers by value), leaving out `source`: the same curriculum
/// compiled from another working directory, or after editing a comment, is the same run.
fn plan_difference(old: &Value, new: &Plan) -> Option<String> {
    let new = match serde_json::to_value(new) {
        Ok(v) => v,
        Err(e) => return Some(format!("this plan cannot be serialised: {e}")),
    };
    let (Value::Object(a), Value::Object(b)) = (old, &new) else {
        return Some("its plan.json is not a JSON object".into());
    };
    if a.get("curriculum") != b.get("curriculum") {
        return Some(format!(
            "curriculum {} there, {} here",
            a.get("curriculum").unwrap_or(&Value::Null),
            b.get("curriculum").unwrap_or(&Value::Null)
        ));
    }
    let differing: Vec<&str> = a
        .iter()
        .filter(|(k, v)| k.as_str() != "source" && b.get(k.as_str()) != Some(v))
        .map(|(k, _)| k.as_str())
        .chain(
            b.keys()
                .filter(|k| !a.contains_key(k.as_str()))
                .map(|k| k.as_str()),
        )
        .collect();
    match differing.as_slice() {
        [] => None,
        ["seeds"] => Some(format!(
            "seeds {} there, {} here",
            a.get("seeds").unwrap_or(&Value::Null),
            b.get("seeds").unwrap_or(&Value::Null)
        )),
        _ => Some(format!("the plans differ in: {}", differing.join(", "))),
    }
}
