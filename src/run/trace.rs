//! The episode trace of `kcacc sim --trace`: one JSON object per control step (JSON lines),
//! with everything needed to replay what happened on screen (`kcacc render TRACE`).
//!
//! Schema version [`TRACE_VERSION`] (`trace_version` in every line). Version 1 (kcacc before
//! `kcacc render`) had no version field, no orientations, no goals; it cannot be rendered.
//! The file is written to a temporary name beside its path and renamed into place when the
//! episode is over, so a failed episode leaves no trace file behind.

use super::rollout::StepInfo;
use serde::{Deserialize, Serialize};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The trace schema this kcacc writes and reads.
pub const TRACE_VERSION: u32 = 2;

/// One line of a trace: the state after control step `step`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceRecord {
    pub trace_version: u32,
    /// 1-based control step.
    pub step: u32,
    /// Seconds since reset.
    pub time: f64,
    /// The action the policy chose (its f32 values, written as f64).
    pub action: Vec<f64>,
    pub reward: f64,
    /// This step's scaled, weighted amount per reward component, in the task's order.
    pub contributions: serde_json::Map<String, serde_json::Value>,
    pub success: f64,
    /// Fingertip centres (observation frame, m).
    pub tips: [[f64; 3]; 3],
    /// Joint angles (rad), finger 0 upper/middle/lower, then fingers 1 and 2.
    pub joint_positions: [f64; 9],
    pub block_1: [f64; 3],
    pub block_2: [f64; 3],
    /// The scripted controller's phase ("" for other policies).
    pub phase: String,
    /// Block orientations, quaternions (x, y, z, w).
    pub block_1_orientation: [f64; 4],
    pub block_2_orientation: [f64; 4],
    pub goal_1: [f64; 3],
    pub goal_2: [f64; 3],
    pub goal_1_orientation: [f64; 4],
    pub goal_2_orientation: [f64; 4],
    /// The steps this episode was run for: a trace whose last step is below it was cut off.
    pub episode_steps: u32,
    /// Seconds per control step.
    pub control_dt: f64,
    /// The task's name.
    pub task: String,
    /// The 84-value observation after the step, as the learner sees it (its f32 values,
    /// written as f64; absent from traces of kcacc before the Python bindings: read as empty).
    #[serde(default)]
    pub observation: Vec<f64>,
    /// Contact force of each finger's lower link and tip on each block, `[finger][block]`
    /// (N, world frame, into the block; the mean over the control step's physics steps, as
    /// rewards read it). Absent from older traces: read as zero.
    #[serde(default)]
    pub tip_forces: [[[f64; 3]; 2]; 3],
    /// Contact force block_2 exerts on block_1 (N, world frame, into block_1; the same mean).
    /// Absent from older traces: read as zero.
    #[serde(default)]
    pub block_contact: [f64; 3],
}

impl TraceRecord {
    /// The record of one step of a [`super::rollout::rollout`] planned for `episode_steps`.
    pub fn of_step(info: &StepInfo, episode_steps: u32) -> TraceRecord {
        let env = info.env;
        let o = env.observables();
        TraceRecord {
            trace_version: TRACE_VERSION,
            step: info.step,
            time: o.time,
            action: info.action.iter().map(|a| f64::from(*a)).collect(),
            reward: info.reward,
            contributions: env
                .component_names()
                .iter()
                .zip(env.contributions())
                .map(|(n, c)| (n.clone(), serde_json::json!(c)))
                .collect(),
            success: env.success(),
            tips: o.tips,
            joint_positions: o.joint_positions,
            block_1: o.blocks[0].position,
            block_2: o.blocks[1].position,
            phase: info.phase.map(|p| format!("{p:?}")).unwrap_or_default(),
            block_1_orientation: o.blocks[0].orientation,
            block_2_orientation: o.blocks[1].orientation,
            goal_1: o.goals[0].position,
            goal_2: o.goals[1].position,
            goal_1_orientation: o.goals[0].orientation,
            goal_2_orientation: o.goals[1].orientation,
            episode_steps,
            control_dt: env.control_dt(),
            task: env.task_name().to_string(),
            observation: info.observation.iter().map(|o| f64::from(*o)).collect(),
            tip_forces: o.tip_forces,
            block_contact: o.block_contact,
        }
    }
}

