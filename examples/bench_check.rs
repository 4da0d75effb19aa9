//! How fast `check` is, and that it grows linearly with the file: generates valid files of
//! about 1,000, 10,000 and 100,000 lines (thousands of components and tasks), checks each
//! (parse + names + types + lowering) and prints time, lines/s, and time per line as a
//! ratio to the smallest size (1.0 = perfectly linear).
//!
//! `cargo run --release --example bench_check`

use std::path::Path;
use std::time::Instant;

#[path = "support/mod.rs"]
mod support;

/// Seconds this thread has run on a CPU (Linux: /proc/thread-self/schedstat, in ns), so the
/// figures hold on a loaded machine; elsewhere, wall-clock time.
struct Clock {
    wall: Instant,
    cpu: Option<f64>,
}

impl Clock {
    fn start() -> Clock {
        Clock {
            wall: Instant::now(),
            cpu: support::thread_cpu_seconds(),
        }
    }
    fn elapsed(&self) -> f64 {
        match (self.cpu, support::thread_cpu_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => self.wall.elapsed().as_secs_f64(),
        }
    }
}

/// The best over 3 trials of the mean time per call, each trial `reps` calls timed
/// together (so that even small files add up to a time the clock resolves well).
fn per_call(reps: usize, f: impl Fn()) -> f64 {
    (0..3)
        .map(|_| {
            let t = Clock::start();
            for _ in 0..reps {
                f();
            }
            t.elapsed() / reps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let path = Path::new("bench.kcac");
    println!(
        "{:>9} {:>10} {:>8} {:>9} {:>11} {:>12} {:>10}",
        "lines", "bytes", "comps", "parse ms", "check ms", "lines/s", "per line×"
    );
    let mut base: Option<f64> = None;
    // `KCAC_BENCH_UNITS=70,700,7000` (the default) picks the sizes, about 13 lines a unit.
    let units_list: Vec<usize> = std::env::var("KCAC_BENCH_UNITS")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .filter(|v: &Vec<usize>| !v.is_empty())
        .unwrap_or_else(|| vec![70, 700, 7000]);
    for units in units_list {
        let text = support::generated_source(units, "bench_check");
        let lines = text.lines().count();
        // Every size does about the same total work per trial.
        let reps = (100_000 / lines).max(1);
        let parse = per_call(reps, || {
            let f = kcac::syntax::parse(&text).expect("the generated file parses");
            std::hint::black_box(f);
        });
        let check = per_call(reps, || {
            let (program, diags) = kcac::check::check_source(path, &text);
            assert!(
                program.is_some() && diags.is_empty(),
                "{:?}",
                diags.first().map(|d| d.to_string())
            );
        });
        let per_line = check / lines as f64;
        let ratio = per_line / *base.get_or_insert(per_line);
        println!(
            "{:>9} {:>10} {:>8} {:>9.1} {:>11.1} {:>12.0} {:>10.2}",
            lines,
            text.len(),
            units * 3,
            parse * 1e3,
            check * 1e3,
            lines as f64 / check,
            ratio
        );
    }
    let clock = if support::thread_cpu_seconds().is_some() {
        "CPU time of the thread"
    } else {
        "wall-clock time"
    };
    println!("({clock}; check = parse + resolve + type + lower + build the model; best of 3 trials; last column: time per line / time per line at the smallest size)");
}
