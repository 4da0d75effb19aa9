//! SAC gradient-update throughput on one core, against the arithmetic limit and SB3.
//!
//! ```text
//! cargo run --release --example bench_sac_throughput -- [--batches 256,1024] [--obs 84,56]
//!     [--updates 200] [--sb3-python PEER_VENV/bin/python] [--sb3-script PATH] [--composite]
//!     [--critic-layer-norm] [--compare-layer-norm ROUNDS]
//! ```
//! For each observation size and batch: fills a 100k replay buffer with random
//! transitions, then times env-free updates (`Sac::update`, act 9, nets [256, 256]).
//! It measures the core's single-thread sgemm rate in the same run, counts the
//! multiply-adds of one update, and prints updates/s, the arithmetic limit (updates/s if
//! every flop ran at that rate) and the share reached. With `--sb3-python` it runs SB3's
//! `sb3_sac_throughput.py` (1 thread; its observation is 56-D) right after and prints the ratio,
//! plus the same SB3 model's `train()` timed by thread CPU time (robust when other processes
//! load the machine; ours is reported both ways too).
//!
//! `--critic-layer-norm` times learners whose critics have LayerNorm (`SacConfig::
//! critic_layer_norm`). `--compare-layer-norm ROUNDS` instead times, for each observation size
//! and batch, a learner without and one with it in alternating rounds (ROUNDS each, best
//! round kept), so that both see the same machine load, and prints their ratio.

use std::time::Instant;

use candle_core::{DType, Device, Tensor};
use kcac::rl::{Kernels, Sac, SacConfig};

const ACT: usize = 9;
const HIDDEN: [usize; 2] = [256, 256];

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn list(s: &str) -> Vec<usize> {
    s.split(',')
        .map(|v| v.trim().parse().expect("a list of integers"))
        .collect()
}

/// Multiply-adds of one update per sample (actor, twin critics, targets; forward and backward
/// as this implementation computes them).
fn macs_per_sample(obs: usize, act: usize, h: &[usize]) -> f64 {
    let (h1, h2) = (h[0] as f64, h[1] as f64);
    let (o, a) = (obs as f64, act as f64);
    let actor = o * h1 + h1 * h2 + h2 * 2.0 * a;
    let critic = (o + a) * h1 + h1 * h2 + h2; // one critic
    let critic_grad_x = h2 + h1 * h2; // ∂/∂input of layers 3 and 2
    let mut m = 0.0;
    m += 2.0 * actor; // policy on s and s′
    m += 2.0 * critic; // targets on s′
    m += 2.0 * critic + 2.0 * (critic + critic_grad_x); // critic loss fwd + bwd
    m += 2.0 * critic + 2.0 * (critic_grad_x + a * h1); // actor loss through critics (∂/∂a)
    m += actor + (h1 * h2 + h2 * 2.0 * a); // actor bwd: weights + inputs of layers 2, head
    m
}

