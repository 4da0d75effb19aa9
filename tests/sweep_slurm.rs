//! The generated job array against a real Slurm: submitted with the generated submit
//! script, every array task must run its own job (right plan, seed and run directory), the
//! collect step must run after the array over every job's results, and a requeued task must
//! run again with `--resume`, appending to its log.
//!
//! Runs only where `sbatch` is on PATH and a controller answers; otherwise it prints
//! "skipped: no Slurm" and passes. Bring a one-node Slurm up with `scripts/slurm-local.sh`
//! (its configuration is found through SLURM_CONF, or in $KCAC_SLURM_DIR, default
//! /tmp/kcac-slurm).

mod sweep_support;

use kcac::sweep::layout::SweepDir;
use kcac::sweep::{expand, write_slurm, SlurmOptions};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use sweep_support::*;

/// The configuration a client should use, or `None` when no Slurm answers here.
fn slurm_conf() -> Option<Option<PathBuf>> {
    // (`sbatch --version` itself needs a configuration, so look on PATH.)
    let path = std::env::var_os("PATH").unwrap_or_default();
    let on_path = std::env::split_paths(&path).any(|d| d.join("sbatch").is_file());
    if !on_path {
        return None;
    }
    let conf = match std::env::var_os("SLURM_CONF") {
        Some(c) => Some(PathBuf::from(c)),
        None => {
            let dir = std::env::var_os("KCAC_SLURM_DIR")
                .map(PathBuf::from)
                .unwrap_or_else(|| "/tmp/kcac-slurm".into());
            let c = dir.join("slurm.conf");
            c.exists().then_some(c)
        }
    };
    let mut ping = Command::new("scontrol");
    ping.arg("ping");
    if let Some(c) = &conf {
        ping.env("SLURM_CONF", c);
    }
    let out = ping.output().ok()?;
    String::from_utf8_lossy(&out.stdout)
        .contains("is UP")
        .then_some(conf)
}

fn slurm(conf: &Option<PathBuf>, program: &str, args: &[&str]) -> std::process::Output {
    let mut c = Command::new(program);
    c.args(args);
    if let Some(conf) = conf {
        c.env("SLURM_CONF", conf);
    }
    c.output().unwrap_or_else(|e| panic!("{program}: {e}"))
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Wait until none of `jobs` is pending or running.
fn wait_for(conf: &Option<PathBuf>, jobs: &str, limit: Duration) {
    let start = Instant::now();
    loop {
        let q = slurm(conf, "squeue", &["-h", "-j", jobs, "-o", "%i %T"]);
        let listing = text(&q);
        if q.status.success() && listing.trim().is_empty() {
            return;
        }
        assert!(
            start.elapsed() < limit,
            "jobs {jobs} still queued after {limit:?}:\n{listing}"
        );
        std::thread::sleep(Duration::from_millis(300));
    }
}

/// A stand-in for kcacc: records what it was asked to do and runs the real binary's
/// `--version`, so each array task proves it ran the job it was meant to.
fn fake_kcacc(dir: &Path) -> PathBuf {
    let real = env!("CARGO_BIN_EXE_kcacc");
    let path = dir.join("fake-kcacc");
    let script = format!(
        r#"#!/bin/bash
set -euo pipefail
case "$1" in
  run)
    plan="$2"; seed="$4"; out="$6"
    [ "$3" = --seed ] && [ "$5" = --out ] && [ "$7" = --resume ] || {{ echo "bad arguments: $*" >&2; exit 64; }}
    mkdir -p "$out/seed_$seed"
    cp "$plan" "$out/plan.json"
    echo "$*" >>"$out/calls"
    {real} --version >"$out/version"
    echo "episode" >"$out/seed_$seed/episodes.csv"
    echo '{{"event":"finished","seed":'"$seed"'}}' >"$out/seed_$seed/events.jsonl"
    ;;
  report)
    shift
    mkdir -p report
    printf '%s\n' "$@" >report/args
    ;;
  *) echo "unexpected: $*" >&2; exit 64 ;;
esac
"#
    );
    std::fs::write(&path, script).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

