//! The stage executor: for each seed, every stage of the plan in order, transitions and
//! transfer exactly as planned, logs, evaluations, checkpoints, interruption and resume.

use super::agent::{ActMode, Agent, AgentFactory, EnvFactory, TrainingEnv};
use super::checkpoint::{
    self, AfterEpisode, LogLengths, PartialEpisode, SeedState, CHECKPOINT_FORMAT,
};
use super::error::RunError;
use super::params::sac_config;
use super::progress::{Progress, SeedBar};
use super::scripted::ScriptDriver;
use super::seeds::{demo_seed, episode_seed, eval_seed, scripted_start};
use super::signal::StopFlag;
use super::transition::{EpisodeTally, TransitionTracker};
use crate::env::EnvError;
use crate::plan::{Plan, Reduce, RunnablePlan, Stage, Task};
use crate::rundir::{
    self, AppendLog, CheckpointKind, Ended, EnvErrorAt, EpisodeRow, EvalRow, Event, Events, Fired,
    InterruptedAt, LearnerConfig, Phase, Prepared, RunDir,
};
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

enum EpisodeEnd {
    Done(Option<Fired>),
    Interrupted,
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

impl<'a> Worker<'a> {
    /// Start a seed, or continue it from its checkpoint. `None`: it had already finished.
    fn start(ctx: &'a Ctx<'a>, seed: u64) -> Result<Option<Worker<'a>>, RunError> {
        let seed_dir = ctx.dir.seed_dir(seed);
        if seed_dir.exists() {
            match Self::resume(ctx, seed) {
                Err(RunError::Resume { .. }) if Self::never_got_going(ctx, seed) => {
                    fs::remove_dir_all(&seed_dir)
                        .map_err(|e| RunError::io("remove", &seed_dir, e))?;
                    Self::fresh(ctx, seed).map(Some)
                }
                other => other,
            }
        } else {
            Self::fresh(ctx, seed).map(Some)
        }
    }

    /// A seed directory without a checkpoint whose episode log holds no episode (the
    /// process died while the seed was starting): nothing to lose by starting it again.
    fn never_got_going(ctx: &Ctx<'_>, seed: u64) -> bool {
        let cps = ctx.dir.checkpoints(seed);
        let no_checkpoint = !rundir::latest_dir(&cps).join(rundir::STATE_JSON).exists()
            && !rundir::previous_dir(&cps).join(rundir::STATE_JSON).exists();
        let episodes = fs::metadata(ctx.dir.episodes(seed))
            .map(|m| m.len())
            .unwrap_or(0);
        no_checkpoint && episodes <= ctx.episodes_header.len() as u64
    }