/// Single-thread sgemm GFLOP/s for m×k · k×n through candle (which calls the gemm crate):
/// (by wall time, by thread CPU time), best of three rounds.
fn sgemm_rate(m: usize, n: usize, k: usize) -> (f64, f64) {
    let a = Tensor::ones((m, k), DType::F32, &Device::Cpu).unwrap();
    let b = Tensor::ones((k, n), DType::F32, &Device::Cpu).unwrap();
    for _ in 0..3 {
        let _ = a.matmul(&b).unwrap();
    }
    let flops = 2.0 * (m * n * k) as f64;
    let reps = ((2e9 / flops) as usize).clamp(3, 2000);
    let (mut best, mut best_cpu) = (f64::MAX, f64::MAX);
    for _ in 0..3 {
        let (t, c) = (Instant::now(), thread_cpu_s());
        for _ in 0..reps {
            let _ = a.matmul(&b).unwrap();
        }
        best = best.min(t.elapsed().as_secs_f64() / reps as f64);
        best_cpu = best_cpu.min((thread_cpu_s() - c) / reps as f64);
    }
    (flops / best / 1e9, flops / best_cpu / 1e9)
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

/// A learner with a 100k buffer of random transitions, warmed up by 20 updates.
fn learner(obs: usize, batch: usize, kernels: Kernels, layer_norm: bool) -> Sac {
    let cfg = SacConfig {
        batch_size: batch,
        buffer_size: 100_000,
        // Never update on its own; the largest count the params table takes exactly as f64.
        learning_starts: u32::MAX as usize,
        hidden: HIDDEN.to_vec(),
        critic_layer_norm: layer_norm,
        ..SacConfig::sb3()
    };
    let mut sac = Sac::new(obs, ACT, &cfg, 0, &Device::Cpu).unwrap();
    sac.set_kernels(kernels);
    let mut x = 0.5f32;
    let mut next = move || {
        x = (x * 12.9898 + 0.233).sin() * 0.999;
        x
    };
    let mut o = vec![0f32; obs];
    let mut o2 = vec![0f32; obs];
    let mut a = vec![0f32; ACT];
    for _ in 0..100_000 {
        o.iter_mut().for_each(|v| *v = next());
        o2.iter_mut().for_each(|v| *v = next());
        a.iter_mut().for_each(|v| *v = next());
        sac.observe(&o, &a, 0.0, &o2, false, false).unwrap();
    }
    for _ in 0..20 {
        sac.update().unwrap();
    }
    sac
}

/// Seconds per update of one round of `updates` updates: (wall time, thread CPU time).
fn round(sac: &mut Sac, updates: usize) -> (f64, f64) {
    let (t, c) = (Instant::now(), thread_cpu_s());
    for _ in 0..updates {
        sac.update().unwrap();
    }
    (
        t.elapsed().as_secs_f64() / updates as f64,
        (thread_cpu_s() - c) / updates as f64,
    )
}

/// (updates/s by wall time, updates/s by thread CPU time), best of three rounds.
fn bench(obs: usize, batch: usize, updates: usize, kernels: Kernels, ln: bool) -> (f64, f64) {
    let mut sac = learner(obs, batch, kernels, ln);
    let (mut best, mut best_cpu) = (f64::MAX, f64::MAX);
    for _ in 0..3 {
        let (w, c) = round(&mut sac, updates);
        best = best.min(w);
        best_cpu = best_cpu.min(c);
    }
    (1.0 / best, 1.0 / best_cpu)
}

/// Without and with critic LayerNorm in alternating rounds: the best updates/s of each
/// (wall, CPU time), and every round's CPU-time updates/s in order.
type Compared = ([(f64, f64); 2], Vec<[f64; 2]>);

fn compare_layer_norm(
    obs: usize,
    batch: usize,
    updates: usize,
    kernels: Kernels,
    rounds: usize,
) -> Compared {
    let mut sacs = [
        learner(obs, batch, kernels, false),
        learner(obs, batch, kernels, true),
    ];
    let mut best = [(f64::MAX, f64::MAX); 2];
    let mut each = Vec::new();
    for r in 0..rounds {
        let mut this = [0.0; 2];
        // alternate which goes first, so neither always follows the other
        let order = if r % 2 == 0 { [0, 1] } else { [1, 0] };
        for i in order {
            let (w, c) = round(&mut sacs[i], updates);
            best[i] = (best[i].0.min(w), best[i].1.min(c));
            this[i] = 1.0 / c;
        }
        each.push(this);
    }
    (best.map(|(w, c)| (1.0 / w, 1.0 / c)), each)
}

const SB3_CPU: &str = r#"
import sys, time, torch
sys.path.insert(0, sys.argv[1])
from sb3_sac_throughput import make_model, fill_buffer, LEARNING_STARTS
torch.set_num_threads(1)
b, n = int(sys.argv[2]), int(sys.argv[3])
m = make_model(b, 0)
m.learn(total_timesteps=LEARNING_STARTS + 10)
fill_buffer(m, 0)
m.train(gradient_steps=20, batch_size=b)
best_w = best_c = 1e9
for _ in range(3):
    w, c = time.perf_counter(), time.thread_time()
    m.train(gradient_steps=n, batch_size=b)
    best_w, best_c = min(best_w, time.perf_counter() - w), min(best_c, time.thread_time() - c)
print(f"SB3CPU wall_ups={n / best_w:.2f} cpu_ups={n / best_c:.2f}")
"#;

/// SB3's own train() on its 56-D dummy env, timed by wall and thread CPU time.
fn sb3_cpu_rate(python: &str, script: &str, batch: usize, updates: usize) -> Option<(f64, f64)> {
    let dir = std::path::Path::new(script).parent()?.to_str()?.to_string();
    let out = std::process::Command::new(python)
        .args([
            "-c",
            SB3_CPU,
            &dir,
            &batch.to_string(),
            &updates.to_string(),
        ])
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.starts_with("SB3CPU"))?;
    let get = |k: &str| -> Option<f64> {
        line.split_whitespace()
            .find(|f| f.starts_with(k))?
            .split('=')
            .nth(1)?
            .parse()
            .ok()
    };
    Some((get("wall_ups=")?, get("cpu_ups=")?))
}

