//! Reading a run directory written by `kcacc run`, through the run directory's contract
//! (`rundir`): the typed plan, the log rows (`rundir::EpisodeRow`, `rundir::EvalRow`, by
//! header name) and the typed events (`rundir::Record`), at the paths `rundir::RunDir` names.
//! Runs still in progress, or cut short by a crash, read fine: an incomplete trailing line
//! is ignored.

use super::ReportError;
use crate::plan::{Plan, Reduce, Stage, Transition};
use crate::rundir::{self, LogError, LogReadError, RunDir};
use std::fs;
use std::path::{Path, PathBuf};

/// What a report needs of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct StageInfo {
    pub task: String,
    /// `60 episodes`, `until success >= 0.9 over 50, at most 2500 episodes`
    /// ([`Transition::describe`], as `kcacc explain` writes it).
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

/// The columns of a [`rundir::EpisodeRow`] a report reads, kept as a `Copy` projection: a
/// sweep's report holds every episode of every seed at once, and the full row (its task
/// name, its component sums and the learner's losses) is 184 bytes against these 72, plus
/// two heap allocations per episode.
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
    /// Seconds of this episode.
    pub wall_s: f64,
    pub elapsed_s: f64,
}

/// The columns of a [`rundir::EvalRow`] a report reads (as [`EpisodeRec`]).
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

impl From<LogError> for ReportError {
    fn from(e: LogError) -> ReportError {
        ReportError::Csv {
            path: e.path,
            line: e.line,
            message: e.message,
        }
    }
}

impl From<LogReadError> for ReportError {
    fn from(e: LogReadError) -> ReportError {
        match e {
            LogReadError::Io { path, source } => ReportError::Io { path, source },
            LogReadError::Bad(e) => e.into(),
        }
    }
}

/// Read one run directory.
pub fn read_run(dir: &Path) -> Result<RunData, ReportError> {
    let run = RunDir::new(dir);
    let plan_path = run.plan_path();
    if !plan_path.exists() {
        return Err(plan_err(
            dir,
            "it has no plan.json (is it a `kcacc run` output directory?)",
        ));
    }
    let text = fs::read_to_string(&plan_path).map_err(io(&plan_path))?;
    // The plan's schema, typed; its consistency was checked when the run started.
    let plan: Plan =
        serde_json::from_str(&text).map_err(|e| plan_err(dir, format!("plan.json: {e}")))?;
    if plan.stages.is_empty() {
        return Err(plan_err(dir, "plan.json has no stages"));
    }
    let stages: Vec<StageInfo> = plan.stages.iter().map(stage_info).collect();
    let target = &stages[stages.len() - 1].task;
    let task = plan
        .tasks
        .iter()
        .find(|t| &t.name == target)
        .ok_or_else(|| {
            plan_err(
                dir,
                format!("plan.json does not define the target task `{target}`"),
            )
        })?;
    let solved_above = task.success.solved_above.value;
    let reduce = match task.success.reduce {
        Reduce::Last => "last",
        Reduce::Mean => "mean",
        Reduce::Max => "max",
    }
    .to_string();

    let mut seeds = Vec::new();
    let mut missing_seeds = Vec::new();
    for &seed in &plan.seeds {
        let episodes_path = run.episodes(seed);
        if !episodes_path.exists() {
            missing_seeds.push(seed);
            continue;
        }
        let episodes = read_episodes(&episodes_path)?;
        if episodes.is_empty() {
            missing_seeds.push(seed);
            continue;
        }
        let evals_path = run.evals(seed);
        let evals = if evals_path.exists() {
            read_evals(&evals_path)?
        } else {
            Vec::new()
        };
        let finished_wall = read_finished(&run.events(seed))?;
        let wall_s =
            finished_wall.unwrap_or_else(|| episodes.last().map(|e| e.elapsed_s).unwrap_or(0.0));
        seeds.push(SeedData {
            seed,
            episodes,
            evals,
            finished: finished_wall.is_some(),
            wall_s,
        });
    }
    Ok(RunData {
        dir: dir.to_path_buf(),
        curriculum: plan.curriculum,
        stages,
        solved_above,
        reduce,
        seeds,
        missing_seeds,
    })
}

fn stage_info(s: &Stage) -> StageInfo {
    let success_window = match &s.transition {
        Transition::Metric {
            metric: crate::plan::Metric::Success,
            window,
            ..
        } => Some(*window),
        _ => None,
    };
    let transition = s.transition.describe();
    StageInfo {
        task: s.task.clone(),
        transition,
        success_window,
        max_episodes: s.max_episodes,
        params: s.params.name.clone(),
    }
}

pub fn read_episodes(path: &Path) -> Result<Vec<EpisodeRec>, ReportError> {
    Ok(rundir::read_episodes(path)?
        .rows
        .into_iter()
        .map(|r| EpisodeRec {
            stage: r.stage,
            stage_episode: r.stage_episode,
            episode: r.episode,
            env_steps: r.env_steps,
            steps: u64::from(r.steps),
            episode_return: r.episode_return,
            success: r.success,
            wall_s: r.wall_s,
            elapsed_s: r.elapsed_s,
        })
        .collect())
}

pub fn read_evals(path: &Path) -> Result<Vec<EvalRec>, ReportError> {
    Ok(rundir::read_evals(path)?
        .into_iter()
        .map(|r| EvalRec {
            stage: r.stage,
            stage_episode: r.stage_episode,
            env_steps: r.env_steps,
            eval: r.eval,
            success: r.success,
            episode_return: r.episode_return,
        })
        .collect())
}

/// The seed's wall time if its events say it finished; `None` if not, or if it has no
/// events yet.
fn read_finished(path: &Path) -> Result<Option<f64>, ReportError> {
    let text = match rundir::complete_text(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(path)(e)),
    };
    Ok(rundir::finished(&rundir::parse_events(&text, path)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reason the projection exists: a report holds every episode of a sweep.
    #[test]
    fn records_are_a_fraction_of_the_run_rows() {
        use std::mem::size_of;
        assert_eq!(size_of::<EpisodeRec>(), 72);
        assert!(size_of::<EpisodeRec>() * 2 <= size_of::<rundir::EpisodeRow>());
        assert!(size_of::<EvalRec>() * 2 <= size_of::<rundir::EvalRow>());
    }
}