    fn new(
        ctx: &'a Ctx<'a>,
        seed: u64,
        state: SeedState,
        agent: Box<dyn Agent>,
        logs: (AppendLog, AppendLog, AppendLog),
    ) -> Result<Worker<'a>, RunError> {
        let stage = state.stage;
        let env = Self::make_env(ctx, stage)?;
        let component_map = Self::component_map(ctx, env.as_ref());
        let tracker = TransitionTracker::restore(
            &ctx.plan.stages[stage].transition,
            state.stage_episodes,
            state.recent.clone(),
        );
        let total_steps = ctx.plan.stages.iter().map(|s| s.max_steps).sum();
        let bar = ctx.opts.progress.seed_bar(seed, total_steps);
        let (episodes_log, evals_log, events_log) = logs;
        Ok(Worker {
            ctx,
            seed,
            elapsed_base: state.elapsed_s,
            state,
            tracker,
            agent,
            env,
            component_map,
            episodes_log,
            evals_log,
            events: Events::new(events_log, seed),
            bar,
            session_start: Instant::now(),
            last_checkpoint: Instant::now(),
            episodes_since_checkpoint: 0,
            replay: None,
            obs: vec![0.0; ctx.obs_dim],
            next_obs: vec![0.0; ctx.obs_dim],
            action: vec![0.0; ctx.act_dim],
            actions: Vec::new(),
            component_sums: vec![0.0; ctx.plan.basis.len()],
        })
    }

    fn make_env(ctx: &Ctx<'_>, stage: usize) -> Result<Box<dyn TrainingEnv>, RunError> {
        let task = ctx.stage_tasks[stage];
        (ctx.envs)(ctx.plan, task).map_err(|source| RunError::EnvSetup {
            stage: stage + 1,
            task: task.name.clone(),
            source,
        })
    }

    fn component_map(ctx: &Ctx<'_>, env: &dyn TrainingEnv) -> Vec<usize> {
        // preflight checked that every name is in the basis.
        env.component_names()
            .iter()
            .map(|n| ctx.plan.basis.iter().position(|b| b == n).unwrap_or(0))
            .collect()
    }

    fn fresh(ctx: &'a Ctx<'a>, seed: u64) -> Result<Worker<'a>, RunError> {
        let dir = &ctx.dir;
        rundir::create_dir_all(&dir.seed_dir(seed))?;
        let logs = (
            AppendLog::create(&dir.episodes(seed), &ctx.episodes_header)?,
            AppendLog::create(&dir.evals(seed), &ctx.evals_header)?,
            AppendLog::create(&dir.events(seed), b"")?,
        );
        let config = sac_config(&ctx.plan.stages[0].params);
        let agent = (ctx.agents)(ctx.obs_dim, ctx.act_dim, &config, seed)
            .map_err(agent_err("creating the learner"))?;
        let state = SeedState {
            format: CHECKPOINT_FORMAT,
            seed,
            plan_sha256: ctx.plan_sha256.clone(),
            stage: 0,
            stage_episodes: 0,
            recent: Vec::new(),
            episodes: 0,
            env_steps: 0,
            evals: 0,
            elapsed_s: 0.0,
            env_error_streak: 0,
            after_episode: None,
            partial: None,
            finished: false,
            logs: LogLengths {
                episodes: 0,
                evals: 0,
                events: 0,
            },
        };
        let mut w = Worker::new(ctx, seed, state, agent, logs)?;
        w.emit(Event::SeedStart {
            curriculum: ctx.plan.curriculum.clone(),
            stages: ctx.plan.stages.len(),
            obs_dim: ctx.obs_dim,
            act_dim: ctx.act_dim,
            kcacc_version: env!("CARGO_PKG_VERSION").into(),
        })?;
        w.emit_stage_start(None)?;
        w.seed_demonstrations()?;
        w.checkpoint(CheckpointKind::Start, false)?;
        Ok(w)
    }

    fn resume(ctx: &'a Ctx<'a>, seed: u64) -> Result<Option<Worker<'a>>, RunError> {
        let dir = &ctx.dir;
        let cps = dir.checkpoints(seed);
        let loaded = checkpoint::load(&cps, seed, ctx.act_dim)?;
        let state = loaded.state;
        if state.plan_sha256 != ctx.plan_sha256 {
            return Err(RunError::Resume {
                dir: cps,
                what: "the checkpoint was written for a different plan.json".into(),
            });
        }
        if state.finished {
            return Ok(None);
        }
        if state.stage >= ctx.plan.stages.len() {
            return Err(RunError::Resume {
                dir: cps,
                what: format!(
                    "the checkpoint is at stage {} of a {}-stage plan",
                    state.stage + 1,
                    ctx.plan.stages.len()
                ),
            });
        }
        // Check everything before changing anything.
        let lens = state.logs;
        AppendLog::check_at(&dir.episodes(seed), &ctx.episodes_header, lens.episodes)?;
        AppendLog::check_at(&dir.evals(seed), &ctx.evals_header, lens.evals)?;
        AppendLog::check_at(&dir.events(seed), b"", lens.events)?;
        let config = sac_config(&ctx.plan.stages[state.stage].params);
        let mut agent = (ctx.agents)(ctx.obs_dim, ctx.act_dim, &config, seed)
            .map_err(agent_err("creating the learner"))?;
        let agent_dir = loaded.dir.join(rundir::AGENT_DIR);
        agent
            .load_checkpoint(&agent_dir)
            .map_err(|e| RunError::Resume {
                dir: cps.clone(),
                what: format!(
                    "the learner's checkpoint {} cannot be loaded: {e}",
                    agent_dir.display()
                ),
            })?;
        let logs = (
            AppendLog::open_at(&dir.episodes(seed), &ctx.episodes_header, lens.episodes)?,
            AppendLog::open_at(&dir.evals(seed), &ctx.evals_header, lens.evals)?,
            AppendLog::open_at(&dir.events(seed), b"", lens.events)?,
        );
        let partial = state.partial.clone();
        let mut w = Worker::new(ctx, seed, state, agent, logs)?;
        w.emit(Event::Resumed {
            checkpoint: loaded
                .dir
                .file_name()
                .and_then(|n| n.to_str())
                .map(String::from),
            fell_back_to_previous: loaded.fell_back,
            stage: w.state.stage + 1,
            stage_episode: w.tracker.episodes(),
            episode: w.state.episodes,
            env_steps: w.state.env_steps,
            partial_steps: partial.as_ref().map(|p| p.steps),
        })?;
        w.state.partial = None;
        if let Some(p) = partial {
            w.replay = Some((p, loaded.partial_actions));
        }
        w.bar.set_steps(w.state.env_steps);
        w.bar.restart_rate();
        Ok(Some(w))
    }

    fn elapsed(&self) -> f64 {
        self.elapsed_base + self.session_start.elapsed().as_secs_f64()
    }

    fn emit(&mut self, event: Event) -> Result<(), RunError> {
        let elapsed = self.elapsed();
        Ok(self.events.emit(event, elapsed)?)
    }

    fn stage(&self) -> &'a Stage {
        &self.ctx.plan.stages[self.state.stage]
    }

    fn task(&self) -> &'a Task {
        self.ctx.stage_tasks[self.state.stage]
    }

    fn emit_stage_start(&mut self, transfer_applied: Option<bool>) -> Result<(), RunError> {
        let stage = self.stage();
        let config = sac_config(&stage.params);
        let digest = self
            .agent
            .weights_digest()
            .map_err(agent_err("weights digest"))?;
        self.emit(Event::StageStart {
            stage: self.state.stage + 1,
            stages: self.ctx.plan.stages.len(),
            task: stage.task.clone(),
            episode: self.state.episodes,
            env_steps: self.state.env_steps,
            transition: stage.transition.clone(),
            max_episodes: stage.max_episodes,
            params: stage.params.name.clone(),
            config: LearnerConfig::from(&config),
            transfer: transfer_applied.map(|_| stage.transfer),
            weights_digest: digest,
        })?;
        self.bar.stage_changed();
        self.describe();
        Ok(())
    }

    fn describe(&self) {
        self.bar.describe(
            self.state.stage + 1,
            self.ctx.plan.stages.len(),
            &self.stage().task,
            self.tracker.episodes(),
            self.tracker.max_episodes(),
            self.state.env_steps,
        );
        self.bar.set_steps(self.state.env_steps);
    }

    fn run(mut self) -> Result<SeedOutcome, RunError> {
        let result = self.run_inner();
        if let Err(e) = &result {
            // Best effort: the error is returned either way.
            let _ = self.emit(Event::Error {
                message: e.to_string(),
            });
            self.bar.finish(&format!("failed: {e}"));
        }
        result
    }

    fn run_inner(&mut self) -> Result<SeedOutcome, RunError> {
        if let Some(pending) = self.state.after_episode.take() {
            if !self.after_episode(pending.fired)? {
                return Ok(self.interrupted());
            }
        }
        while !self.state.finished {
            if self.ctx.opts.stop.is_requested() {
                self.emit(Event::Interrupted {
                    episode: self.state.episodes,
                    during: InterruptedAt::Training {
                        env_steps: self.state.env_steps,
                        partial_steps: None,
                    },
                })?;
                self.checkpoint(CheckpointKind::Interrupt, false)?;
                return Ok(self.interrupted());
            }
            match self.train_episode()? {
                EpisodeEnd::Interrupted => return Ok(self.interrupted()),
                EpisodeEnd::Done(fired) => {
                    if !self.after_episode(fired)? {
                        return Ok(self.interrupted());
                    }
                }
            }
        }
        let elapsed_s = self.elapsed();
        self.emit(Event::Finished {
            episodes: self.state.episodes,
            env_steps: self.state.env_steps,
            wall_s: elapsed_s,
        })?;
        self.checkpoint(CheckpointKind::Final, false)?;
        self.bar.finish(&format!(
            "finished: {} episodes, {} env steps",
            self.state.episodes, self.state.env_steps
        ));
        Ok(SeedOutcome::Finished {
            episodes: self.state.episodes,
            env_steps: self.state.env_steps,
            elapsed_s,
        })
    }

    fn interrupted(&self) -> SeedOutcome {
        self.bar.finish(&format!(
            "interrupted at episode {}; checkpoint written",
            self.state.episodes
        ));
        SeedOutcome::Interrupted {
            episodes: self.state.episodes,
            env_steps: self.state.env_steps,
        }
    }

    /// Reset the environment for an episode; errors here are fatal (the set-up itself fails).
    fn reset(&mut self, reset_seed: u64, episode: u32) -> Result<(), RunError> {
        let task = self.task();
        self.env
            .reset(reset_seed, &mut self.obs)
            .map_err(|source| match source {
                EnvError::Setup { .. } => RunError::EnvSetup {
                    stage: self.state.stage + 1,
                    task: task.name.clone(),
                    source,
                },
                source => RunError::Env {
                    stage: self.state.stage + 1,
                    task: task.name.clone(),
                    episode,
                    source,
                },
            })
    }

    fn add_contributions(&mut self) {
        for (i, &c) in self.env.contributions().iter().enumerate() {
            if let Some(&b) = self.component_map.get(i) {
                self.component_sums[b] += c;
            }
        }
    }

    fn train_episode(&mut self) -> Result<EpisodeEnd, RunError> {
        let started = Instant::now();
        let task = self.task();
        let episode = self.state.episodes + 1;
        let stage_episode = self.tracker.episodes() + 1;
        self.reset(episode_seed(self.seed, episode), stage_episode)?;
        let start = self.start_of(episode);
        if let Some(k) = start {
            self.scripted_prefix(k, stage_episode)?;
            // The script's steps are world steps like any other (an interrupted episode
            // being replayed counted them when it first ran).
            if self.replay.is_none() {
                self.state.env_steps += u64::from(k);
            }
        }
        let mut acc = EpisodeAcc::new();
        self.component_sums.iter_mut().for_each(|c| *c = 0.0);
        self.actions.clear();
        let mut wall_before = 0.0;
        if let Some((partial, actions)) = self.replay.take() {
            self.replay_partial(&partial, &actions, &mut acc, stage_episode)?;
            acc.updates = partial.updates;
            acc.env_s = partial.env_s;
            acc.act_s = partial.act_s;
            acc.learn_s = partial.learn_s;
            wall_before = partial.wall_s;
            self.actions = actions;
        }
        let max_steps = task.episode_steps - start.unwrap_or(0);
        let mut ended = Ended::TimeLimit;
        let mut fatal = None;
        while acc.tally.steps < max_steps {
            if self.ctx.opts.stop.is_requested() {
                let partial = PartialEpisode {
                    steps: acc.tally.steps,
                    episode_return: acc.tally.episode_return,
                    updates: acc.updates,
                    env_s: acc.env_s,
                    act_s: acc.act_s,
                    learn_s: acc.learn_s,
                    wall_s: wall_before + started.elapsed().as_secs_f64(),
                };
                self.emit(Event::Interrupted {
                    episode,
                    during: InterruptedAt::Training {
                        env_steps: self.state.env_steps,
                        partial_steps: Some(acc.tally.steps),
                    },
                })?;
                self.state.partial = Some(partial);
                self.checkpoint(CheckpointKind::Interrupt, true)?;
                return Ok(EpisodeEnd::Interrupted);
            }
            let t = Instant::now();
            self.agent
                .act(&self.obs, ActMode::Explore, &mut self.action)
                .map_err(agent_err("act"))?;
            let t_act = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let step = self.env.step(&self.action, &mut self.next_obs);
            acc.env_s += t.elapsed().as_secs_f64();
            acc.act_s += t_act;
            let step = match step {
                Ok(step) => step,
                Err(e) => {
                    ended = Ended::EnvError;
                    self.emit(Event::EnvError {
                        during: EnvErrorAt::Training {
                            episode,
                            stage_episode,
                        },
                        step: acc.tally.steps,
                        message: e.to_string(),
                    })?;
                    self.state.env_error_streak += 1;
                    if self.state.env_error_streak >= MAX_ENV_ERROR_STREAK {
                        fatal = Some(RunError::Env {
                            stage: self.state.stage + 1,
                            task: task.name.clone(),
                            episode: stage_episode,
                            source: e,
                        });
                    }
                    break;
                }
            };
            acc.add_step(step.reward, self.env.success());
            self.add_contributions();
            let t = Instant::now();
            let updates = self
                .agent
                .observe(
                    &self.obs,
                    &self.action,
                    step.reward,
                    &self.next_obs,
                    step.terminated,
                    step.truncated,
                )
                .map_err(agent_err("learning"))?;
            acc.learn_s += t.elapsed().as_secs_f64();
            acc.updates += updates as u64;
            self.actions.extend_from_slice(&self.action);
            std::mem::swap(&mut self.obs, &mut self.next_obs);
            self.state.env_steps += 1;
            if let Some(at) = self.ctx.opts.stop_at {
                if !at.in_evaluation && self.state.env_steps >= at.env_steps {
                    self.ctx.opts.stop.request();
                }
            }
            if self.state.env_steps % 256 == 0 {
                self.bar.set_steps(self.state.env_steps);
            }
            if step.terminated {
                ended = Ended::Terminal;
                break;
            }
            if step.truncated {
                break;
            }
        }
        if ended != Ended::EnvError {
            self.state.env_error_streak = 0;
        }
        let stats = self
            .agent
            .training_stats()
            .map_err(agent_err("training figures"))?;
        let success = acc.success(task.success.reduce);
        let row = EpisodeRow {
            seed: self.seed,
            stage: self.state.stage + 1,
            task: task.name.clone(),
            stage_episode,
            episode,
            env_steps: self.state.env_steps,
            steps: acc.tally.steps,
            episode_return: acc.tally.episode_return,
            success,
            ended,
            components: self.component_sums.clone(),
            updates: acc.updates,
            critic_loss: stats.critic_loss.unwrap_or(f64::NAN),
            actor_loss: stats.actor_loss.unwrap_or(f64::NAN),
            alpha: stats.alpha.unwrap_or(f64::NAN),
            env_s: acc.env_s,
            act_s: acc.act_s,
            learn_s: acc.learn_s,
            wall_s: wall_before + started.elapsed().as_secs_f64(),
            elapsed_s: self.elapsed(),
            start_step: self.ctx.scripted_starts.then_some(start.unwrap_or(0)),
        }
        .record()?;
        self.episodes_log.append(&row)?;
        if let Some(e) = fatal {
            return Err(e);
        }
        self.state.episodes = episode;
        self.episodes_since_checkpoint += 1;
        let fired = self.tracker.record(success, acc.tally.episode_return);
        self.bar.episode_done(success);
        self.describe();
        Ok(EpisodeEnd::Done(fired))
    }

    /// Bring the environment back to where an interrupted episode stopped by replaying its
    /// actions, and check that it really is the same episode.
    fn replay_partial(
        &mut self,
        partial: &PartialEpisode,
        actions: &[f32],
        acc: &mut EpisodeAcc,
        stage_episode: u32,
    ) -> Result<(), RunError> {
        let act_dim = self.ctx.act_dim;
        for a in actions.chunks_exact(act_dim) {
            let step = self
                .env
                .step(a, &mut self.next_obs)
                .map_err(|source| RunError::Resume {
                    dir: self.ctx.dir.checkpoints(self.seed),
                    what: format!(
                    "replaying the interrupted episode {stage_episode} failed at step {}: {source}",
                    acc.tally.steps + 1
                ),
                })?;
            acc.add_step(step.reward, self.env.success());
            self.add_contributions();
            std::mem::swap(&mut self.obs, &mut self.next_obs);
        }
        if acc.tally.episode_return.to_bits() != partial.episode_return.to_bits() {
            return Err(RunError::Resume {
                dir: self.ctx.dir.checkpoints(self.seed),
                what: format!(
                    "replaying the interrupted episode gave return {} after {} steps, the checkpoint says {}: \
                     the environment is not deterministic",
                    acc.tally.episode_return, acc.tally.steps, partial.episode_return
                ),
            });
        }
        Ok(())
    }

    fn eval_due(&self, fired: &Option<Fired>) -> bool {
        let every = self.ctx.plan.evaluation.every_episodes;
        every > 0
            && self.ctx.plan.evaluation.episodes > 0
            && (self.tracker.episodes() % every == 0 || fired.is_some())
    }

    /// What follows a logged episode: evaluation if due, the stage transition if it fired,
    /// a periodic checkpoint. `false`: stopped on request (checkpoint written).
    fn after_episode(&mut self, fired: Option<Fired>) -> Result<bool, RunError> {
        if self.eval_due(&fired) && !self.evaluate()? {
            self.emit(Event::Interrupted {
                episode: self.state.episodes,
                during: InterruptedAt::Evaluation {
                    during: Phase::Evaluation,
                },
            })?;
            self.state.after_episode = Some(AfterEpisode { fired });
            self.checkpoint(CheckpointKind::Interrupt, false)?;
            return Ok(false);
        }
        match fired {
            Some(f) => self.end_stage(f)?,
            None => {
                let due = match self.ctx.opts.checkpoint_every {
                    CheckpointEvery::Episodes(n) => self.episodes_since_checkpoint >= n.max(1),
                    CheckpointEvery::Seconds(s) => {
                        self.last_checkpoint.elapsed().as_secs_f64() >= s
                    }
                };
                if due {
                    self.checkpoint(CheckpointKind::Periodic, false)?;
                }
            }
        }
        Ok(true)
    }

    /// One evaluation round: the policy mean, no learning, the same reset seeds every round.
    /// `false`: stopped on request before it completed (nothing logged).
    fn evaluate(&mut self) -> Result<bool, RunError> {
        let task = self.task();
        let round = self.state.evals + 1;
        let mut records = Vec::new();
        let (mut sum_success, mut sum_return) = (0.0, 0.0);
        let n = self.ctx.plan.evaluation.episodes;
        for j in 0..n {
            let started = Instant::now();
            self.reset(eval_seed(self.seed, j), self.tracker.episodes())?;
            let mut acc = EpisodeAcc::new();
            while acc.tally.steps < task.episode_steps {
                if let Some(at) = self.ctx.opts.stop_at {
                    if at.in_evaluation && self.state.env_steps >= at.env_steps {
                        self.ctx.opts.stop.request();
                    }
                }
                if self.ctx.opts.stop.is_requested() {
                    return Ok(false);
                }
                self.agent
                    .act(&self.obs, ActMode::Deterministic, &mut self.action)
                    .map_err(agent_err("act"))?;
                match self.env.step(&self.action, &mut self.next_obs) {
                    Ok(step) => {
                        acc.add_step(step.reward, self.env.success());
                        std::mem::swap(&mut self.obs, &mut self.next_obs);
                        if step.terminated || step.truncated {
                            break;
                        }
                    }
                    Err(e) => {
                        self.emit(Event::EnvError {
                            during: EnvErrorAt::Evaluation {
                                evaluation: round,
                                eval_episode: j,
                            },
                            step: acc.tally.steps,
                            message: e.to_string(),
                        })?;
                        break;
                    }
                }
            }
            let success = acc.success(task.success.reduce);
            sum_success += success;
            sum_return += acc.tally.episode_return;
            records.extend(
                EvalRow {
                    seed: self.seed,
                    stage: self.state.stage + 1,
                    task: task.name.clone(),
                    stage_episode: self.tracker.episodes(),
                    episode: self.state.episodes,
                    env_steps: self.state.env_steps,
                    eval: round,
                    eval_episode: j,
                    steps: acc.tally.steps,
                    episode_return: acc.tally.episode_return,
                    success,
                    wall_s: started.elapsed().as_secs_f64(),
                }
                .record()?,
            );
        }
        self.evals_log.append(&records)?;
        self.state.evals = round;
        self.emit(Event::Evaluation {
            evaluation: round,
            stage: self.state.stage + 1,
            stage_episode: self.tracker.episodes(),
            episode: self.state.episodes,
            episodes: n,
            mean_success: sum_success / n as f64,
            mean_return: sum_return / n as f64,
        })?;
        Ok(true)
    }

    fn end_stage(&mut self, fired: Fired) -> Result<(), RunError> {
        let k = self.state.stage;
        let task_name = self.stage().task.clone();
        self.emit(Event::Transition {
            stage: k + 1,
            task: task_name.clone(),
            stage_episode: self.tracker.episodes(),
            episode: self.state.episodes,
            env_steps: self.state.env_steps,
            reason: fired.describe(),
            condition: fired,
        })?;
        let weights_dir = self.ctx.dir.stage_weights(self.seed, k + 1, &task_name);
        rundir::create_dir_all(&weights_dir)?;
        self.agent.save_weights(&weights_dir).map_err(|e| {
            RunError::Agent(format!(
                "saving the stage weights to {}: {e}",
                weights_dir.display()
            ))
        })?;
        let digest = self
            .agent
            .weights_digest()
            .map_err(agent_err("weights digest"))?;
        self.emit(Event::StageEnd {
            stage: k + 1,
            task: task_name,
            episodes: self.tracker.episodes(),
            episode: self.state.episodes,
            env_steps: self.state.env_steps,
            weights: self.ctx.dir.relative(&weights_dir),
            weights_digest: digest,
        })?;
        if k + 1 == self.ctx.plan.stages.len() {
            self.state.finished = true;
            return Ok(());
        }
        let next = &self.ctx.plan.stages[k + 1];
        let config = sac_config(&next.params);
        self.agent
            .switch_stage(&config, &next.transfer)
            .map_err(agent_err("switching stage"))?;
        self.env = Self::make_env(self.ctx, k + 1)?;
        self.component_map = Self::component_map(self.ctx, self.env.as_ref());
        self.state.stage = k + 1;
        self.tracker = TransitionTracker::new(&next.transition);
        self.emit_stage_start(Some(true))?;
        self.seed_demonstrations()?;
        self.checkpoint(CheckpointKind::Stage, false)
    }

    /// The stage's demonstrations (`demos N` of its `script`), into the learner's
    /// demonstration buffer before its first training episode. Every step counts in the
    /// seed's `env_steps`; an environment error in one is fatal (a script that cannot run
    /// is a broken set-up, not a bad episode).
    fn seed_demonstrations(&mut self) -> Result<(), RunError> {
        let params = &self.stage().params;
        let (Some(script), n) = (params.script, params.demos) else {
            return Ok(());
        };
        if n == 0 {
            return Ok(());
        }
        let stage = self.state.stage;
        let task = self.task();
        let env_error = |source: EnvError, episode: u32| RunError::Env {
            stage: stage + 1,
            task: task.name.clone(),
            episode,
            source,
        };
        let mut steps = 0u64;
        let mut success = 0.0;
        for j in 0..n {
            self.reset(demo_seed(self.seed, stage, j), 0)?;
            let mut driver =
                ScriptDriver::new(self.env.as_ref(), script).map_err(|e| env_error(e, 0))?;
            let mut acc = EpisodeAcc::new();
            while acc.tally.steps < task.episode_steps {
                let step = driver
                    .step(self.env.as_mut(), &mut self.action, &mut self.next_obs)
                    .map_err(|e| env_error(e, 0))?;
                acc.add_step(step.reward, self.env.success());
                self.agent
                    .observe_demo(
                        &self.obs,
                        &self.action,
                        step.reward,
                        &self.next_obs,
                        step.terminated,
                        step.truncated,
                    )
                    .map_err(agent_err("demonstrations"))?;
                std::mem::swap(&mut self.obs, &mut self.next_obs);
                if step.terminated || step.truncated {
                    break;
                }
            }
            steps += u64::from(acc.tally.steps);
            success += acc.success(task.success.reduce);
        }
        self.state.env_steps += steps;
        self.emit(Event::Demonstrations {
            stage: stage + 1,
            task: task.name.clone(),
            script,
            episodes: n,
            steps,
            env_steps: self.state.env_steps,
            success: success / f64::from(n),
        })?;
        self.bar.set_steps(self.state.env_steps);
        Ok(())
    }

    /// Play the script's first `k` steps of a scripted start (no learning from them); the
    /// episode's own step count goes on from there. The script runs in a world it was
    /// tested in, so an environment error here is fatal, as in the demonstrations.
    fn scripted_prefix(&mut self, k: u32, stage_episode: u32) -> Result<(), RunError> {
        let Some(script) = self.stage().params.script else {
            return Ok(());
        };
        let stage = self.state.stage;
        let task_name = self.task().name.clone();
        let env_error = |source: EnvError| RunError::Env {
            stage: stage + 1,
            task: task_name.clone(),
            episode: stage_episode,
            source,
        };
        let mut driver = ScriptDriver::new(self.env.as_ref(), script).map_err(env_error)?;
        for _ in 0..k {
            driver
                .step(self.env.as_mut(), &mut self.action, &mut self.obs)
                .map_err(env_error)?;
        }
        Ok(())
    }

    /// Where training episode `episode` of the current stage begins: `Some(k)` after `k`
    /// steps of the script (`scripted_starts`), `None` at the reset state.
    fn start_of(&self, episode: u64) -> Option<u32> {
        let share = self
            .stage()
            .params
            .scripted_starts
            .as_ref()
            .map_or(0.0, |s| s.value);
        self.stage().params.script?;
        scripted_start(self.seed, episode, share, self.task().episode_steps)
    }

    /// Write a resume checkpoint of the current state (`with_partial`: the episode in
    /// progress, whose actions are in `self.actions`).
    fn checkpoint(&mut self, kind: CheckpointKind, with_partial: bool) -> Result<(), RunError> {
        self.state.stage_episodes = self.tracker.episodes();
        self.state.recent = self.tracker.recent();
        self.state.elapsed_s = self.elapsed();
        if !with_partial {
            self.state.partial = None;
        }
        let cps = self.ctx.dir.checkpoints(self.seed);
        self.emit(Event::Checkpoint {
            kind,
            path: self.ctx.dir.relative(&rundir::latest_dir(&cps)),
            stage: self.state.stage + 1,
            episode: self.state.episodes,
            env_steps: self.state.env_steps,
            partial_steps: self.state.partial.as_ref().map(|p| p.steps),
        })?;
        for log in [&self.episodes_log, &self.evals_log, &self.events.log] {
            log.sync()?;
        }
        self.state.logs = LogLengths {
            episodes: self.episodes_log.len(),
            evals: self.evals_log.len(),
            events: self.events.log.len(),
        };
        let agent = if self.state.finished {
            None
        } else {
            Some(self.agent.as_ref())
        };
        checkpoint::save(&cps, &self.state, agent, &self.actions)?;
        self.last_checkpoint = Instant::now();
        self.episodes_since_checkpoint = 0;
        Ok(())
    }
}
