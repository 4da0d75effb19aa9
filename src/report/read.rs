//! Reading a run directory written by `kcacc run`: the plan (only the parts a report
//! needs), every seed's episodes, evaluations and events. Runs still in progress, or cut
//! short by a crash, read fine: an incomplete trailing line is ignored.

use super::ReportError;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

/// What a report needs of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct StageInfo {
    pub task: String,
    /// `for 60 episodes`, `until success >= 0.9 over 50 episodes, at most 2500`.
    pub transition: String,
    /// The window of a metric transition on success (used as the report's default window).
    pub success_window: Option<u32>,
    pub max_episodes: u32,
    pub params: String,
}

/// One run directory.
#[derive(Debug, Clone)]
pub struct RunData {
    pub dir: PathBuf,
    pub curriculum: String,
    pub stages: Vec<StageInfo>,
    /// The target (last) task's "solved" threshold and success reduction.
    pub solved_above: f64,
    pub reduce: String,
    pub seeds: Vec<SeedData>,
    /// Seeds the plan lists that have no data yet.
    pub missing_seeds: Vec<u64>,
}

#[derive(Debug, Clone, Default)]
pub struct SeedData {
    pub seed: u64,
    pub episodes: Vec<EpisodeRec>,
    pub evals: Vec<EvalRec>,
    pub finished: bool,
    /// Seconds of running (over all sessions).
    pub wall_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeRec {
    /// 1-based.
    pub stage: usize,
    pub stage_episode: u32,
    pub episode: u64,
    /// Environment steps of the seed (all stages) after this episode.
    pub env_steps: u64,
    /// Environment steps of this episode.
    pub steps: u64,
    pub episode_return: f64,
    pub success: f64,
    /// Seconds of this episode (NaN where the log has no `wall_s` column).
    pub wall_s: f64,
    pub elapsed_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalRec {
    pub stage: usize,
    pub stage_episode: u32,
    /// Training environment steps of the seed (all stages) when the evaluation ran.
    pub env_steps: u64,
    pub eval: u32,
    pub success: f64,
    pub episode_return: f64,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn plan_err(dir: &Path, what: impl Into<String>) -> ReportError {
    ReportError::NotARun {
        dir: dir.to_path_buf(),
        what: what.into(),
    }
}

/// Read one run directory.
pub fn read_run(dir: &Path) -> Result<RunData, ReportError> {
    let plan_path = dir.join("plan.json");
    if !plan_path.exists() {
        return Err(plan_err(
            dir,
            "it has no plan.json (is it a `kcacc run` output directory?)",
        ));
    }
    let text = fs::read_to_string(&plan_path).map_err(io(&plan_path))?;
    let plan: Value =
        serde_json::from_str(&text).map_err(|e| plan_err(dir, format!("plan.json: {e}")))?;
    let curriculum = plan["curriculum"]
        .as_str()
        .ok_or_else(|| plan_err(dir, "plan.json has no curriculum"))?
        .to_string();
    let stages_v = plan["stages"]
        .as_array()
        .filter(|s| !s.is_empty())
        .ok_or_else(|| plan_err(dir, "plan.json has no stages"))?;
    let stages: Vec<StageInfo> = stages_v.iter().map(stage_info).collect();
    let target = &stages[stages.len() - 1].task;
    let task = plan["tasks"]
        .as_array()
        .and_then(|ts| ts.iter().find(|t| t["name"].as_str() == Some(target)))
        .ok_or_else(|| {
            plan_err(
                dir,
                format!("plan.json does not define the target task `{target}`"),
            )
        })?;
    let solved_above = task["success"]["solved_above"].as_f64().unwrap_or(0.9);
    let reduce = task["success"]["reduce"]
        .as_str()
        .unwrap_or("last")
        .to_string();
    let plan_seeds: Vec<u64> = plan["seeds"]
        .as_array()
        .map(|s| s.iter().filter_map(Value::as_u64).collect())
        .unwrap_or_default();

    let mut seeds = Vec::new();
    let mut missing_seeds = Vec::new();
    for seed in plan_seeds {
        let seed_dir = dir.join(format!("seed_{seed}"));
        let episodes_path = seed_dir.join("episodes.csv");
        if !episodes_path.exists() {
            missing_seeds.push(seed);
            continue;
        }
        let episodes = read_episodes(&episodes_path)?;
        if episodes.is_empty() {
            missing_seeds.push(seed);
            continue;
        }
        let evals_path = seed_dir.join("evals.csv");
        let evals = if evals_path.exists() {
            read_evals(&evals_path)?
        } else {
            Vec::new()
        };
        let (finished, finished_wall) = read_finished(&seed_dir.join("events.jsonl"));
        let wall_s =
            finished_wall.unwrap_or_else(|| episodes.last().map(|e| e.elapsed_s).unwrap_or(0.0));
        seeds.push(SeedData {
            seed,
            episodes,
            evals,
            finished,
            wall_s,
        });
    }
    Ok(RunData {
        dir: dir.to_path_buf(),
        curriculum,
        stages,
        solved_above,
        reduce,
        seeds,
        missing_seeds,
    })
}

fn stage_info(s: &Value) -> StageInfo {
    let t = &s["transition"];
    let num = |v: &Value| {
        v.as_f64()
            .map(|x| format!("{x}"))
            .unwrap_or_else(|| v.to_string())
    };
    let (transition, success_window) = match t["kind"].as_str() {
        Some("episodes") => (format!("for {} episodes", t["episodes"]), None),
        Some("metric") => {
            let cmp = match t["cmp"].as_str() {
                Some("ge") => ">=",
                Some("gt") => ">",
                Some("le") => "<=",
                Some("lt") => "<",
                _ => "?",
            };
            let metric = t["metric"].as_str().unwrap_or("?");
            let window = t["window"].as_u64().map(|w| w as u32);
            (
                format!(
                    "until {metric} {cmp} {} over {} episodes, at most {}",
                    num(&t["threshold"]),
                    t["window"],
                    t["at_most"]
                ),
                if metric == "success" { window } else { None },
            )
        }
        _ => (t.to_string(), None),
    };
    StageInfo {
        task: s["task"].as_str().unwrap_or("?").to_string(),
        transition,
        success_window,
        max_episodes: s["max_episodes"].as_u64().unwrap_or(0) as u32,
        params: s["params"]["name"].as_str().unwrap_or("?").to_string(),
    }
}

/// The complete lines of a log (an unterminated last line is a write in progress or torn).
fn complete_lines(path: &Path) -> Result<String, ReportError> {
    let mut text = fs::read_to_string(path).map_err(io(path))?;
    match text.rfind('\n') {
        Some(i) => text.truncate(i + 1),
        None => text.clear(),
    }
    Ok(text)
}

/// Rows of a CSV log by column name: the `required` ones, then the `optional` ones (NaN
/// where the log lacks the column).
fn read_rows(
    path: &Path,
    required: &[&str],
    optional: &[&str],
) -> Result<Vec<Vec<f64>>, ReportError> {
    let text = complete_lines(path)?;
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let bad = |line: u64, message: String| ReportError::Csv {
        path: path.to_path_buf(),
        line,
        message,
    };
    let headers = reader.headers().map_err(|e| bad(1, e.to_string()))?.clone();
    let mut index: Vec<Option<usize>> = required
        .iter()
        .map(|c| {
            headers
                .iter()
                .position(|h| h == *c)
                .map(Some)
                .ok_or_else(|| bad(1, format!("no column `{c}`")))
        })
        .collect::<Result<_, _>>()?;
    index.extend(
        optional
            .iter()
            .map(|c| headers.iter().position(|h| h == *c)),
    );
    let names: Vec<&str> = required.iter().chain(optional).copied().collect();
    let mut rows = Vec::new();
    for (i, rec) in reader.records().enumerate() {
        let line = i as u64 + 2;
        let rec = rec.map_err(|e| bad(line, e.to_string()))?;
        let row = index
            .iter()
            .zip(&names)
            .map(|(&j, name)| {
                let field = j.and_then(|j| rec.get(j)).unwrap_or("");
                if field.is_empty() {
                    Ok(f64::NAN)
                } else {
                    field.parse::<f64>().map_err(|_| {
                        bad(line, format!("column `{name}`: `{field}` is not a number"))
                    })
                }
            })
            .collect::<Result<Vec<f64>, _>>()?;
        rows.push(row);
    }
    Ok(rows)
}

pub fn read_episodes(path: &Path) -> Result<Vec<EpisodeRec>, ReportError> {
    let rows = read_rows(
        path,
        &[
            "stage",
            "stage_episode",
            "episode",
            "env_steps",
            "steps",
            "return",
            "success",
            "elapsed_s",
        ],
        &["wall_s"],
    )?;
    Ok(rows
        .into_iter()
        .map(|r| EpisodeRec {
            stage: r[0] as usize,
            stage_episode: r[1] as u32,
            episode: r[2] as u64,
            env_steps: r[3] as u64,
            steps: r[4] as u64,
            episode_return: r[5],
            success: r[6],
            elapsed_s: r[7],
            wall_s: r[8],
        })
        .collect())
}

pub fn read_evals(path: &Path) -> Result<Vec<EvalRec>, ReportError> {
    let rows = read_rows(
        path,
        &[
            "stage",
            "stage_episode",
            "env_steps",
            "eval",
            "success",
            "return",
        ],
        &[],
    )?;
    Ok(rows
        .into_iter()
        .map(|r| EvalRec {
            stage: r[0] as usize,
            stage_episode: r[1] as u32,
            env_steps: r[2] as u64,
            eval: r[3] as u32,
            success: r[4],
            episode_return: r[5],
        })
        .collect())
}

/// Whether the seed's events say it finished, and its wall time then.
fn read_finished(path: &Path) -> (bool, Option<f64>) {
    let Ok(text) = complete_lines(path) else {
        return (false, None);
    };
    let mut finished = (false, None);
    for line in text.lines() {
        if let Ok(v) = serde_json::from_str::<Value>(line) {
            if v["event"] == "finished" {
                finished = (true, v["wall_s"].as_f64());
            } else if v["event"] == "resumed" {
                finished = (false, None);
            }
        }
    }
    finished
}
