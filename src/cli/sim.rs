//! `kcacc sim`: one episode of a plan task in the built-in simulator with a fixed policy:
//! scripted, random, zero, or a trained one from a run's weights file.

use super::{Exit, Failure, Outcome};
use clap::ValueEnum;
use kcac::render::{self, Outputs, RenderOptions};
use kcac::reward::overlap_fraction;
use kcac::run::rollout::{self, RolloutError};
use kcac::run::task_env::TaskEnv;
use kcac::run::trace::{TraceError, TraceRecord, TraceWriter};
use kcac::sim::ScriptGoal;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Policy {
    /// Inverse-kinematics script doing `--script`'s job (default: grasp block_2, lift it,
    /// put it on block_1).
    Scripted,
    /// Uniform random actions in [-1, 1] (seeded).
    Random,
    /// The all-zero action (in `joint_positions` mode: every joint at the middle of its
    /// range; in the delta modes: stay where it is).
    Zero,
    /// Keep the joint targets of the reset pose: a robot that does nothing.
    Hold,
}

/// `--script`: the scripted controller's job.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Script {
    /// Close a pinch around block_2 and hold it.
    Grasp,
    /// Grasp block_2, lift it to goal_2 and hold it there.
    Lift,
    /// Grasp, lift, carry block_2 over block_1 and put it down.
    Stack,
}

/// `--policy`: a named policy or a trained policy's weights.
#[derive(Clone, Debug, PartialEq)]
pub enum PolicyArg {
    Named(Policy),
    /// A `weights.safetensors` written at a stage's end, or the stage checkpoint directory
    /// holding one; the policy's mean action is used.
    Weights(PathBuf),
}

