//! End-to-end training throughput of `kcacc run`, and where the time goes.
//!
//! ```text
//! cargo run --release --example bench_run [-- [FILE.kcac|PLAN.json] [--curriculum NAME]
//!     [--steps N] [--paper]]
//! ```
//!
//! For the first stage of the plan (default: `curricula/quickstart.kcac`), measured in one
//! sitting on one thread:
//!
//! 1. **sim**: the task environment alone (random actions): physics + observation + reward;
//! 2. **reward**: the task's reward program alone, evaluated on recorded snapshots;
//! 3. **bare loop**: environment + SAC (act, observe, gradient updates) in a hand-written
//!    loop, with the time split between environment, acting and learning;
//! 4. **executor**: the same stage through `run::run` (logs, evaluations, checkpoints).
//!
//! Figures are printed as ratios against (1), measured in the same run. `--paper` replaces
//! the stage's learner with the paper's network sizes (Table 2, lr_1e-4: [256, 256],
//! batch 1024, one update per step).

use candle_core::Device;
use kcac::env::Env;
use kcac::plan::{plan_from_path, Plan, RunnablePlan, Transition};
use kcac::reward::{Frames, Observables, RewardProgram};
use kcac::rl::SacConfig;
use kcac::run::backends::{task_env, SacAgent};
use kcac::run::task_env::TaskEnv;
use kcac::run::{self, ActMode, Agent, AgentError, CheckpointEvery, RunOptions};
use rand::{Rng, SeedableRng};
use std::path::PathBuf;
use std::time::Instant;

struct Cli {
    file: PathBuf,
    curriculum: Option<String>,
    steps: u64,
    paper: bool,
}

fn cli() -> Cli {
    let mut c = Cli {
        file: "curricula/quickstart.kcac".into(),
        curriculum: None,
        steps: 3000,
        paper: false,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--curriculum" => c.curriculum = args.next(),
            "--steps" => c.steps = args.next().and_then(|s| s.parse().ok()).expect("--steps N"),
            "--paper" => c.paper = true,
            "--bench" => {} // passed by `cargo bench`-style runners
            other => c.file = other.into(),
        }
    }
    c
}

fn paper_config(base: &SacConfig) -> SacConfig {
    SacConfig {
        learning_rate: 1e-4,
        tau: 1e-3,
        gamma: 0.95,
        batch_size: 1024,
        hidden: vec![256, 256],
        ..base.clone()
    }
}

