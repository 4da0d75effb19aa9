//! `kcacc sim`: one episode of a plan task in the built-in simulator with a fixed policy:
//! scripted, random, zero, or a trained one from a run's weights file.

use super::Outcome;
use clap::ValueEnum;
use kcac::render::front::{sim_episode, SimRequest};
use kcac::run::rollout;
use kcac::sim::ScriptGoal;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Policy {
    /// Inverse-kinematics script doing `--script`'s job (default: grasp block_2, lift it,
    /// put it on block_1).
    Scripted,
    /// The same script through the scene's action mode: the 9 numbers in [-1, 1] a
    /// learner of that mode emits (what `demos` and `scripted_starts` use).
    ScriptedActions,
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
    rollout::weights_file(std::path::Path::new(s))
        .map(PolicyArg::Weights)
        .ok_or_else(|| {
            format!(
                "`{s}` is neither scripted, random, zero nor a weights file (a stage's \
                 `{}` or its checkpoint directory)",
                kcac::run::backends::STAGE_WEIGHTS
            )
        })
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
    let label = match &args.policy {
        PolicyArg::Named(p) => p
            .to_possible_value()
            .map_or_else(String::new, |v| v.get_name().to_string()),
        PolicyArg::Weights(path) => path.display().to_string(),
    };
    let request = SimRequest {
        task: &args.task,
        policy: &policy(&args.policy, args.script),
        policy_label: &label,
        seed: args.seed,
        steps: args.steps,
        trace: args.trace.as_deref(),
        render: args.render.as_deref(),
    };
    let episode = sim_episode(&plan, &request)?;
    print!("{}", episode.text);
    if let Some(r) = episode.rendered {
        let (gif, frames, bytes) = (r.gif.display(), r.frames, r.gif_bytes);
        eprintln!("kcacc sim: wrote {gif} ({frames} frames, {bytes} bytes)");
    }
    Ok(())
}

/// The library's policy for the command line's.
pub fn policy(arg: &PolicyArg, script: Script) -> rollout::Policy {
    let goal = match script {
        Script::Grasp => ScriptGoal::Grasp,
        Script::Lift => ScriptGoal::Lift,
        Script::Stack => ScriptGoal::Stack,
    };
    match arg {
        PolicyArg::Named(Policy::Scripted) => rollout::Policy::Scripted(goal),
        PolicyArg::Named(Policy::ScriptedActions) => rollout::Policy::ScriptedActions(goal),
        PolicyArg::Named(Policy::Random) => rollout::Policy::Random,
        PolicyArg::Named(Policy::Zero) => rollout::Policy::Zero,
        PolicyArg::Named(Policy::Hold) => rollout::Policy::Hold,
        PolicyArg::Weights(path) => rollout::Policy::Weights(path.clone()),
    }
}
