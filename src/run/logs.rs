//! The per-seed logs: `episodes.csv`, `evals.csv` (csv crate) and `events.jsonl`.
//!
//! Columns are documented in `docs/running.md`; `report` reads them by name. Every record is
//! formed in memory and appended with one write (see [`AppendLog`]).

use super::error::RunError;
use super::files::AppendLog;
use serde_json::{json, Map, Value};
use std::time::{SystemTime, UNIX_EPOCH};

/// Columns of `episodes.csv` before the per-component ones.
pub const EPISODE_COLUMNS: [&str; 10] = [
    "seed",
    "stage",
    "task",
    "stage_episode",
    "episode",
    "env_steps",
    "steps",
    "return",
    "success",
    "ended",
];
/// Columns after the per-component ones; the last five are timings (excluded when comparing
/// two runs for equality).
pub const EPISODE_TAIL: [&str; 9] = [
    "updates",
    "critic_loss",
    "actor_loss",
    "alpha",
    "env_s",
    "act_s",
    "learn_s",
    "wall_s",
    "elapsed_s",
];
pub const EPISODE_TIMING_COLUMNS: [&str; 5] = ["env_s", "act_s", "learn_s", "wall_s", "elapsed_s"];

pub const EVAL_COLUMNS: [&str; 12] = [
    "seed",
    "stage",
    "task",
    "stage_episode",
    "episode",
    "env_steps",
    "eval",
    "eval_episode",
    "steps",
    "return",
    "success",
    "wall_s",
];

/// The per-component column of `name` (its episode sum of weighted, scaled reward).
pub fn component_column(name: &str) -> String {
    format!("r_{name}")
}

fn csv_line(fields: &[String]) -> Result<Vec<u8>, RunError> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(fields)
        .map_err(|e| RunError::Plan(format!("csv: {e}")))?;
    w.into_inner()
        .map_err(|e| RunError::Plan(format!("csv: {}", e.error())))
}

pub fn episodes_header(basis: &[String]) -> Result<Vec<u8>, RunError> {
    let mut cols: Vec<String> = EPISODE_COLUMNS.iter().map(|s| s.to_string()).collect();
    cols.extend(basis.iter().map(|n| component_column(n)));
    cols.extend(EPISODE_TAIL.iter().map(|s| s.to_string()));
    csv_line(&cols)
}

pub fn evals_header() -> Result<Vec<u8>, RunError> {
    csv_line(
        &EVAL_COLUMNS
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>(),
    )
}

/// A number as a CSV field: shortest round-trip text; empty for "not available" (NaN).
pub fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x}")
    }
}

/// Seconds with millisecond resolution (timings need no more, and stay short).
fn secs(x: f64) -> String {
    format!("{x:.3}")
}

/// One training episode's row.
pub struct EpisodeRow<'a> {
    pub seed: u64,
    /// 1-based.
    pub stage: usize,
    pub task: &'a str,
    pub stage_episode: u32,
    pub episode: u64,
    pub env_steps: u64,
    pub steps: u32,
    pub episode_return: f64,
    pub success: f64,
    pub ended: &'a str,
    /// Episode sums, in basis order.
    pub components: &'a [f64],
    pub updates: u64,
    pub critic_loss: f64,
    pub actor_loss: f64,
    pub alpha: f64,
    pub env_s: f64,
    pub act_s: f64,
    pub learn_s: f64,
    pub wall_s: f64,
    pub elapsed_s: f64,
}

impl EpisodeRow<'_> {
    pub fn record(&self) -> Result<Vec<u8>, RunError> {
        let mut f = vec![
            self.seed.to_string(),
            self.stage.to_string(),
            self.task.to_string(),
            self.stage_episode.to_string(),
            self.episode.to_string(),
            self.env_steps.to_string(),
            self.steps.to_string(),
            num(self.episode_return),
            num(self.success),
            self.ended.to_string(),
        ];
        f.extend(self.components.iter().map(|&c| num(c)));
        f.extend([
            self.updates.to_string(),
            num(self.critic_loss),
            num(self.actor_loss),
            num(self.alpha),
            secs(self.env_s),
            secs(self.act_s),
            secs(self.learn_s),
            secs(self.wall_s),
            secs(self.elapsed_s),
        ]);
        csv_line(&f)
    }
}