#[test]
fn the_job_array_runs_every_job_and_then_the_report() {
    let Some(conf) = slurm_conf() else {
        println!("skipped: no Slurm (run scripts/slurm-local.sh to bring one up)");
        return;
    };
    let tmp = tempfile::Builder::new()
        .prefix("kcac-sweep-slurm-")
        .tempdir()
        .unwrap();
    let spec = grasp_stack_spec(vec![60, 300], &["lr_1e5"], vec![0, 1]);
    let exp = expand(&spec, &fake_compile).unwrap();
    let dir = SweepDir::new(tmp.path().join("sweep"));
    let manifest = dir.write(&exp).unwrap();
    let kcacc = fake_kcacc(tmp.path());
    let options = SlurmOptions {
        time: Some("5".into()),
        cpus_per_task: Some(1),
        mem: Some("100M".into()),
        ..Default::default()
    };
    let files = write_slurm(&dir, &manifest, &kcacc, &options).unwrap();
    assert_eq!(files.tasks, 4);
    let array_text = std::fs::read_to_string(&files.array).unwrap();
    assert!(array_text.contains("#SBATCH --array=0-3\n"), "{array_text}");

    let mut submit = Command::new(&files.submit);
    if let Some(c) = &conf {
        submit.env("SLURM_CONF", c);
    }
    let out = submit.output().unwrap();
    let said = text(&out);
    assert!(out.status.success(), "submit.sh failed:\n{said}");
    // "submitted array job N (4 tasks) and collect job M (runs after it)"
    let words: Vec<&str> = said.split_whitespace().collect();
    let array_job = words[words.iter().position(|w| *w == "job").unwrap() + 1].to_string();
    let collect_job = words[words.iter().rposition(|w| *w == "job").unwrap() + 1].to_string();
    assert!(
        array_job.parse::<u64>().is_ok() && collect_job.parse::<u64>().is_ok(),
        "{said}"
    );

    let submitted = Instant::now();
    wait_for(
        &conf,
        &format!("{array_job},{collect_job}"),
        Duration::from_secs(180),
    );
    println!(
        "array and collect done {:.1} s after submission",
        submitted.elapsed().as_secs_f64()
    );

    let root = dir.root();
    for j in &manifest.jobs {
        let log = std::fs::read_to_string(root.join(format!("logs/{array_job}_{}.out", j.index)))
            .unwrap_or_else(|e| panic!("task {}: no log: {e}", j.index));
        assert!(
            log.contains(&format!(
                "array task {} of job {array_job} = job {} (seed {})",
                j.index, j.id, j.seed
            )),
            "task {}: {log}",
            j.index
        );
        let run_dir = root.join(&j.dir);
        let calls = std::fs::read_to_string(run_dir.join("calls")).unwrap();
        assert_eq!(
            calls,
            format!(
                "run {} --seed {} --out {} --resume\n",
                j.plan, j.seed, j.dir
            )
        );
        let plan = std::fs::read_to_string(run_dir.join("plan.json")).unwrap();
        assert_eq!(plan, std::fs::read_to_string(root.join(&j.plan)).unwrap());
        let version = std::fs::read_to_string(run_dir.join("version")).unwrap();
        assert!(version.starts_with("kcacc "), "task {}: {version}", j.index);
    }
    let reported = std::fs::read_to_string(root.join("report/args")).expect("the collect step ran");
    // One line per grid point, through the points/ views.
    let expected: String = manifest
        .points
        .iter()
        .map(|p| format!("{}\n", p.dir))
        .chain(["--out\nreport\n".to_string()])
        .collect();
    assert_eq!(reported, expected);
    let state = text(&slurm(&conf, "scontrol", &["show", "job", &array_job]));
    assert_eq!(state.matches("JobState=COMPLETED").count(), 4, "{state}");

    // A preempted task is requeued: it runs again, resuming, and appends to its log.
    let task0 = format!("{array_job}_0");
    let rq = slurm(&conf, "scontrol", &["requeue", &task0]);
    assert!(rq.status.success(), "requeue: {}", text(&rq));
    // Slurm holds a requeued job for two minutes; let it start now.
    let now = slurm(
        &conf,
        "scontrol",
        &["update", &format!("jobid={task0}"), "StartTime=now"],
    );
    assert!(now.status.success(), "release: {}", text(&now));
    wait_for(&conf, &task0, Duration::from_secs(180));
    let log0 = std::fs::read_to_string(root.join(format!("logs/{array_job}_0.out"))).unwrap();
    assert_eq!(log0.matches("array task 0 ").count(), 2, "{log0}");
    assert!(log0.contains("restart 1"), "{log0}");
    let calls0 = std::fs::read_to_string(root.join(&manifest.jobs[0].dir).join("calls")).unwrap();
    assert_eq!(calls0.lines().count(), 2, "{calls0}");
}
