//! Speed of the built-in simulator: control steps/s and physics steps/s on one core, and
//! heap allocations per step (counted by a global allocator).
//!
//! ```text
//! cargo run --release --example bench_sim [-- --peer-steps-per-s 900 --repeats 5 --iterations 4]
//! ```
//!
//! Scenario: the stacking task at skip_frame 3. A scripted episode is recorded once, then
//! its actions are replayed (the env is deterministic, so the replay is the same episode)
//! and timed without the controller's own cost:
//! - the grasp window, from the squeeze until the release, when the fingertips hold block_2
//!   and press it onto block_1 (the contact solver's busiest stretch);
//! - the whole 1666-step episode;
//! - an episode of random actions;
//! - the bare world at skip_frame 1 (no reward, no observation), for physics steps/s.
//!
//! Times are the bench thread's on-CPU time (`/proc/thread-self/schedstat`), so other
//! processes on a shared machine do not inflate them; wall-clock rates are printed too.
//! The reference is CausalWorld's stacking2 env (PyBullet) at skip_frame 3. Measure it in the
//! same sitting with `../shared/bench/causalworld_steps.py --skip-frames 3` and pass the
//! figure with `--peer-steps-per-s`; the default, 900, is the figure recorded in
//! `../shared/bench/README.md` for this machine kind.

use kcac::env::Env;
use kcac::plan::{Plan, Scene};
use kcac::run::task_env::TaskEnv;
use kcac::sim::scripted::{Phase, ScriptParams};
use kcac::sim::{Layout, ScriptedController, SimConfig, World};
use std::time::Instant;

// The hand-built stacking plan of the simulator tests: the language draft's `stack` task
// with goal_1 on block_1 and goal_2 one block above it.
#[path = "../tests/sim_common/mod.rs"]
mod sim_common;
#[path = "support/mod.rs"]
mod support;

// Heap allocations on this thread (the benchmark is single-threaded).
#[path = "../tests/alloc_count/mod.rs"]
mod alloc_count;

fn allocations() -> u64 {
    alloc_count::count()
}

/// On-CPU seconds of this thread (0 where it cannot be read).
fn cpu_seconds() -> f64 {
    support::thread_cpu_seconds().unwrap_or(0.0)
}

#[derive(Default, Clone, Copy)]
struct Timed {
    steps: u64,
    cpu: f64,
    wall: f64,
    allocations: u64,
}

impl Timed {
    fn rate(&self) -> f64 {
        self.steps as f64 / if self.cpu > 0.0 { self.cpu } else { self.wall }
    }
    fn wall_rate(&self) -> f64 {
        self.steps as f64 / self.wall
    }
    fn allocs(&self) -> f64 {
        self.allocations as f64 / self.steps as f64
    }
}

