//! `kcacc run FILE|PLAN|RUN_DIR`: train a curriculum, every stage and seed, into a run
//! directory; Ctrl-C checkpoints and stops, `--resume` continues.

use super::{Exit, Failure, Outcome};
use kcac::plan::RunnablePlan;
use kcac::run::backends::{self, SacAgent};
use kcac::run::{
    self, Agent, AgentError, CheckpointEvery, Ending, Progress, RunDir, RunOptions, StopAt,
    StopFlag,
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
    #[arg(long, value_name = "N|Mm", default_value = "5m", value_parser = str::parse::<CheckpointEvery>)]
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

pub fn run(args: Args) -> Outcome {
    let (plan_path, run_dir) = RunDir::of_input(&args.file).map_err(Failure::usage)?;
    let mut plan = super::plan::plan_source(&plan_path, args.curriculum.as_deref())?;
    if let Some(n) = args.seeds {
        plan.seeds = (0..n).collect();
    }
    if let Some(s) = args.seed {
        plan.seeds = vec![s];
    }
    let out = (args.out.clone())
        .or(run_dir.map(|d| d.root().to_path_buf()))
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
    if !args.quiet {
        let stages: Vec<&str> = plan.stages.iter().map(|s| s.task.as_str()).collect();
        eprintln!(
            "kcacc run: curriculum `{}` ({}), seeds {:?} -> {}",
            plan.curriculum,
            stages.join(" → "),
            plan.seeds,
            out.display()
        );
    }
    let plan = RunnablePlan::new(plan).map_err(run::RunError::from)?;
    let summary = run::run(&plan, &agents, &backends::task_env, &opts)?;
    for line in summary.seed_lines() {
        progress.println(&line);
    }
    eprintln!("{}", summary.closing_line(&out));
    match summary.ending() {
        Ending::Done => Ok(()),
        Ending::Interrupted => Err(Failure::said(Exit::Interrupted)),
        Ending::Failed => Err(Failure::said(Exit::Findings)),
    }
}
