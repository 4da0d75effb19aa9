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
