//! How plan building and G scale: generated `.kcac` inputs with thousands of tasks.
//!
//! ```text
//! cargo run --release --example bench_plan            # full sizes
//! cargo run --release --example bench_plan -- --quick # smaller, for a smoke run
//! ```
//!
//! Every figure is also printed as a ratio against a baseline measured in the same run:
//! the paper-sized input (4 tasks) for the plan pipeline, and exhaustive enumeration
//! (every valid chain kept) for G's pruned search.

use kcac::analysis::generate::{generate, GenerateRequest};
use kcac::plan;
use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

/// A small deterministic generator (no dependency on a rand version).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

const BASIS: usize = 48;
const TERMS_PER_TASK: usize = 8;

/// A file with `tasks` tasks over a 48-component basis, the paper's rules and params, and
/// a curriculum of `stages` stages over random tasks (all lengths derived but the last).
fn source(tasks: usize, stages: usize, seed: u64) -> String {
    let mut rng = Lcg(seed);
    let mut s = String::new();
    let exprs = [
        "delta(dist(tips, block_2))",
        "delta(abs(block_2.z - goal_2.z))",
        "overlap(block_2, goal_2)",
        "delta(dist_xy(block_2, goal_2))",
        "-norm(delta(joint_vel))",
        "clamp(1 - dist(tips, block_2) / 0.3, 0, 1)",
    ];
    for i in 0..BASIS {
        let _ = writeln!(s, "component k{i} = {} * {}", 1 + i, exprs[i % exprs.len()]);
    }
    for t in 0..tasks {
        let mut used: Vec<usize> = Vec::new();
        while used.len() < TERMS_PER_TASK {
            let c = rng.below(BASIS);
            if !used.contains(&c) {
                used.push(c);
            }
        }
        let terms: Vec<String> = used
            .iter()
            .map(|c| format!("{} k{c}", 1 + rng.below(500)))
            .collect();
        let _ = writeln!(
            s,
            "task t{t} {{\n  goal_2 = goal_1 + [0, 0, 0.065]\n  reward = {}\n  success = overlap(block_2, goal_2)\n  episode 20 s\n}}",
            terms.join(" + ")
        );
    }
    s.push_str(
        "params lr_1e4 { learning_rate 1e-4, batch_size 1024 }\n\
         params lr_1e5 { learning_rate 1e-5, tau 1e-4, ent_coef 1e-4 }\n\
         rules paper {\n\
           similarity < 0.45        => after 60 episodes, next lr_1e4\n\
           similarity in 0.45..0.65 => after 300 episodes, next lr_1e4\n\
           similarity >= 0.65       => after 1200 episodes, next lr_1e5\n\
         }\n",
    );
    let _ = writeln!(s, "curriculum long {{\n  rules paper");
    for k in 0..stages {
        let t = rng.below(tasks);
        if k + 1 == stages {
            let _ = writeln!(s, "  stage t{t} for 2500 episodes");
        } else {
            let _ = writeln!(s, "  stage t{t}");
        }
    }
    let _ = writeln!(s, "  seeds 5\n}}");
    s
}

fn time<T>(mut f: impl FnMut() -> T, min: Duration) -> (Duration, T) {
    let mut runs = 0u32;
    let start = Instant::now();
    let mut out = f();
    runs += 1;
    while start.elapsed() < min {
        out = f();
        runs += 1;
    }
    (start.elapsed() / runs, out)
}

fn ms(d: Duration) -> String {
    format!("{:.2} ms", d.as_secs_f64() * 1e3)
}

struct Row {
    tasks: usize,
    check: Duration,
    build: Duration,
    write: Duration,
    load: Duration,
    bytes: usize,
}