/// Why a trace could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error("cannot {what} {}: {source}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    /// The content is not a trace this kcacc can read (1-based line).
    #[error("{}:{line}: {message}", path.display())]
    Content {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{}: the trace is empty (no control steps)", path.display())]
    Empty { path: PathBuf },
    #[error(
        "{}: the trace is cut off: it ends at step {last} of {planned}",
        path.display()
    )]
    Truncated {
        path: PathBuf,
        last: u32,
        planned: u32,
    },
}

impl TraceError {
    /// Whether the error is about reading or writing a file (exit code 2) rather than its
    /// content (exit code 1).
    pub fn is_io(&self) -> bool {
        matches!(self, TraceError::Io { .. })
    }
}

/// The temporary name a file is written under before it is renamed to `path`.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".tmp-{}", std::process::id()));
    path.with_file_name(name)
}

/// Writes a trace under a temporary name; [`TraceWriter::finish`] renames it into place.
/// Dropped unfinished (an episode failed), it removes the temporary file.
pub struct TraceWriter {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<std::fs::File>>,
}

impl TraceWriter {
    pub fn create(path: &Path) -> Result<TraceWriter, TraceError> {
        let tmp = temp_path(path);
        let file = std::fs::File::create(&tmp).map_err(|source| TraceError::Io {
            what: "create",
            path: path.to_path_buf(),
            source,
        })?;
        Ok(TraceWriter {
            path: path.to_path_buf(),
            tmp,
            out: Some(BufWriter::new(file)),
        })
    }

    fn io(&self, source: std::io::Error) -> TraceError {
        TraceError::Io {
            what: "write",
            path: self.path.clone(),
            source,
        }
    }

    pub fn write(&mut self, record: &TraceRecord) -> Result<(), TraceError> {
        let Some(out) = self.out.as_mut() else {
            return Ok(());
        };
        let written = serde_json::to_writer(&mut *out, record)
            .map_err(std::io::Error::other)
            .and_then(|()| out.write_all(b"\n"));
        written.map_err(|e| self.io(e))
    }

