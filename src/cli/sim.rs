//! `kcacc sim`: one episode of a plan task in the built-in simulator with a fixed policy:
//! scripted, random, zero, or a trained one from a run's weights file.

use clap::ValueEnum;
use kcac::env::Env;
use kcac::reward::overlap_fraction;
use kcac::rl::{ActMode, Sac};
use kcac::run::task_env::TaskEnv;
use kcac::sim::scripted::ScriptParams;
use kcac::sim::{ScriptGoal, ScriptedController};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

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

fn parse_policy(s: &str) -> Result<PolicyArg, String> {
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
    /// Write one JSON line per control step to this file.
    #[arg(long)]
    pub trace: Option<PathBuf>,
}

pub fn run(args: Args) -> ExitCode {
    let plan = match super::plan::plan_source(&args.file, args.curriculum.as_deref()) {
        Ok(p) => p,
        Err(f) => return super::finish(Err(f)),
    };
    let mut env = match TaskEnv::new(&plan, &args.task) {
        Ok(env) => env,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    match episode(&mut env, &args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// What chooses the episode's actions.
enum Actor {
    Scripted(ScriptedController),
    /// The `joint_positions` action of the reset pose.
    Hold(Vec<f32>),
    /// A stream of its own, so the actions do not depend on how many draws the reset made.
    Random(ChaCha8Rng),
    Zero,
    /// A trained policy's mean action.
    Learned(Sac),
}

impl Actor {
    /// The actor for `policy`, after `env` was reset.
    fn new(policy: &PolicyArg, env: &TaskEnv, args: &Args) -> Result<Actor, String> {
        let seed = args.seed;
        Ok(match policy {
            PolicyArg::Named(Policy::Scripted) => {
                let goal = match args.script {
                    Script::Grasp => ScriptGoal::Grasp,
                    Script::Lift => ScriptGoal::Lift,
                    Script::Stack => ScriptGoal::Stack,
                };
                Actor::Scripted(ScriptedController::new(
                    ScriptParams {
                        goal,
                        ..Default::default()
                    },
                    env.control_dt(),
                ))
            }
            PolicyArg::Named(Policy::Hold) => {
                let mut a = vec![0.0; env.action_dim()];
                kcac::sim::action::joint_position_action(env.world().joint_targets(), &mut a);
                Actor::Hold(a)
            }
            PolicyArg::Named(Policy::Random) => {
                Actor::Random(ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_0f_a11_ac7))
            }
            PolicyArg::Named(Policy::Zero) => Actor::Zero,
            PolicyArg::Weights(path) => {
                let sac = Sac::from_weights(path, &candle_core::Device::Cpu)
                    .map_err(|e| format!("cannot use the policy {}: {e}", path.display()))?;
                if (sac.obs_dim(), sac.act_dim()) != (env.observation_dim(), env.action_dim()) {
                    return Err(format!(
                        "the policy {} was trained for {} observations and {} actions, this task has {} and {}",
                        path.display(),
                        sac.obs_dim(),
                        sac.act_dim(),
                        env.observation_dim(),
                        env.action_dim()
                    ));
                }
                Actor::Learned(sac)
            }
        })
    }

    fn act(&mut self, env: &TaskEnv, obs: &[f32], action: &mut [f32]) -> Result<(), String> {
        match self {
            Actor::Scripted(c) => c.act(env.observables(), action),
            Actor::Hold(a) => action.copy_from_slice(a),
            Actor::Random(rng) => action
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..=1.0)),
            Actor::Zero => action.fill(0.0),
            Actor::Learned(sac) => sac
                .act(obs, ActMode::Deterministic, action)
                .map_err(|e| format!("the policy failed: {e}"))?,
        }
        Ok(())
    }

    /// Whether the actions are the benchmark's joint positions whatever the plan's mode.
    fn commands_joints(&self) -> bool {
        matches!(self, Actor::Scripted(_) | Actor::Hold(_))
    }

    /// The scripted controller's phase (None for the other actors).
    fn phase(&self) -> Option<kcac::sim::scripted::Phase> {
        match self {
            Actor::Scripted(c) => Some(c.phase()),
            _ => None,
        }
    }
}

fn episode(env: &mut TaskEnv, args: &Args) -> Result<(), String> {
    let mut trace = match &args.trace {
        Some(path) => Some(std::io::BufWriter::new(
            std::fs::File::create(path)
                .map_err(|e| format!("cannot create {}: {e}", path.display()))?,
        )),
        None => None,
    };
    let steps = args
        .steps
        .unwrap_or(env.episode_steps())
        .min(env.episode_steps());
    let mut obs = vec![0.0f32; env.observation_dim()];
    let mut action = vec![0.0f32; env.action_dim()];
    env.reset(args.seed, &mut obs).map_err(|e| e.to_string())?;
    let mut actor = Actor::new(&args.policy, env, args)?;
    let names: Vec<String> = env.component_names().to_vec();
    let mut sums = vec![0.0; names.len()];
    let mut total = 0.0;
    let mut taken = 0;
    for _ in 0..steps {
        actor
            .act(env, &obs, &mut action)
            .map_err(|e| format!("step {}: {e}", taken + 1))?;
        let step = if actor.commands_joints() {
            env.step_joint_positions(&action, &mut obs)
        } else {
            env.step(&action, &mut obs)
        }
        .map_err(|e| format!("step {}: {e}", taken + 1))?;
        taken += 1;
        total += step.reward;
        for (s, c) in sums.iter_mut().zip(env.contributions()) {
            *s += c;
        }
        if let Some(w) = trace.as_mut() {
            let o = env.observables();
            let contributions: serde_json::Map<String, serde_json::Value> = names
                .iter()
                .zip(env.contributions())
                .map(|(n, c)| (n.clone(), serde_json::json!(c)))
                .collect();
            let line = serde_json::json!({
                "step": taken,
                "time": o.time,
                "action": action,
                "reward": step.reward,
                "contributions": contributions,
                "success": env.success(),
                "tips": o.tips,
                "joint_positions": o.joint_positions,
                "block_1": o.blocks[0].position,
                "block_2": o.blocks[1].position,
                "phase": actor.phase().map(|p| format!("{p:?}")).unwrap_or_default(),
            });
            writeln!(w, "{line}").map_err(|e| format!("writing the trace: {e}"))?;
        }
        if step.truncated || step.terminated {
            break;
        }
    }
    if let Some(mut w) = trace {
        w.flush().map_err(|e| format!("writing the trace: {e}"))?;
    }
    let o = env.observables();
    println!(
        "task {}  policy {}  seed {}  steps {taken}  ({:.2} s simulated)",
        env.task_name(),
        match &args.policy {
            PolicyArg::Named(p) => p
                .to_possible_value()
                .map_or_else(String::new, |v| v.get_name().to_string()),
            PolicyArg::Weights(path) => path.display().to_string(),
        },
        args.seed,
        o.time
    );
    println!("reward per component (episode sum):");
    let width = names.iter().map(|n| n.len()).max().unwrap_or(0).max(6);
    for (n, s) in names.iter().zip(&sums) {
        println!("  {n:<width$}  {s:>12.6}");
    }
    println!("  {:<width$}  {total:>12.6}", "return");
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
    if let Some(phase) = actor.phase() {
        println!("scripted phase at the end: {phase:?}");
    }
    Ok(())
}
