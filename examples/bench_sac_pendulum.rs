//! SAC learning quality and wall time on Pendulum-v1 with SB3's default hyperparameters.
//!
//! ```text
//! cargo run --release --example bench_sac_pendulum -- [--seeds 0,1,2] [--steps 20000]
//!     [--eval-every 5000] [--eval-episodes 10] [--parallel 3]
//! ```
//! Mirrors `../shared/bench/sb3_sac_pendulum.py`: nets [256, 256], lr 3e-4, buffer 1e6,
//! learning_starts 100, batch 256, τ 0.005, γ 0.99, train_freq 1, gradient_steps 1, α auto.
//! Every `eval-every` steps the mean return of `eval-episodes` deterministic episodes on a
//! separate environment is measured (not counted in the training wall time). Seeds run in
//! parallel threads (`--parallel`, default: all at once), one compute thread each.

use std::time::Instant;

use candle_core::Device;
use kcac::env::Env;
use kcac::rl::pendulum::Pendulum;
use kcac::rl::{ActMode, Sac, SacConfig};

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn evaluate(sac: &mut Sac, seed: u64, episodes: u64) -> f64 {
    let mut env = Pendulum::new();
    let (mut obs, mut next, mut act) = ([0f32; 3], [0f32; 3], [0f32; 1]);
    let mut total = 0.0;
    for e in 0..episodes {
        env.reset(1000 + 100 * seed + e, &mut obs).unwrap();
        loop {
            sac.act(&obs, ActMode::Deterministic, &mut act).unwrap();
            let st = env.step(&act, &mut next).unwrap();
            total += st.reward;
            obs = next;
            if st.terminated || st.truncated {
                break;
            }
        }
    }
    total / episodes as f64
}

/// CPU time of the calling thread in seconds (Linux `schedstat`, nanoseconds).
fn thread_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .next()
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map(|ns| ns / 1e9)
        .unwrap_or(f64::NAN)
}

struct RunResult {
    seed: u64,
    evals: Vec<(usize, f64, f64)>, // step, mean return, train wall s
    train_s: f64,
    train_cpu_s: f64,
}

fn run(seed: u64, steps: usize, every: usize, episodes: u64) -> RunResult {
    let cfg = SacConfig::sb3();
    let mut sac = Sac::new(3, 1, &cfg, seed, &Device::Cpu).unwrap();
    let mut env = Pendulum::new();
    let (mut obs, mut next, mut act) = ([0f32; 3], [0f32; 3], [0f32; 1]);
    let mut episode = 0u64;
    env.reset(seed * 1_000_000, &mut obs).unwrap();
    let mut train_s = 0.0;
    let mut train_cpu_s = 0.0;
    let mut evals = Vec::new();
    let mut done = 0;
    while done < steps {
        let chunk = every.min(steps - done);
        let (t, c) = (Instant::now(), thread_cpu_s());
        for _ in 0..chunk {
            sac.act(&obs, ActMode::Explore, &mut act).unwrap();
            let st = env.step(&act, &mut next).unwrap();
            sac.observe(
                &obs,
                &act,
                st.reward as f32,
                &next,
                st.terminated,
                st.truncated,
            )
            .unwrap();
            if st.terminated || st.truncated {
                episode += 1;
                env.reset(seed * 1_000_000 + episode, &mut obs).unwrap();
            } else {
                obs = next;
            }
        }
        train_s += t.elapsed().as_secs_f64();
        train_cpu_s += thread_cpu_s() - c;
        done += chunk;
        let ret = evaluate(&mut sac, seed, episodes);
        println!("EVAL seed={seed} step={done} mean_return={ret:.1} train_wall_s={train_s:.1} train_cpu_s={train_cpu_s:.1}");
        evals.push((done, ret, train_s));
    }
    RunResult {
        seed,
        evals,
        train_s,
        train_cpu_s,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: Vec<u64> = arg(&args, "--seeds")
        .unwrap_or("0,1,2".into())
        .split(',')
        .map(|s| s.parse().expect("seed list"))
        .collect();
    let steps: usize = arg(&args, "--steps")
        .map(|v| v.parse().unwrap())
        .unwrap_or(20_000);
    let every: usize = arg(&args, "--eval-every")
        .map(|v| v.parse().unwrap())
        .unwrap_or(5_000);
    let episodes: u64 = arg(&args, "--eval-episodes")
        .map(|v| v.parse().unwrap())
        .unwrap_or(10);
    let parallel: usize = arg(&args, "--parallel")
        .map(|v| v.parse().unwrap())
        .unwrap_or(seeds.len());
    println!(
        "# SAC Pendulum-v1, SB3 defaults, {steps} steps, seeds {seeds:?}, {parallel} in parallel, \
         CANDLE_NUM_THREADS={}",
        std::env::var("CANDLE_NUM_THREADS").unwrap_or_default()
    );
    let t_all = Instant::now();
    let mut results: Vec<RunResult> = Vec::new();
    for group in seeds.chunks(parallel.max(1)) {
        let rs: Vec<RunResult> = std::thread::scope(|s| {
            let hs: Vec<_> = group
                .iter()
                .map(|&seed| s.spawn(move || run(seed, steps, every, episodes)))
                .collect();
            hs.into_iter()
                .map(|h| h.join().expect("a run panicked"))
                .collect()
        });
        results.extend(rs);
    }
    let wall = t_all.elapsed().as_secs_f64();
    for r in &results {
        println!(
            "RUN seed={} train_wall_s={:.1} train_cpu_s={:.1} final_return={:.1}",
            r.seed,
            r.train_s,
            r.train_cpu_s,
            r.evals.last().unwrap().1
        );
    }
    for i in 0..results[0].evals.len() {
        let vals: Vec<f64> = results.iter().map(|r| r.evals[i].1).collect();
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        let min = vals.iter().cloned().fold(f64::MAX, f64::min);
        let max = vals.iter().cloned().fold(f64::MIN, f64::max);
        println!(
            "SUMMARY step={} mean_over_seeds={mean:.1} min={min:.1} max={max:.1} per_seed={:?}",
            results[0].evals[i].0,
            vals.iter()
                .map(|v| (v * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        );
    }
    let mut walls: Vec<f64> = results.iter().map(|r| r.train_s).collect();
    walls.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut cpus: Vec<f64> = results.iter().map(|r| r.train_cpu_s).collect();
    cpus.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!(
        "SUMMARY train_wall_s median={:.1} per_seed={:?} train_cpu_s median={:.1} total_wall_s={wall:.1} \
         (SB3 reference: -142 at 10k and 20k, 197 s per run)",
        walls[walls.len() / 2],
        results.iter().map(|r| (r.train_s * 10.0).round() / 10.0).collect::<Vec<_>>(),
        cpus[cpus.len() / 2]
    );
}
