//! `kcacc sim` end to end on a hand-built plan file.

mod sim_common;

use std::process::Command;

fn kcacc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kcacc"))
}

fn plan_file(dir: &tempfile::TempDir) -> std::path::PathBuf {
    let path = dir.path().join("plan.json");
    std::fs::write(
        &path,
        kcac::plan::plan_to_json(&sim_common::stack_plan(1666)),
    )
    .unwrap();
    path
}

#[test]
fn scripted_episode_reports_components_and_overlap() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_file(&dir);
    let trace = dir.path().join("trace.jsonl");
    let out = kcacc()
        .args([
            "sim",
            plan.to_str().unwrap(),
            "--task",
            "stack",
            "--policy",
            "scripted",
            "--steps",
            "700",
        ])
        .args(["--trace", trace.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in ["end", "vert", "hori", "goal1", "goal2", "vel", "return"] {
        assert!(
            stdout.lines().any(|l| l.trim_start().starts_with(name)),
            "{name} missing:\n{stdout}"
        );
    }
    let success: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("final success "))
        .and_then(|v| v.trim().parse().ok())
        .expect("a final success line");
    assert!(success > 0.9, "{stdout}");
    let lines: Vec<String> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), 700);
    let last: serde_json::Value = serde_json::from_str(&lines[699]).unwrap();
    assert_eq!(last["step"], 700);
    assert_eq!(last["action"].as_array().unwrap().len(), 9);
    assert!(last["contributions"]["goal2"].is_number());
    // The fingers' contact forces: none at the start, a squeeze on block_2 while it is carried.
    let squeeze = |line: &str| -> [f64; 2] {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let mut sum = [0.0; 2];
        for finger in v["tip_forces"].as_array().unwrap() {
            for (b, force) in finger.as_array().unwrap().iter().enumerate() {
                let f: Vec<f64> = force
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                sum[b] += f.iter().map(|x| x * x).sum::<f64>().sqrt();
            }
        }
        sum
    };
    assert_eq!(squeeze(&lines[0]), [0.0, 0.0]);
    let most = lines.iter().map(|l| squeeze(l)[1]).fold(0.0, f64::max);
    assert!(most > 0.5, "at most {most} N on block_2 in 700 steps");
}

#[test]
fn the_papers_stack_task_from_kcac_source() {
    let paper = concat!(env!("CARGO_MANIFEST_DIR"), "/curricula/paper.kcac");
    let out = kcacc()
        .args([
            "sim", paper, "--task", "stack", "--policy", "scripted", "--steps", "700",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let success: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("final success "))
        .and_then(|v| v.trim().parse().ok())
        .expect("a final success line");
    assert!(success > 0.9, "{stdout}");
}

#[test]
fn random_and_zero_policies_run() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_file(&dir);
    for policy in ["random", "zero"] {
        let out = kcacc()
            .args([
                "sim",
                plan.to_str().unwrap(),
                "--task",
                "stack",
                "--policy",
                policy,
                "--steps",
                "50",
                "--seed",
                "4",
            ])
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{policy}: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("steps 50"), "{stdout}");
    }
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_file(&dir);
    let out = kcacc()
        .args(["sim", plan.to_str().unwrap(), "--task", "nope"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no task `nope`"));

    let out = kcacc()
        .args(["sim", "missing.json", "--task", "stack"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));

    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{ not json").unwrap();
    let out = kcacc()
        .args(["sim", bad.to_str().unwrap(), "--task", "stack"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "a malformed plan is an error found"
    );
    assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
}

#[test]
fn a_trained_policy_runs_from_its_weights_file_and_wrong_files_are_refused() {
    use kcac::rl::{Sac, SacConfig};
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_file(&dir);
    let config = SacConfig {
        hidden: vec![16],
        ..SacConfig::sb3()
    };
    let cpu = candle_core::Device::Cpu;
    let stage = dir.path().join("stage_1_stack");
    std::fs::create_dir_all(&stage).unwrap();
    Sac::new(84, 9, &config, 7, &cpu)
        .unwrap()
        .save_weights(stage.join("weights.safetensors"))
        .unwrap();
    let sim = |policy: &str| {
        kcacc()
            .args(["sim", plan.to_str().unwrap(), "--task", "stack"])
            .args(["--policy", policy, "--steps", "40"])
            .output()
            .unwrap()
    };
    // The stage directory and the file itself; the mean action is deterministic.
    let by_dir = sim(stage.to_str().unwrap());
    let by_file = sim(stage.join("weights.safetensors").to_str().unwrap());
    let text = |o: &std::process::Output| String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        by_dir.status.success(),
        "{}{}",
        text(&by_dir),
        String::from_utf8_lossy(&by_dir.stderr)
    );
    assert!(text(&by_dir).contains("weights.safetensors  seed 0  steps 40"));
    assert_eq!(text(&by_dir), text(&by_file));

    // A full checkpoint is not a weights file; nor is a policy for another task shape.
    let ckpt = dir.path().join("ckpt");
    Sac::new(84, 9, &config, 7, &cpu)
        .unwrap()
        .save_checkpoint(&ckpt)
        .unwrap();
    let o = sim(ckpt.join("learner.safetensors").to_str().unwrap());
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("kcac-sac-weights"), "{err}");
    let small = dir.path().join("small.safetensors");
    Sac::new(3, 1, &config, 7, &cpu)
        .unwrap()
        .save_weights(&small)
        .unwrap();
    let o = sim(small.to_str().unwrap());
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("trained for 3 observations and 1 actions"),
        "{err}"
    );
    let o = sim(dir.path().join("nothing.safetensors").to_str().unwrap());
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_scripted_stack_traces_block_2_resting_on_block_1() {
    // The trace's `block_contact`: nothing while the blocks are apart, block_2's weight
    // pressing down on block_1 once it is stacked (most of it; the fingers still hold some).
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("stack.jsonl");
    let reduced = concat!(env!("CARGO_MANIFEST_DIR"), "/curricula/reduced.kcac");
    let out = kcacc()
        .args(["sim", reduced, "-c", "ladder_reach", "--task", "stack_r"])
        .args(["--policy", "scripted-actions", "--trace"])
        .arg(&trace)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let contact = |v: &serde_json::Value| -> Vec<f64> {
        v["block_contact"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    assert_eq!(contact(&lines[0]), vec![0.0; 3]);
    let last = contact(lines.last().unwrap());
    assert!(last[2] < -0.2, "block_2 on block_1 at the end: {last:?} N");
    assert!(last[0].abs() < 0.2 && last[1].abs() < 0.2, "{last:?} N");
}
