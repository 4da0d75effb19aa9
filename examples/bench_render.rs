//! Speed of `kcacc render` against the simulation it draws: one scripted stacking episode
//! (the paper's stack task, skip_frame 3, 1666 control steps) is simulated and recorded
//! (`render::front::record_episode`, the path `kcacc render PLAN` takes), then drawn at the
//! default frame stride (5: 335 frames of 2 × 320 × 240) and encoded as a GIF.
//!
//! ```text
//! cargo run --release --example bench_render [-- --repeats 5 --stride K --out episode.gif]
//! ```
//!
//! Times are the bench thread's on-CPU time (`/proc/thread-self/schedstat`), so other
//! processes on a shared machine do not inflate them; the median of the repeats is printed,
//! with the wall-clock time beside it. Rendering is split into drawing the frames and
//! encoding them.

use kcac::render::encode::GifWriter;
use kcac::render::frames::{self, RenderOptions};
use kcac::render::front::{record_episode, snapshot};
use kcac::run::rollout::Policy;
use kcac::sim::ScriptGoal;
use std::time::Instant;

#[path = "../tests/sim_common/mod.rs"]
mod sim_common;
#[path = "support/mod.rs"]
mod support;

/// On-CPU seconds of this thread (0 where it cannot be read).
fn cpu_seconds() -> f64 {
    support::thread_cpu_seconds().unwrap_or(0.0)
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (c0, w0) = (cpu_seconds(), Instant::now());
    let out = f();
    (out, cpu_seconds() - c0, w0.elapsed().as_secs_f64())
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    let mut repeats = 5;
    let mut stride = None;
    let mut out = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("a value after the flag");
        match a.as_str() {
            "--repeats" => repeats = value().parse().expect("--repeats N"),
            "--stride" => stride = Some(value().parse().expect("--stride K")),
            "--out" => out = Some(value()),
            other => panic!("unknown argument {other}"),
        }
    }
    let plan = sim_common::stack_plan(1666);
    let policy = Policy::Scripted(ScriptGoal::Stack);
    let opts = RenderOptions {
        stride,
        ..RenderOptions::default()
    };
    let (mut sim, mut draw, mut encode) = (Vec::new(), Vec::new(), Vec::new());
    let (mut sim_wall, mut render_wall) = (Vec::new(), Vec::new());
    let mut result = None;
    for _ in 0..repeats {
        let (records, cpu, wall) =
            timed(|| record_episode(&plan, "stack", &policy, 0, None).expect("the episode"));
        sim.push(cpu);
        sim_wall.push(wall);
        let snapshots: Vec<_> = records.iter().map(snapshot).collect();
        let dt = records[0].control_dt;
        let (frames, cpu_draw, wall_draw) =
            timed(|| frames::frames(&snapshots, &opts, dt, "stack").collect::<Vec<_>>());
        let (bytes, cpu_enc, wall_enc) = timed(|| {
            let mut g = GifWriter::new(2 * opts.view_w, opts.view_h).unwrap();
            for (f, d) in &frames {
                g.push(f, *d).unwrap();
            }
            g.finish().unwrap()
        });
        draw.push(cpu_draw);
        encode.push(cpu_enc);
        render_wall.push(wall_draw + wall_enc);
        result = Some((records.len(), frames.len(), bytes));
    }
    let (steps, n_frames, bytes) = result.expect("at least one repeat");
    let (sim, draw, encode) = (median(sim), median(draw), median(encode));
    let render = draw + encode;
    println!(
        "scripted stack episode: {steps} control steps, {n_frames} frames of {}×{}, GIF {} bytes",
        2 * opts.view_w,
        opts.view_h,
        bytes.len()
    );
    println!(
        "simulate + record: {:.3} s cpu ({:.3} s wall)   {:.0} control steps/s",
        sim,
        median(sim_wall),
        steps as f64 / sim
    );
    println!(
        "render:            {:.3} s cpu ({:.3} s wall)   draw {:.3} s ({:.2} ms/frame), encode {:.3} s ({:.2} ms/frame)",
        render,
        median(render_wall),
        draw,
        1e3 * draw / n_frames as f64,
        encode,
        1e3 * encode / n_frames as f64
    );
    println!("render / simulate: {:.2}", render / sim);
    if let Some(path) = out {
        std::fs::write(&path, &bytes).expect("writing the GIF");
        println!("wrote {path}");
    }
}
