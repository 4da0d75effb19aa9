//! The stage executor: for each seed, every stage of the plan in order, transitions and
//! transfer exactly as planned, logs, evaluations, checkpoints, interruption and resume.
//!
//! Here: the options, the outcomes, [`run`] (the seeds shared out to threads) and the state
//! of one seed's run, a `Worker`, whose parts are files of their own: `setup.rs` (a seed
//! started from scratch or continued from its checkpoint), `seed.rs` (the loop of episodes
//! and what follows each; events and the clock), `episode.rs` (one training episode),
//! `evaluation.rs` (evaluation rounds), `stage.rs` (a stage's start, demonstrations and
//! end) and `checkpointing.rs` (resume checkpoints).

mod checkpointing;
mod episode;
mod evaluation;
mod seed;
mod setup;
mod stage;

use super::agent::{Agent, AgentFactory, EnvFactory, TrainingEnv};
use super::checkpoint::{PartialEpisode, SeedState};
use super::error::RunError;
use super::progress::{Progress, SeedBar};
use super::signal::StopFlag;
use super::transition::{EpisodeTally, TransitionTracker};
use crate::plan::{Plan, Reduce, RunnablePlan, Task};
use crate::rundir::{self, AppendLog, Events, Prepared, RunDir};
use std::collections::VecDeque;
use std::fs;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

/// Consecutive episodes ending in an environment error after which a seed gives up (one
/// diverged episode is logged and training goes on; a broken set-up stops the seed).
const MAX_ENV_ERROR_STREAK: u32 = 3;

/// How often a seed writes a resume checkpoint besides stage ends and interrupts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CheckpointEvery {
    /// After every this many training episodes.
    Episodes(u32),
    /// At the first episode end after this many seconds since the last checkpoint.
    Seconds(f64),
}

impl std::str::FromStr for CheckpointEvery {
    type Err = String;

    /// `20` (episodes) or `5m` (minutes).
    fn from_str(s: &str) -> Result<CheckpointEvery, String> {
        let bad = || format!("`{s}`: expected a number of episodes (`20`) or minutes (`5m`)");
        if let Some(m) = s.strip_suffix('m') {
            let minutes: f64 = m.trim().parse().map_err(|_| bad())?;
            if !(minutes > 0.0 && minutes.is_finite()) {
                return Err(bad());
            }
            Ok(CheckpointEvery::Seconds(minutes * 60.0))
        } else {
            match s.trim().parse::<u32>() {
                Ok(n) if n > 0 => Ok(CheckpointEvery::Episodes(n)),
                _ => Err(bad()),
            }
        }
    }
}

/// Request a stop (as Ctrl-C would) when a seed reaches this many training environment
/// steps; used by tests and by the CLI's hidden `--stop-after-steps` to exercise interrupt
/// and resume. With `in_evaluation`, the stop comes at the first evaluation step after that
/// point instead (evaluations do not count environment steps).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StopAt {
    pub env_steps: u64,
    pub in_evaluation: bool,
}

pub struct RunOptions {
    pub out: PathBuf,
    /// Seeds run at once (each on its own thread); 0 = one per core, at most one per seed.
    pub jobs: usize,
    pub resume: bool,
    pub force: bool,
    pub checkpoint_every: CheckpointEvery,
    pub stop: StopFlag,
    pub stop_at: Option<StopAt>,
    pub progress: Progress,
}

impl RunOptions {
    pub fn new(out: impl Into<PathBuf>) -> RunOptions {
        RunOptions {
            out: out.into(),
            jobs: 0,
            resume: false,
            force: false,
            checkpoint_every: CheckpointEvery::Seconds(300.0),
            stop: StopFlag::new(),
            stop_at: None,
            progress: Progress::hidden(),
        }
    }
}