/// One evaluation episode's row.
pub struct EvalRow<'a> {
    pub seed: u64,
    pub stage: usize,
    pub task: &'a str,
    pub stage_episode: u32,
    pub episode: u64,
    pub env_steps: u64,
    /// Which evaluation round (1-based).
    pub eval: u32,
    pub eval_episode: u32,
    pub steps: u32,
    pub episode_return: f64,
    pub success: f64,
    pub wall_s: f64,
}

impl EvalRow<'_> {
    pub fn record(&self) -> Result<Vec<u8>, RunError> {
        csv_line(&[
            self.seed.to_string(),
            self.stage.to_string(),
            self.task.to_string(),
            self.stage_episode.to_string(),
            self.episode.to_string(),
            self.env_steps.to_string(),
            self.eval.to_string(),
            self.eval_episode.to_string(),
            self.steps.to_string(),
            num(self.episode_return),
            num(self.success),
            secs(self.wall_s),
        ])
    }
}

/// `events.jsonl`: one JSON object per line, `{"event": kind, "seed", "time", "elapsed_s", ...}`.
pub struct Events {
    pub log: AppendLog,
    seed: u64,
}

impl Events {
    pub fn new(log: AppendLog, seed: u64) -> Events {
        Events { log, seed }
    }

    /// Append one event; `fields` must be a JSON object.
    pub fn emit(&mut self, kind: &str, elapsed_s: f64, fields: Value) -> Result<(), RunError> {
        let mut obj = Map::new();
        obj.insert("event".into(), json!(kind));
        obj.insert("seed".into(), json!(self.seed));
        let time = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0);
        obj.insert("time".into(), json!((time * 1000.0).round() / 1000.0));
        obj.insert(
            "elapsed_s".into(),
            json!((elapsed_s * 1000.0).round() / 1000.0),
        );
        if let Value::Object(extra) = fields {
            obj.extend(extra);
        }
        let mut line =
            serde_json::to_vec(&Value::Object(obj)).map_err(|e| RunError::Plan(e.to_string()))?;
        line.push(b'\n');
        self.log.append(&line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_quote_what_needs_it_and_keep_exact_numbers() {
        let comps = [0.1 + 0.2, -3.0];
        let row = EpisodeRow {
            seed: 1,
            stage: 2,
            task: "pick,lift",
            stage_episode: 3,
            episode: 10,
            env_steps: 400,
            steps: 40,
            episode_return: 1.5,
            success: 0.25,
            ended: "time_limit",
            components: &comps,
            updates: 0,
            critic_loss: f64::NAN,
            actor_loss: f64::NAN,
            alpha: f64::NAN,
            env_s: 0.01234,
            act_s: 0.0,
            learn_s: 0.0,
            wall_s: 0.02,
            elapsed_s: 1.0,
        };
        let line = String::from_utf8(row.record().unwrap()).unwrap();
        assert_eq!(
            line,
            "1,2,\"pick,lift\",3,10,400,40,1.5,0.25,time_limit,0.30000000000000004,-3,0,,,,0.012,0.000,0.000,0.020,1.000\n"
        );
        let header =
            String::from_utf8(episodes_header(&["end".into(), "goal2".into()]).unwrap()).unwrap();
        assert!(header.starts_with("seed,stage,task,stage_episode,episode,env_steps,steps,return,success,ended,r_end,r_goal2,updates"));
        assert_eq!(
            header.trim_end().split(',').count(),
            line.trim_end().split(',').count() - 1
        );
    }
}