fn main() {
    let cli = cli();
    let mut plan: Plan = plan_from_path(&cli.file, cli.curriculum.as_deref()).unwrap_or_else(|e| {
        eprintln!("{}: {e}", cli.file.display());
        std::process::exit(2)
    });
    let stage = plan.stages[0].clone();
    let task = plan
        .tasks
        .iter()
        .find(|t| t.name == stage.task)
        .unwrap()
        .clone();
    let mut config = run::sac_config(&stage.params);
    if cli.paper {
        config = paper_config(&config);
    }
    // Learning from the first step on, so that every measured step includes its update.
    config.learning_starts = config.batch_size;
    let warmup = config.learning_starts as u64;
    let steps = cli.steps;
    println!(
        "bench_run: {} stage 1 `{}` ({} steps/episode), hidden {:?}, batch {}, about {} steps",
        plan.curriculum,
        task.name,
        task.episode_steps,
        config.hidden,
        config.batch_size,
        warmup + steps
    );

    // 1. The environment alone.
    let mut env = TaskEnv::new(&plan, &task.name).expect("task env");
    let (od, ad) = (env.observation_dim(), env.action_dim());
    let mut obs = vec![0f32; od];
    let mut action = vec![0f32; ad];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut snapshots: Vec<(Observables, Observables, Observables)> = Vec::new();
    let mut episode = 0u64;
    env.reset(episode, &mut obs).unwrap();
    let mut prev = *env.observables();
    let t = Instant::now();
    for i in 0..steps {
        action
            .iter_mut()
            .for_each(|a| *a = rng.random_range(-1.0..1.0));
        let s = env.step(&action, &mut obs).unwrap();
        if i % 7 == 0 {
            snapshots.push((*env.observables(), prev, *env.initial_observables()));
        }
        prev = *env.observables();
        if s.truncated || s.terminated {
            episode += 1;
            env.reset(episode, &mut obs).unwrap();
            prev = *env.observables();
        }
    }
    let sim_s = t.elapsed().as_secs_f64() / steps as f64;

    // 2. The reward program alone.
    let components: Vec<(String, kcac::reward::Expr)> = plan
        .components
        .iter()
        .map(|c| (c.name.clone(), c.expr.clone()))
        .collect();
    let program = RewardProgram::new(&components, &task.reward, task.reward_scale).unwrap();
    let mut contributions = vec![0.0; program.component_names().len()];
    let reps = 200;
    let t = Instant::now();
    let mut sink = 0.0;
    for _ in 0..reps {
        for (now, prev, init) in &snapshots {
            sink += program
                .eval(
                    Frames {
                        now,
                        prev: Some(prev),
                        init,
                    },
                    &mut contributions,
                )
                .unwrap();
        }
    }
    let reward_s = t.elapsed().as_secs_f64() / (reps * snapshots.len()) as f64;
    std::hint::black_box(sink);

    // 3. Environment + learner in a bare loop doing exactly the executor's work: the same
    //    episodes, reset seeds, learner configuration and seed.
    let episodes = ((warmup + steps) as f64 / task.episode_steps as f64).ceil() as u32;
    let total_steps = episodes as u64 * task.episode_steps as u64;
    let mut agent = SacAgent::new(od, ad, &config, 0, &Device::Cpu).unwrap();
    let mut next = vec![0f32; od];
    let (mut env_t, mut act_t, mut learn_t) = (0.0, 0.0, 0.0);
    let t_loop = Instant::now();
    for ep in 1..=episodes as u64 {
        env.reset(run::episode_seed(0, ep), &mut obs).unwrap();
        for _ in 0..task.episode_steps {
            let t = Instant::now();
            agent.act(&obs, ActMode::Explore, &mut action).unwrap();
            act_t += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let s = env.step(&action, &mut next).unwrap();
            env_t += t.elapsed().as_secs_f64();
            let t = Instant::now();
            agent
                .observe(&obs, &action, s.reward, &next, s.terminated, s.truncated)
                .unwrap();
            learn_t += t.elapsed().as_secs_f64();
            std::mem::swap(&mut obs, &mut next);
        }
    }
    let loop_wall = t_loop.elapsed().as_secs_f64();
    let loop_s = loop_wall / total_steps as f64;

    // 4. The executor on the same stage.
    let mut one = plan.clone();
    one.stages.truncate(1);
    one.stages[0].transition = Transition::Episodes { episodes };
    one.stages[0].max_episodes = episodes;
    one.stages[0].max_steps = total_steps;
    one.seeds = vec![0];
    one.evaluation.every_episodes = 0;
    plan = one;
    let dir = std::env::temp_dir().join(format!("kcac-bench-run-{}", std::process::id()));
    let mut opts = RunOptions::new(&dir);
    opts.jobs = 1;
    opts.force = true;
    opts.checkpoint_every = CheckpointEvery::Episodes(10);
    let cfg = config.clone();
    let agents =
        move |o: usize, a: usize, _: &SacConfig, seed: u64| -> Result<Box<dyn Agent>, AgentError> {
            Ok(Box::new(SacAgent::new(o, a, &cfg, seed, &Device::Cpu)?))
        };
    let runnable = RunnablePlan::new(plan.clone()).expect("a runnable plan");
    let t = Instant::now();
    run::run(&runnable, &agents, &task_env, &opts).expect("executor run");
    let exec_wall = t.elapsed().as_secs_f64();
    // The executor's own per-episode timings, from its log.
    let log = run::read_episodes(&run::RunDir::new(&dir).episodes(0)).expect("episodes.csv");
    let (mut e2, mut a2, mut l2) = (0.0, 0.0, 0.0);
    for r in &log.rows {
        e2 += r.env_s;
        a2 += r.act_s;
        l2 += r.learn_s;
    }
    let _ = std::fs::remove_dir_all(&dir);
    let exec_s = exec_wall / total_steps as f64;

    let us = |s: f64| s * 1e6;
    println!();
    println!("| measurement | µs / env step | env steps/s | vs sim alone |");
    println!("|---|---|---|---|");
    println!(
        "| sim alone (physics + obs + reward) | {:.1} | {:.0} | 1.00 |",
        us(sim_s),
        1.0 / sim_s
    );
    println!(
        "| reward program alone | {:.2} | {:.0} | {:.3} |",
        us(reward_s),
        1.0 / reward_s,
        reward_s / sim_s
    );
    println!(
        "| bare loop: env + SAC | {:.1} | {:.0} | {:.2} |",
        us(loop_s),
        1.0 / loop_s,
        loop_s / sim_s
    );
    println!(
        "| kcacc executor (logs, checkpoints) | {:.1} | {:.0} | {:.2} |",
        us(exec_s),
        1.0 / exec_s,
        exec_s / sim_s
    );
    println!();
    println!(
        "bare loop split ({total_steps} steps, {episodes} episodes, the first {} without updates): \
         sim {:.1}%, reward {:.1}%, act {:.1}%, learn {:.1}%, other {:.1}%",
        config.learning_starts,
        100.0 * (env_t - reward_s * total_steps as f64) / loop_wall,
        100.0 * reward_s * total_steps as f64 / loop_wall,
        100.0 * act_t / loop_wall,
        100.0 * learn_t / loop_wall,
        100.0 * (loop_wall - env_t - act_t - learn_t) / loop_wall
    );
    let t2 = e2 + a2 + l2;
    println!(
        "executor split: env {:.1}%, act {:.1}%, learn {:.1}%, other (logging, checkpoints, resets) {:.1}% of wall",
        100.0 * e2 / exec_wall,
        100.0 * a2 / exec_wall,
        100.0 * l2 / exec_wall,
        100.0 * (exec_wall - t2) / exec_wall
    );
    println!("executor / bare loop: {:.2}", exec_s / loop_s);
}
