//! `kcacc run FILE|PLAN|RUN_DIR`: train a curriculum, every stage and seed, into a run
//! directory; Ctrl-C checkpoints and stops, `--resume` continues.

use super::{Exit, Failure, Outcome};
use kcac::plan::{Plan, RunnablePlan};
use kcac::run::backends::{self, SacAgent};
use kcac::run::{
    self, Agent, AgentError, CheckpointEvery, Progress, RunOptions, SeedOutcome, StopAt, StopFlag,
};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// A curriculum file (.kcac), a plan (.json, from `kcacc plan`), or a run directory to
    /// continue (with --resume; its plan.json is used).
    pub file: PathBuf,
    /// Which curriculum of the file (needed when it defines several).
    #[arg(long, short = 'c', value_name = "NAME")]
    pub curriculum: Option<String>,
    /// Run seeds 0..N instead of the plan's seeds.
    #[arg(long, value_name = "N", conflicts_with = "seed")]
    pub seeds: Option<u64>,
    /// Run only this seed.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// The run directory [default: runs/<curriculum>, or FILE when it is a run directory].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seeds trained at once, one thread each [default: one per core, at most one per seed].
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// Continue the run in --out from its checkpoints (starts it if there is none yet).
    #[arg(long)]
    pub resume: bool,
    /// Replace whatever run --out holds.
    #[arg(long)]
    pub force: bool,
    /// Where the learner computes.
    #[arg(long, value_enum, default_value_t = DeviceArg::Cpu)]
    pub device: DeviceArg,
    /// Checkpoint every N episodes (`20`) or every so many minutes (`5m`), besides stage ends
    /// and interruptions.
    #[arg(long, value_name = "N|Mm", default_value = "5m", value_parser = parse_every)]
    pub checkpoint_every: CheckpointEvery,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
    /// Behave as if interrupted once a seed reaches this many environment steps (testing).
    #[arg(long, hide = true, value_name = "STEPS")]
    pub stop_after_steps: Option<u64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DeviceArg {
    Cpu,
    Cuda,
}

fn parse_every(s: &str) -> Result<CheckpointEvery, String> {
    let bad = || format!("`{s}`: expected a number of episodes (`20`) or minutes (`5m`)");
    if let Some(m) = s.strip_suffix('m') {
        let minutes: f64 = m.trim().parse().map_err(|_| bad())?;
        if !(minutes > 0.0 && minutes.is_finite()) {
            return Err(bad());
        }
        Ok(CheckpointEvery::Seconds(minutes * 60.0))
    } else {
        let n: u32 = s.trim().parse().map_err(|_| bad())?;
        if n == 0 {
            return Err(bad());
        }
        Ok(CheckpointEvery::Episodes(n))
    }
}

/// The plan to run and, when FILE is a run directory, that directory.
fn load_input(args: &Args) -> Result<(Plan, Option<PathBuf>), Failure> {
    let (path, run_dir) = if args.file.is_dir() {
        let plan = args.file.join(run::PLAN_JSON);
        if !plan.exists() {
            return Err(Failure::usage(format!(
                "{} is a directory without a plan.json (not a kcacc run directory)",
                args.file.display()
            )));
        }
        (plan, Some(args.file.clone()))
    } else {
        (args.file.clone(), None)
    };
    let plan = super::plan::plan_source(&path, args.curriculum.as_deref())?;
    Ok((plan, run_dir))
}

