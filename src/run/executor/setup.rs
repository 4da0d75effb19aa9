//! A seed's start: from scratch (its logs created, the seed's first events, the first
//! stage's demonstrations, a start checkpoint) or continued from its checkpoint (everything
//! checked before anything changes, the logs cut back to the checkpoint's lengths).

use super::{agent_err, Ctx, Worker};
use crate::run::agent::{Agent, TrainingEnv};
use crate::run::checkpoint::{self, LogLengths, SeedState, CHECKPOINT_FORMAT};
use crate::run::error::RunError;
use crate::run::params::sac_config;
use crate::run::transition::TransitionTracker;
use crate::rundir::{self, AppendLog, CheckpointKind, Event, Events};
use std::fs;
use std::time::Instant;

impl<'a> Worker<'a> {
    /// Start a seed, or continue it from its checkpoint. `None`: it had already finished.
    pub(super) fn start(ctx: &'a Ctx<'a>, seed: u64) -> Result<Option<Worker<'a>>, RunError> {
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

    /// The worker of `state`, with the environment of the state's stage.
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

    /// The environment of stage `stage` (0-based).
    pub(super) fn make_env(ctx: &Ctx<'_>, stage: usize) -> Result<Box<dyn TrainingEnv>, RunError> {
        let task = ctx.stage_tasks[stage];
        (ctx.envs)(ctx.plan, task).map_err(|source| RunError::EnvSetup {
            stage: stage + 1,
            task: task.name.clone(),
            source,
        })
    }

    /// The environment's component index → the plan's basis index.
    pub(super) fn component_map(ctx: &Ctx<'_>, env: &dyn TrainingEnv) -> Vec<usize> {
        // preflight checked that every name is in the basis.
        env.component_names()
            .iter()
            .map(|n| ctx.plan.basis.iter().position(|b| b == n).unwrap_or(0))
            .collect()
    }

    /// A seed from scratch: its directory and logs, the learner, the `seed_start` and first
    /// `stage_start` events, the first stage's demonstrations and a start checkpoint.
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

    /// A seed continued from its newest complete checkpoint (the logs checked, then cut back
    /// to the checkpoint's lengths; an interrupted episode set to be replayed). `None`: it had
    /// already finished.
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
}