    pub fn finish(mut self) -> Result<(), TraceError> {
        let Some(out) = self.out.take() else {
            return Ok(());
        };
        let done = out
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&self.tmp, &self.path));
        done.map_err(|e| {
            let _ = std::fs::remove_file(&self.tmp);
            self.io(e)
        })
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Read a whole trace: every line a record of this schema version, steps consecutive from 1,
/// the last one the episode's planned last step.
pub fn read_trace(path: &Path) -> Result<Vec<TraceRecord>, TraceError> {
    let text = std::fs::read_to_string(path).map_err(|source| TraceError::Io {
        what: "read",
        path: path.to_path_buf(),
        source,
    })?;
    let content = |line: usize, message: String| TraceError::Content {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut records: Vec<TraceRecord> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let value: serde_json::Value = serde_json::from_str(line).map_err(|e| {
            let cut = !text.ends_with('\n') && n == text.lines().count();
            content(
                n,
                if cut {
                    format!("the last line is cut off ({e}): the trace is incomplete")
                } else {
                    format!("not a JSON object: {e}")
                },
            )
        })?;
        match value.get("trace_version").and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(TRACE_VERSION) => {}
            Some(v) => {
                return Err(content(
                    n,
                    format!(
                        "trace version {v}; this kcacc reads version {TRACE_VERSION} (write \
                         the trace again with its `kcacc sim --trace`)"
                    ),
                ))
            }
            None => {
                return Err(content(
                    n,
                    format!(
                        "no `trace_version`: a trace of an older kcacc (version 1, without \
                         block orientations and goals); this kcacc reads version \
                         {TRACE_VERSION} (write the trace again with `kcacc sim --trace`)"
                    ),
                ))
            }
        }
        let record: TraceRecord = serde_json::from_value(value)
            .map_err(|e| content(n, format!("not a trace record: {e}")))?;
        let expected = records.last().map_or(1, |r| r.step + 1);
        if record.step != expected {
            return Err(content(
                n,
                format!("step {} where step {expected} was expected", record.step),
            ));
        }
        let finite = record
            .joint_positions
            .iter()
            .chain(record.tips.iter().flatten())
            .chain(record.tip_forces.iter().flatten().flatten())
            .chain(&record.block_contact)
            .chain(&record.block_1)
            .chain(&record.block_2)
            .chain(&record.block_1_orientation)
            .chain(&record.block_2_orientation)
            .chain(&record.goal_1)
            .chain(&record.goal_2)
            .chain(&record.goal_1_orientation)
            .chain(&record.goal_2_orientation)
            .chain([&record.time, &record.control_dt])
            .all(|v| v.is_finite());
        if !finite {
            return Err(content(n, "a pose, a force or a time is not finite".into()));
        }
        if let Some(first) = records.first() {
            if (record.episode_steps, record.control_dt, &record.task)
                != (first.episode_steps, first.control_dt, &first.task)
            {
                return Err(content(
                    n,
                    "task, episode_steps or control_dt differ from the first line's: \
                     two traces in one file?"
                        .into(),
                ));
            }
        }
        records.push(record);
    }
    let Some(last) = records.last() else {
        return Err(TraceError::Empty {
            path: path.to_path_buf(),
        });
    };
    if last.step < last.episode_steps {
        return Err(TraceError::Truncated {
            path: path.to_path_buf(),
            last: last.step,
            planned: last.episode_steps,
        });
    }
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(step: u32, of: u32) -> TraceRecord {
        TraceRecord {
            trace_version: TRACE_VERSION,
            step,
            time: 0.012 * f64::from(step),
            action: vec![0.1; 9],
            reward: 0.25,
            contributions: serde_json::Map::new(),
            success: 0.5,
            tips: [[0.0; 3]; 3],
            joint_positions: [0.3; 9],
            block_1: [0.0, 0.0, 0.0325],
            block_2: [0.01, 0.08, 0.0325],
            phase: String::new(),
            block_1_orientation: [0.0, 0.0, 0.0, 1.0],
            block_2_orientation: [0.0, 0.0, 0.0, 1.0],
            goal_1: [-0.06, -0.06, 0.0325],
            goal_2: [-0.06, -0.06, 0.0975],
            goal_1_orientation: [0.0, 0.0, 0.0, 1.0],
            goal_2_orientation: [0.0, 0.0, 0.0, 1.0],
            episode_steps: of,
            control_dt: 0.012,
            task: "stack".into(),
            observation: Vec::new(),
            tip_forces: [[[0.0; 3]; 2]; 3],
            block_contact: [0.0; 3],
        }
    }

    #[test]
    fn a_finished_trace_reads_back_and_an_unfinished_one_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.jsonl");
        let mut w = TraceWriter::create(&path).unwrap();
        for s in 1..=2 {
            w.write(&record(s, 2)).unwrap();
        }
        assert!(!path.exists(), "written under a temporary name");
        w.finish().unwrap();
        assert_eq!(read_trace(&path).unwrap(), vec![record(1, 2), record(2, 2)]);
        let other = dir.path().join("u.jsonl");
        let mut w = TraceWriter::create(&other).unwrap();
        w.write(&record(1, 2)).unwrap();
        drop(w);
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().collect();
        assert_eq!(names.len(), 1, "only t.jsonl: {names:?}");
        // A value JSON cannot hold (NaN is written as `null`; here overflowed to `1e999`
        // instead) is refused with its line, whether a pose or a force (what `force`,
        // `grasped` and `contact` read): serde_json refuses a number that overflows a double.
        let refusal = |bad: &TraceRecord| {
            let line = serde_json::to_string(bad).unwrap().replace("null", "1e999");
            std::fs::write(&other, line + "\n").unwrap();
            read_trace(&other).unwrap_err().to_string()
        };
        let mut bad = record(1, 1);
        bad.block_2[0] = f64::NAN;
        let err = refusal(&bad);
        assert!(err.contains("u.jsonl:1:"), "{err}");
        let mut tip = record(1, 1);
        tip.tip_forces[2][1][2] = f64::NAN;
        let mut blocks = record(1, 1);
        blocks.block_contact[0] = f64::NAN;
        for (field, bad) in [("tip_forces", tip), ("block_contact", blocks)] {
            let err = refusal(&bad);
            assert!(
                err.contains("u.jsonl:1:") && err.contains("out of range"),
                "{field}: {err}"
            );
        }
    }
}