pub fn run(args: Args) -> Outcome {
    let (mut plan, run_dir) = load_input(&args)?;
    if let Some(n) = args.seeds {
        plan.seeds = (0..n).collect();
    }
    if let Some(s) = args.seed {
        plan.seeds = vec![s];
    }
    let out = args
        .out
        .clone()
        .or(run_dir)
        .unwrap_or_else(|| Path::new("runs").join(&plan.curriculum));
    let device = backends::device(match args.device {
        DeviceArg::Cpu => "cpu",
        DeviceArg::Cuda => "cuda",
    })
    .map_err(Failure::usage)?;
    let stop = StopFlag::new();
    if let Err(e) = stop.install_signal_handler() {
        eprintln!("warning: cannot catch Ctrl-C ({e}); an interrupt will lose the current episode");
    }
    let progress = if args.quiet {
        Progress::hidden()
    } else {
        Progress::auto()
    };
    let opts = RunOptions {
        out: out.clone(),
        jobs: args.jobs.unwrap_or(0),
        resume: args.resume,
        force: args.force,
        checkpoint_every: args.checkpoint_every,
        stop,
        stop_at: args.stop_after_steps.map(|env_steps| StopAt {
            env_steps,
            in_evaluation: false,
        }),
        progress: progress.clone(),
    };
    let agents = move |obs: usize,
                       act: usize,
                       config: &kcac::rl::SacConfig,
                       seed: u64|
          -> Result<Box<dyn Agent>, AgentError> {
        Ok(Box::new(SacAgent::new(obs, act, config, seed, &device)?))
    };
    let stages: Vec<&str> = plan.stages.iter().map(|s| s.task.as_str()).collect();
    if !args.quiet {
        eprintln!(
            "kcacc run: curriculum `{}` ({}), seeds {:?} -> {}",
            plan.curriculum,
            stages.join(" → "),
            plan.seeds,
            out.display()
        );
    }
    let plan = RunnablePlan::new(plan).map_err(|e| Failure::findings(run::RunError::from(e)))?;
    let summary = run::run(&plan, &agents, &backends::task_env, &opts).map_err(|e| {
        let code = match e {
            run::RunError::EnvSetup { .. } | run::RunError::Plan(_) => Exit::Findings,
            _ => Exit::Usage,
        };
        Failure::new(code, e)
    })?;
    let mut failed = false;
    for (seed, outcome) in &summary.seeds {
        let line = match outcome {
            SeedOutcome::Finished { episodes, env_steps, elapsed_s } => format!(
                "seed {seed}: finished, {episodes} episodes, {env_steps} env steps, {}",
                kcac::report::duration(*elapsed_s)
            ),
            SeedOutcome::AlreadyFinished => format!("seed {seed}: already finished"),
            SeedOutcome::Interrupted { episodes, env_steps } => format!(
                "seed {seed}: interrupted after {episodes} episodes ({env_steps} env steps), checkpoint written"
            ),
            SeedOutcome::NotStarted => format!("seed {seed}: not started"),
            SeedOutcome::Failed(e) => {
                failed = true;
                match previous_checkpoint_hint(e) {
                    Some(help) => format!("seed {seed}: FAILED: {e}\n  help: {help}"),
                    None => format!("seed {seed}: FAILED: {e}"),
                }
            }
        };
        progress.println(&line);
    }
    let dir = shell_word(&out.display().to_string());
    if failed {
        eprintln!(
            "kcacc run: once the error above is dealt with, `kcacc run {dir} --resume` continues \
             the seeds that did not finish (`--force` starts the run over)"
        );
    } else if summary.interrupted() {
        eprintln!("kcacc run: to continue: kcacc run {dir} --resume");
    }
    if failed {
        Err(Failure::said(Exit::Findings))
    } else if summary.interrupted() {
        Err(Failure::said(Exit::Interrupted))
    } else {
        eprintln!(
            "kcacc run: done; logs in {} (plots: kcacc report {dir})",
            out.display()
        );
        Ok(())
    }
}

/// When the newest checkpoint cannot be used but the one before it is there, how to resume
/// from that one (kcacc never drops a checkpoint by itself: the user decides).
fn previous_checkpoint_hint(e: &run::RunError) -> Option<String> {
    let run::RunError::Resume { dir, .. } = e else {
        return None;
    };
    let (latest, previous) = (run::latest_dir(dir), run::previous_dir(dir));
    if !latest.exists() || !previous.join(run::STATE_JSON).is_file() {
        return None;
    }
    let latest = shell_word(&latest.display().to_string());
    Some(format!(
        "the checkpoint before it is in {}; to resume from that one, move the newest aside \
         (`mv {latest} {latest}.bad`) and run --resume again: the logs are cut back to it and \
         the episodes after it are trained again, identically",
        previous.display()
    ))
}

/// Quote a path for a shell command line when it needs it.
fn shell_word(s: &str) -> String {
    shlex::try_quote(s).map_or_else(|_| s.to_string(), |q| q.into_owned())
}