/// How one seed's part of a run ended.
#[derive(Debug)]
pub enum SeedOutcome {
    Finished {
        episodes: u64,
        env_steps: u64,
        elapsed_s: f64,
    },
    /// Resumed, but it had already finished.
    AlreadyFinished,
    /// Stopped on request after writing a checkpoint.
    Interrupted {
        episodes: u64,
        env_steps: u64,
    },
    /// A stop was requested before this seed started.
    NotStarted,
    Failed(RunError),
}

#[derive(Debug)]
pub struct RunSummary {
    pub dir: PathBuf,
    /// The directory held this run and it was continued.
    pub resumed: bool,
    /// In the plan's seed order.
    pub seeds: Vec<(u64, SeedOutcome)>,
}

impl RunSummary {
    /// Some seed has work left (interrupted or not started).
    pub fn interrupted(&self) -> bool {
        self.seeds
            .iter()
            .any(|(_, o)| matches!(o, SeedOutcome::Interrupted { .. } | SeedOutcome::NotStarted))
    }

    pub fn failures(&self) -> impl Iterator<Item = (u64, &RunError)> {
        self.seeds.iter().filter_map(|(s, o)| match o {
            SeedOutcome::Failed(e) => Some((*s, e)),
            _ => None,
        })
    }
}

/// Everything the seeds share.
struct Ctx<'a> {
    plan: &'a Plan,
    stage_tasks: Vec<&'a Task>,
    dir: RunDir,
    agents: &'a AgentFactory<'a>,
    envs: &'a EnvFactory<'a>,
    opts: &'a RunOptions,
    obs_dim: usize,
    act_dim: usize,
    plan_sha256: String,
    episodes_header: Vec<u8>,
    /// Whether the episode log has the `start_step` column.
    scripted_starts: bool,
    evals_header: Vec<u8>,
}

/// Run (or continue) every seed of `plan` into `opts.out`. The plan was checked when it was
/// made runnable ([`RunnablePlan::new`]); what is checked here is what only running can
/// tell (that the simulator can set every stage up).
///
/// Errors returned here happen before anything is written (or, with `--resume`, before
/// anything is changed); a seed that fails later is reported in its [`SeedOutcome`] and
/// leaves complete logs and its last checkpoint behind.
pub fn run(
    plan: &RunnablePlan,
    agents: &AgentFactory<'_>,
    envs: &EnvFactory<'_>,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let stage_tasks = plan.stage_tasks();
    let plan: &Plan = plan.plan();
    let (obs_dim, act_dim) = preflight(plan, &stage_tasks, envs)?;
    let dir = RunDir::new(&opts.out);
    let prepared = dir.prepare(plan, opts.resume, opts.force)?;
    let plan_bytes =
        fs::read(dir.plan_path()).map_err(|e| RunError::io("read", dir.plan_path(), e))?;
    let ctx = Ctx {
        plan,
        stage_tasks,
        dir,
        agents,
        envs,
        opts,
        obs_dim,
        act_dim,
        plan_sha256: rundir::sha256_hex(&plan_bytes),
        episodes_header: rundir::plan_episodes_header(plan)?,
        scripted_starts: rundir::has_scripted_starts(plan),
        evals_header: rundir::evals_header()?,
    };

    let jobs = match opts.jobs {
        0 => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        j => j,
    }
    .clamp(1, plan.seeds.len());
    let queue = Mutex::new(plan.seeds.iter().copied().collect::<VecDeque<u64>>());
    let results = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            // Not `while let`: its scrutinee's lock guard would live through the whole body
            // and run the seeds one at a time.
            #[allow(clippy::while_let_loop)]
            s.spawn(|| loop {
                let Some(seed) = queue.lock().map(|mut q| q.pop_front()).unwrap_or(None) else {
                    break;
                };
                let outcome = if opts.stop.is_requested() {
                    SeedOutcome::NotStarted
                } else {
                    run_seed(&ctx, seed)
                };
                if let Ok(mut r) = results.lock() {
                    r.push((seed, outcome));
                }
            });
        }
    });
    let mut seeds = results.into_inner().unwrap_or_default();
    seeds.sort_by_key(|(s, _)| plan.seeds.iter().position(|p| p == s));
    Ok(RunSummary {
        dir: opts.out.clone(),
        resumed: prepared == Prepared::Resume,
        seeds,
    })
}