pub fn parse_policy(s: &str) -> Result<PolicyArg, String> {
    if let Ok(p) = Policy::from_str(s, true) {
        return Ok(PolicyArg::Named(p));
    }
    let path = PathBuf::from(s);
    let file = if path.is_dir() {
        path.join(kcac::run::backends::STAGE_WEIGHTS)
    } else {
        path
    };
    if file.is_file() {
        Ok(PolicyArg::Weights(file))
    } else {
        Err(format!(
            "`{s}` is neither scripted, random, zero nor a weights file (a stage's \
             `{}` or its checkpoint directory)",
            kcac::run::backends::STAGE_WEIGHTS
        ))
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// A plan (.json, from `kcacc plan`) or a curriculum file (.kcac).
    pub file: PathBuf,
    /// The task to run.
    #[arg(long)]
    pub task: String,
    /// For a .kcac file with several curricula: which one (tasks are the same in all).
    #[arg(long, short = 'c')]
    pub curriculum: Option<String>,
    /// scripted | random | zero | hold, or a trained policy: a stage's weights file
    /// (`RUN/seed_S/checkpoints/stage_K_TASK/weights.safetensors`) or its directory.
    #[arg(long, default_value = "scripted", value_parser = parse_policy, value_name = "POLICY|PATH")]
    pub policy: PolicyArg,
    /// The scripted policy's job.
    #[arg(long, value_enum, default_value = "stack")]
    pub script: Script,
    /// Control steps to run (default and maximum: the task's episode length).
    #[arg(long)]
    pub steps: Option<u32>,
    /// Reset seed (placement jitter; the random policy's actions).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write one JSON line per control step to this file (docs/render.md: the trace).
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Also draw the episode as an animated GIF here (as `kcacc render` does).
    #[arg(long, value_name = "OUT.gif")]
    pub render: Option<PathBuf>,
}

pub fn run(args: Args) -> Outcome {
    let plan = super::plan::plan_source(&args.file, args.curriculum.as_deref())?;
    let mut env = TaskEnv::new(&plan, &args.task).map_err(Failure::findings)?;
    episode(&mut env, &args)
}

/// The library's policy for the command line's.
pub fn policy(arg: &PolicyArg, script: Script) -> rollout::Policy {
    match arg {
        PolicyArg::Named(Policy::Scripted) => rollout::Policy::Scripted(match script {
            Script::Grasp => ScriptGoal::Grasp,
            Script::Lift => ScriptGoal::Lift,
            Script::Stack => ScriptGoal::Stack,
        }),
        PolicyArg::Named(Policy::Random) => rollout::Policy::Random,
        PolicyArg::Named(Policy::Zero) => rollout::Policy::Zero,
        PolicyArg::Named(Policy::Hold) => rollout::Policy::Hold,
        PolicyArg::Weights(path) => rollout::Policy::Weights(path.clone()),
    }
}

fn trace_error(e: TraceError) -> Failure {
    Failure::new(Exit::usage_or_findings(e.is_io()), e)
}

fn render_error(e: render::front::RenderError) -> Failure {
    Failure::new(Exit::usage_or_findings(e.is_usage_or_io()), e)
}

fn episode(env: &mut TaskEnv, args: &Args) -> Outcome {
    if let Some(out) = &args.render {
        render::front::check_output(out).map_err(render_error)?;
    }
    let mut trace = match &args.trace {
        Some(path) => Some(TraceWriter::create(path).map_err(trace_error)?),
        None => None,
    };
    let planned = args
        .steps
        .unwrap_or(env.episode_steps())
        .min(env.episode_steps());
    let mut recorded: Vec<TraceRecord> = Vec::new();
    let keep = args.render.is_some();
    let summary = rollout::rollout(
        env,
        &policy(&args.policy, args.script),
        args.seed,
        args.steps,
        |info| {
            if trace.is_none() && !keep {
                return Ok(());
            }
            let record = TraceRecord::of_step(info, planned);
            if let Some(w) = trace.as_mut() {
                w.write(&record).map_err(|e| e.to_string())?;
            }
            if keep {
                recorded.push(record);
            }
            Ok(())
        },
    )
    .map_err(|e| {
        let usage_or_io = matches!(&e, RolloutError::Consumer(_));
        Failure::new(Exit::usage_or_findings(usage_or_io), e)
    })?;
    if let Some(w) = trace {
        w.finish().map_err(trace_error)?;
    }
    let names: Vec<String> = env.component_names().to_vec();
    let o = env.observables();
    println!(
        "task {}  policy {}  seed {}  steps {}  ({:.2} s simulated)",
        env.task_name(),
        match &args.policy {
            PolicyArg::Named(p) => p
                .to_possible_value()
                .map_or_else(String::new, |v| v.get_name().to_string()),
            PolicyArg::Weights(path) => path.display().to_string(),
        },
        args.seed,
        summary.steps,
        o.time
    );
    println!("reward per component (episode sum):");
    let width = names.iter().map(|n| n.len()).max().unwrap_or(0).max(6);
    for (n, s) in names.iter().zip(&summary.component_sums) {
        println!("  {n:<width$}  {s:>12.6}");
    }
    println!("  {:<width$}  {:>12.6}", "return", summary.episode_return);
    println!("final success {:.4}", env.success());
    println!(
        "final overlap  block_1/goal_1 {:.4}  block_2/goal_2 {:.4}",
        overlap_fraction(&o.blocks[0], &o.goals[0]),
        overlap_fraction(&o.blocks[1], &o.goals[1])
    );
    let p = |v: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2]);
    println!(
        "final block_1 {}  block_2 {}",
        p(o.blocks[0].position),
        p(o.blocks[1].position)
    );
    if let Some(phase) = summary.final_phase {
        println!("scripted phase at the end: {phase:?}");
    }
    if let Some(out) = &args.render {
        let outputs = Outputs {
            gif: out.clone(),
            frames: None,
        };
        let r = render::write_records(&recorded, &outputs, &RenderOptions::default())
            .map_err(render_error)?;
        eprintln!(
            "kcacc sim: wrote {} ({} frames, {} bytes)",
            r.gif.display(),
            r.frames,
            r.gif_bytes
        );
    }
    Ok(())
}