fn sb3_rate(python: &str, script: &str, batch: usize) -> Option<f64> {
    let out = std::process::Command::new(python)
        .args([
            script,
            &batch.to_string(),
            "--threads",
            "1",
            "--repeats",
            "1",
            "--learn-steps",
            "200",
            "--train-steps",
            "300",
        ])
        .current_dir(std::path::Path::new(script).parent()?)
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.starts_with("RESULT"))?;
    let field = line
        .split_whitespace()
        .find(|f| f.starts_with("train_only_updates_per_s="))?;
    field.split('=').nth(1)?.parse().ok()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let batches = list(&arg(&args, "--batches").unwrap_or("256,1024".into()));
    let obs_list = list(&arg(&args, "--obs").unwrap_or("84,56".into()));
    let updates: usize = arg(&args, "--updates")
        .map(|v| v.parse().unwrap())
        .unwrap_or(100);
    let kernels = if args.iter().any(|a| a == "--composite") {
        Kernels::Composite
    } else {
        Kernels::Fused
    };
    let layer_norm = args.iter().any(|a| a == "--critic-layer-norm");
    let compare: Option<usize> =
        arg(&args, "--compare-layer-norm").map(|v| v.parse().expect("a number of rounds"));
    let sb3_python = arg(&args, "--sb3-python");
    let sb3_script =
        arg(&args, "--sb3-script").unwrap_or("../shared/bench/sb3_sac_throughput.py".into());
    println!(
        "# one thread (CANDLE_NUM_THREADS={}), kernels {kernels:?}, nets {HIDDEN:?}, act {ACT}, \
         critic LayerNorm {}",
        std::env::var("CANDLE_NUM_THREADS").unwrap_or_default(),
        match compare {
            Some(r) => format!("off and on, alternating, {r} rounds of {updates} updates each"),
            None => layer_norm.to_string(),
        }
    );
    if std::env::var("CANDLE_NUM_THREADS").as_deref() != Ok("1") {
        eprintln!("note: CANDLE_NUM_THREADS is not 1 (cargo run sets it); candle's own matmul may use more threads");
    }
    let (peak, peak_cpu) = sgemm_rate(1024, 1024, 1024);
    println!(
        "sgemm 1024x1024x1024: {peak:.1} GFLOP/s by wall time, {peak_cpu:.1} by cpu time \
         (the core's matmul rate used for the limits below)"
    );
    for &b in &batches {
        let (w, c) = sgemm_rate(b, 256, 256);
        println!("sgemm {b}x256x256: {w:.1} GFLOP/s by wall time, {c:.1} by cpu time");
    }
    if let Some(rounds) = compare {
        for &obs in &obs_list {
            for &b in &batches {
                let ([(w0, c0), (w1, c1)], each) =
                    compare_layer_norm(obs, b, updates, kernels, rounds.max(1));
                let rounds: Vec<String> =
                    each.iter().map(|[a, b]| format!("{a:.1}/{b:.1}")).collect();
                println!(
                    "LAYERNORM obs={obs} batch={b} off_cpu_time_updates_per_s={c0:.1} \
                     on_cpu_time_updates_per_s={c1:.1} ratio_on_off_cpu={:.3} \
                     off_updates_per_s={w0:.1} on_updates_per_s={w1:.1} ratio_on_off_wall={:.3} \
                     rounds_off/on_cpu=[{}]",
                    c1 / c0,
                    w1 / w0,
                    rounds.join(" ")
                );
            }
        }
        return;
    }
    let mut ours_56 = std::collections::HashMap::new();
    for &obs in &obs_list {
        for &b in &batches {
            let (ups, cpu_ups) = bench(obs, b, updates, kernels, layer_norm);
            let gflop = 2.0 * macs_per_sample(obs, ACT, &HIDDEN) * b as f64 / 1e9;
            let (limit, limit_cpu) = (peak / gflop, peak_cpu / gflop);
            println!(
                "RESULT obs={obs} batch={b} updates_per_s={ups:.1} cpu_time_updates_per_s={cpu_ups:.1} \
                 cpu_ms_per_update={:.2} gflop_per_update={gflop:.3} \
                 arithmetic_limit_updates_per_s={limit:.1} (by cpu time {limit_cpu:.1}) \
                 share_of_limit={:.2} (by cpu time {:.2}) achieved_gflops_cpu={:.1}",
                1e3 / cpu_ups,
                ups / limit,
                cpu_ups / limit_cpu,
                cpu_ups * gflop
            );
            if obs == 56 {
                ours_56.insert(b, (ups, cpu_ups));
            }
        }
    }
    if let Some(py) = sb3_python {
        for &b in &batches {
            match sb3_cpu_rate(&py, &sb3_script, b, updates) {
                Some((w, c)) => {
                    let ours = ours_56.get(&b).copied();
                    println!(
                        "SB3-train batch={b} obs=56 threads=1 updates_per_s={w:.1} cpu_time_updates_per_s={c:.1}{}",
                        ours.map(|(ow, oc)| format!(
                            " ours_obs56={ow:.1} ours_obs56_cpu={oc:.1} ratio_wall={:.2} ratio_cpu={:.2}",
                            ow / w,
                            oc / c
                        ))
                        .unwrap_or_default()
                    );
                }
                None => println!("SB3-train batch={b}: could not run {py}"),
            }
        }
        for &b in &batches {
            match sb3_rate(&py, &sb3_script, b) {
                Some(sb3) => {
                    let ours = ours_56.get(&b).copied();
                    println!(
                        "SB3 batch={b} obs=56 threads=1 train_only_updates_per_s={sb3:.1}{}",
                        ours.map(|(o, _)| format!(" ours_obs56={o:.1} ratio={:.2}", o / sb3))
                            .unwrap_or_default()
                    );
                }
                None => println!("SB3 batch={b}: could not run {py} {sb3_script}"),
            }
        }
    }
}