/// Build every stage's environment once before writing anything, so that a task the
/// simulator cannot set up is reported at once, and check that every stage has the same
/// observation and action sizes (the learner's networks carry over).
fn preflight(
    plan: &Plan,
    tasks: &[&Task],
    envs: &EnvFactory<'_>,
) -> Result<(usize, usize), RunError> {
    let mut dims = None;
    for (i, task) in tasks.iter().enumerate() {
        let env = envs(plan, task).map_err(|source| RunError::EnvSetup {
            stage: i + 1,
            task: task.name.clone(),
            source,
        })?;
        let d = (env.observation_dim(), env.action_dim());
        if let Some(first) = dims {
            if first != d {
                return Err(RunError::Plan(format!(
                    "stage {} (task `{}`) has observation/action sizes {d:?}, stage 1 has {first:?}",
                    i + 1,
                    task.name
                )));
            }
        }
        dims = Some(d);
        for name in env.component_names() {
            if !plan.basis.contains(&name) {
                return Err(RunError::Plan(format!(
                    "task `{}` uses component `{name}`, which is not in the plan's basis",
                    task.name
                )));
            }
        }
    }
    Ok(dims.unwrap_or((0, 0)))
}

fn run_seed(ctx: &Ctx<'_>, seed: u64) -> SeedOutcome {
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(
        || -> Result<SeedOutcome, RunError> {
            match Worker::start(ctx, seed)? {
                None => Ok(SeedOutcome::AlreadyFinished),
                Some(worker) => worker.run(),
            }
        },
    ));
    match result {
        Ok(Ok(outcome)) => outcome,
        Ok(Err(e)) => SeedOutcome::Failed(e),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            SeedOutcome::Failed(RunError::Agent(format!("internal error (panic): {msg}")))
        }
    }
}

/// An episode's running sums: what the transitions read ([`EpisodeTally`]) and timings.
#[derive(Default)]
struct EpisodeAcc {
    tally: EpisodeTally,
    updates: u64,
    env_s: f64,
    act_s: f64,
    learn_s: f64,
    /// Wall seconds of the episode before this session (an interrupted episode's).
    wall_before: f64,
}

impl EpisodeAcc {
    fn new() -> EpisodeAcc {
        EpisodeAcc::default()
    }

    fn add_step(&mut self, reward: f64, success: f64) {
        self.tally.add_step(reward, success);
    }

    fn success(&self, reduce: Reduce) -> f64 {
        self.tally.success(reduce)
    }
}

/// One seed's run.
struct Worker<'a> {
    ctx: &'a Ctx<'a>,
    seed: u64,
    state: SeedState,
    tracker: TransitionTracker,
    agent: Box<dyn Agent>,
    env: Box<dyn TrainingEnv>,
    /// Environment component index → basis index.
    component_map: Vec<usize>,
    episodes_log: AppendLog,
    evals_log: AppendLog,
    events: Events,
    bar: SeedBar,
    session_start: Instant,
    elapsed_base: f64,
    last_checkpoint: Instant,
    episodes_since_checkpoint: u32,
    /// An interrupted episode to replay before going on.
    replay: Option<(PartialEpisode, Vec<f32>)>,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    action: Vec<f32>,
    /// Actions of the episode in progress (for an interrupt checkpoint).
    actions: Vec<f32>,
    component_sums: Vec<f64>,
}

fn agent_err(what: &str) -> impl Fn(super::agent::AgentError) -> RunError + '_ {
    move |e| RunError::Agent(format!("{what}: {e}"))
}