fn measure(tasks: usize, dir: &Path, min: Duration) -> Row {
    let path = dir.join(format!("bench_{tasks}.kcac"));
    std::fs::write(&path, source(tasks, 12.min(tasks.max(2)), 7)).expect("write the input");
    let (check, loaded) = time(
        || plan::load_compilation(&path).expect("the generated input checks"),
        min,
    );
    let (build, plan) = time(
        || loaded.plan(Some("long")).expect("the curriculum compiles"),
        min,
    );
    let (write, text) = time(|| plan::plan_to_json(&plan), min);
    let json = dir.join(format!("bench_{tasks}.json"));
    std::fs::write(&json, &text).expect("write the plan");
    let (load, _) = time(|| plan::load_plan(&json).expect("the plan loads"), min);
    Row {
        tasks,
        check,
        build,
        write,
        load,
        bytes: text.len(),
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let min = Duration::from_millis(if quick { 50 } else { 300 });
    let dir = tempfile::tempdir().expect("a temporary directory");
    let sizes: &[usize] = if quick {
        &[4, 250, 500]
    } else {
        &[4, 500, 1000, 2000, 4000]
    };

    println!("plan pipeline ({BASIS}-component basis, {TERMS_PER_TASK} terms per task, 12-stage curriculum)");
    println!("baseline: the 4-task input; ratio = time / baseline time; growth = time / time at half the tasks");
    println!(
        "{:>6}  {:>11} {:>11} {:>11} {:>11} {:>11} {:>9}  {:>8} {:>7}",
        "tasks",
        "check+lower",
        "build plan",
        "write json",
        "load+valid",
        "total",
        "plan MB",
        "ratio",
        "growth"
    );
    let mut prev: Option<Duration> = None;
    let mut base: Option<Duration> = None;
    for &n in sizes {
        let r = measure(n, dir.path(), min);
        let total = r.check + r.build + r.write + r.load;
        let base_t = *base.get_or_insert(total);
        let growth = prev.map_or("".to_string(), |p| {
            format!("{:.2}x", total.as_secs_f64() / p.as_secs_f64())
        });
        println!(
            "{:>6}  {:>11} {:>11} {:>11} {:>11} {:>11} {:>9.2}  {:>7.0}x {:>7}",
            r.tasks,
            ms(r.check),
            ms(r.build),
            ms(r.write),
            ms(r.load),
            ms(total),
            r.bytes as f64 / 1e6,
            total.as_secs_f64() / base_t.as_secs_f64(),
            growth
        );
        prev = Some(total);
    }

    // G: pruned top-10 search against exhaustive enumeration, on the same vectors.
    println!("\ngenerate (G): target t0, candidates t1..tK; baseline = exhaustive (every valid chain kept)");
    println!(
        "{:>10} {:>6}  {:>12} {:>12} {:>8}  {:>12} {:>8}",
        "candidates", "stages", "exhaustive", "top 10", "ratio", "chains met", "cut"
    );
    let path = dir.path().join("bench_generate.kcac");
    std::fs::write(&path, source(if quick { 300 } else { 1001 }, 2, 11)).expect("write the input");
    let loaded = plan::load_compilation(&path).expect("the generated input checks");
    let tv = loaded.compilation.vectors();
    let rules = loaded
        .compilation
        .program
        .rules_named("paper")
        .expect("declared")
        .clone();
    let cases: &[(usize, usize)] = if quick {
        &[(10, 4), (12, 4), (50, 3)]
    } else {
        &[(10, 4), (12, 4), (12, 6), (50, 4), (200, 3), (1000, 3)]
    };
    for &(k, stages) in cases {
        let req = |top| GenerateRequest {
            target: "t0",
            candidates: (1..=k).map(|i| format!("t{i}")).collect(),
            rules: &rules,
            max_stages: stages,
            top,
        };
        // Exhaustive enumeration of 1000 candidates would keep ~10^8 chains: skip it.
        let exhaustive =
            (k <= 200).then(|| time(|| generate(&tv, &req(usize::MAX)).expect("chains"), min));
        let (pruned, g) = time(|| generate(&tv, &req(10)).expect("chains"), min);
        let (ex_text, ratio) = match &exhaustive {
            Some((t, _)) => (
                ms(*t),
                format!("{:.3}", pruned.as_secs_f64() / t.as_secs_f64()),
            ),
            None => ("(skipped)".to_string(), "".to_string()),
        };
        if let Some((_, all)) = &exhaustive {
            assert_eq!(
                all.chains[..g.chains.len()],
                g.chains[..],
                "pruning changed the top chains"
            );
        }
        println!(
            "{:>10} {:>6}  {:>12} {:>12} {:>8}  {:>12} {:>8}",
            k,
            stages,
            ex_text,
            ms(pruned),
            ratio,
            g.chains_seen,
            g.pruned
        );
    }
}