/// Time `f`, which runs `steps` steps.
fn timed(steps: u64, f: impl FnOnce()) -> Timed {
    let (a0, c0, t0) = (allocations(), cpu_seconds(), Instant::now());
    f();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
    Timed {
        steps,
        cpu,
        wall,
        allocations: allocations() - a0,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Record one scripted episode: its actions and the grasp window [start, end).
fn record(env: &mut TaskEnv) -> (Vec<[f32; 9]>, usize, usize, f64) {
    let mut obs = vec![0.0f32; env.observation_dim()];
    env.reset(0, &mut obs).expect("reset");
    let mut c = ScriptedController::new(ScriptParams::default(), env.control_dt());
    let mut actions = Vec::new();
    let (mut start, mut end) = (None, None);
    loop {
        let mut a = [0.0f32; 9];
        c.act(env.observables(), &mut a);
        match c.phase() {
            Phase::Squeeze if start.is_none() => start = Some(actions.len()),
            Phase::Release if end.is_none() => end = Some(actions.len()),
            _ => {}
        }
        actions.push(a);
        if env.step(&a, &mut obs).expect("step").truncated {
            break;
        }
    }
    let start = start.expect("the script squeezed");
    let end = end.unwrap_or(actions.len());
    (actions, start, end, env.success())
}

fn replay(env: &mut TaskEnv, actions: &[[f32; 9]], obs: &mut [f32]) {
    for a in actions {
        env.step(a, obs).expect("step");
    }
}

fn main() {
    let mut peer = 900.0;
    let mut repeats = 5;
    let mut iterations = None;
    let args: Vec<String> = std::env::args().collect();
    let mut i = 1;
    while i < args.len() {
        let value = |i: usize| args.get(i + 1).and_then(|s| s.parse::<f64>().ok());
        match args[i].as_str() {
            "--peer-steps-per-s" => peer = value(i).expect("--peer-steps-per-s N"),
            "--repeats" => repeats = value(i).expect("--repeats N") as usize,
            "--iterations" => iterations = Some(value(i).expect("--iterations N") as usize),
            other => panic!("unknown argument {other}"),
        }
        i += 2;
    }

    let plan: Plan = sim_common::stack_plan(1666);
    assert_eq!(
        plan.scene,
        Scene {
            physics_hz: 250,
            skip_frame: 3,
            control_dt: 0.012,
            action: Default::default(),
            action_rate: None,
        }
    );
    let mut env = TaskEnv::new(&plan, "stack").expect("the bench's task builds");
    if let Some(n) = iterations {
        env.set_solver_iterations(n).expect("solver iterations");
    }
    let config = env.world().config();
    let skip = config.skip_frame as u64;
    let (actions, start, end, success) = record(&mut env);
    let random: Vec<[f32; 9]> = {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        (0..1666)
            .map(|_| {
                std::array::from_fn(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
                })
            })
            .collect()
    };

    let mut obs = vec![0.0f32; 84];
    let (mut grasp, mut whole, mut rand, mut raw, mut reset) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut last = [Timed::default(); 4];
    for _ in 0..repeats {
        env.reset(0, &mut obs).expect("reset");
        replay(&mut env, &actions[..start], &mut obs);
        let g = timed((end - start) as u64, || {
            replay(&mut env, &actions[start..end], &mut obs)
        });

        env.reset(0, &mut obs).expect("reset");
        let w = timed(actions.len() as u64, || {
            replay(&mut env, &actions, &mut obs)
        });

        env.reset(1, &mut obs).expect("reset");
        let r = timed(random.len() as u64, || replay(&mut env, &random, &mut obs));

        let mut world = World::new(
            SimConfig {
                skip_frame: 1,
                ..config
            },
            &Layout::default(),
        )
        .expect("world");
        let p = timed(3000, || {
            for k in 0..3000 {
                let a = [((k as f32) * 0.01).sin() * 0.5; 9];
                world.step(&a).expect("step");
            }
        });

        let z = timed(200, || {
            for s in 0..200 {
                env.reset(s, &mut obs).expect("reset");
            }
        });
        grasp.push(g.rate());
        whole.push(w.rate());
        rand.push(r.rate());
        raw.push(p.rate());
        reset.push(z.cpu / 200.0 * 1e6);
        last = [g, w, r, p];
    }
    let [g, w, r, p] = last;
    let (gm, wm, rm, pm) = (median(grasp), median(whole), median(rand), median(raw));
    println!(
        "kcacc built-in simulator: skip_frame {skip} ({:.1} Hz control, {} Hz physics), {} solver iterations, one core, median of {repeats}",
        1.0 / config.control_dt(),
        config.physics_hz,
        config.solver_iterations
    );
    println!("  (rates from on-CPU time; wall-clock rate of the last repeat in brackets)");
    println!(
        "  scripted grasp window ({} steps): {gm:>7.0} control steps/s = {:>7.0} physics steps/s  [{:.0}]  {:.1}x the peer",
        end - start,
        gm * skip as f64,
        g.wall_rate(),
        gm / peer
    );
    println!(
        "  scripted episode ({} steps)    : {wm:>7.0} control steps/s  [{:.0}]  {:.1}x the peer; final overlap {success:.3}",
        actions.len(),
        w.wall_rate(),
        wm / peer
    );
    println!(
        "  random-action episode          : {rm:>7.0} control steps/s  [{:.0}]  {:.1}x the peer",
        r.wall_rate(),
        rm / peer
    );
    println!(
        "  bare world at skip_frame 1     : {pm:>7.0} physics steps/s  [{:.0}]",
        p.wall_rate()
    );
    println!(
        "  reset (world rebuilt)          : {:>7.1} µs",
        median(reset)
    );
    println!(
        "  heap allocations per control step: grasp {:.1}, episode {:.1}, random {:.1}; per bare physics step {:.1}",
        g.allocs(),
        w.allocs(),
        r.allocs(),
        p.allocs()
    );
    println!("  peer: CausalWorld stacking2 (PyBullet), skip_frame 3 = {peer:.0} env steps/s");
}
