//! `kcacc run` and `kcacc report` end to end on the real simulator and SAC, with a tiny
//! curriculum (8-step episodes, a 16-unit network): transitions at the planned episodes,
//! weights carried over, parameters switched, complete logs, interrupt + resume equal to
//! an uninterrupted run, and bad input refused with clear messages.

mod cli_support;
use cli_support::{kcacc, text};

mod run_support;

use run_support::*;
use std::path::{Path, PathBuf};
use std::process::Output;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/run_fixtures")
        .join(name)
}

/// Both seeds' episode logs equal, timings aside.
fn assert_same_episodes(a: &Path, b: &Path) {
    for seed in [0, 1] {
        let f = format!("seed_{seed}/episodes.csv");
        assert_eq!(
            without_timings(&read_csv(&a.join(&f))),
            without_timings(&read_csv(&b.join(&f))),
            "{f}"
        );
    }
}

fn run_tiny(out: &Path, extra: &[&str]) -> Output {
    let tiny = fixture("tiny.kcac");
    let mut args = vec![
        "run",
        tiny.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    kcacc(&args)
}

#[test]
fn a_tiny_curriculum_runs_resumes_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let o = run_tiny(&whole, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("seed 1: finished"), "{}", text(&o));

    for seed in [0, 1] {
        let rows = read_csv(&whole.join(format!("seed_{seed}/episodes.csv")));
        // reach for 3 episodes, then lift until an impossible success, at most 3.
        assert_eq!(column(&rows, "stage"), ["1", "1", "1", "2", "2", "2"]);
        assert_eq!(column(&rows, "task")[3], "lift");
        assert!(column(&rows, "steps").iter().all(|s| s == "8"));
        assert!(column(&rows, "r_end")
            .iter()
            .all(|v| v.parse::<f64>().is_ok()));
        let events = read_events(&whole.join(format!("seed_{seed}/events.jsonl")));
        let starts = events_of(&events, "stage_start");
        let ends = events_of(&events, "stage_end");
        assert_eq!(
            starts[1]["weights_digest"], ends[0]["weights_digest"],
            "weights carried over"
        );
        assert_eq!(starts[0]["config"]["batch_size"], 8);
        assert_eq!(starts[1]["config"]["batch_size"], 4, "stage 2's params");
        assert_eq!(starts[1]["config"]["learning_rate"], 1e-4);
        let t = events_of(&events, "transition");
        assert_eq!(t[1]["condition"]["kind"], "at_most");
        assert!(whole
            .join(format!(
                "seed_{seed}/checkpoints/stage_1_reach/weights.safetensors"
            ))
            .exists());
        let evals = read_csv(&whole.join(format!("seed_{seed}/evals.csv")));
        assert_eq!(column(&evals, "stage_episode"), ["2", "3", "2", "3"]);
        // The stage's saved weights, replayed by `kcacc sim`, give the return of the stage's
        // last (deterministic) evaluation: the same policy, the same world.
        let weights = whole.join(format!("seed_{seed}/checkpoints/stage_1_reach"));
        let o = kcacc(&[
            "sim",
            whole.join("plan.json").to_str().unwrap(),
            "--task",
            "reach",
            "--policy",
            weights.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let replayed: f64 = text(&o)
            .lines()
            .find_map(|l| l.trim().strip_prefix("return"))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("no return line: {}", text(&o)));
        let evaluated: f64 = column(&evals, "return")[1].parse().unwrap();
        assert!(
            (replayed - evaluated).abs() < 1e-5,
            "sim {replayed} vs last stage-1 evaluation {evaluated}"
        );
    }
    let plan: serde_json::Value =
        serde_json::from_slice(&std::fs::read(whole.join("plan.json")).unwrap()).unwrap();
    assert_eq!(plan["curriculum"], "tiny");

    // Interrupted mid-episode (step 20 of seed 0 is in episode 3), resumed from the run
    // directory alone.
    let parts = dir.path().join("parts");
    let o = run_tiny(&parts, &["--jobs", "1", "--stop-after-steps", "20"]);
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    assert!(text(&o).contains("--resume"), "{}", text(&o));
    let o = kcacc(&["run", parts.to_str().unwrap(), "--resume", "--quiet"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_same_episodes(&parts, &whole);

    // A corrupt newest checkpoint is refused with a way out: the one before it, once the
    // newest is moved aside, resumes to the same episodes.
    let torn = dir.path().join("torn");
    let o = run_tiny(&torn, &["--jobs", "1", "--stop-after-steps", "20"]);
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    let checkpoints = torn.join("seed_0/checkpoints");
    std::fs::write(checkpoints.join("latest/state.json"), "{\"format\": 1,").unwrap();
    let o = kcacc(&["run", torn.to_str().unwrap(), "--resume", "--quiet"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("state.json is corrupt"), "{}", text(&o));
    assert!(
        text(&o).contains("help: the checkpoint before it"),
        "{}",
        text(&o)
    );
    std::fs::rename(checkpoints.join("latest"), checkpoints.join("latest.bad")).unwrap();
    let o = kcacc(&["run", torn.to_str().unwrap(), "--resume", "--quiet"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_same_episodes(&torn, &whole);

    // The same plan again without --resume is refused; --force starts over.
    let o = run_tiny(&whole, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("--resume"), "{}", text(&o));

    let o = kcacc(&[
        "report",
        whole.to_str().unwrap(),
        parts.to_str().unwrap(),
        "--out",
        dir.path().join("rep").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("| tiny (whole) | 2 | 3 |"),
        "{}",
        text(&o)
    );
    assert!(dir.path().join("rep/success.png").exists());
    assert!(dir.path().join("rep/return.png").exists());
    let o = kcacc(&["report", whole.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(whole.join("report/summary.md").exists());
    // One evaluation episode of each stage's final weights, drawn and shown (docs/render.md).
    let summary = std::fs::read_to_string(whole.join("report/summary.md")).unwrap();
    assert!(summary.contains("\n## What the policies do\n"), "{summary}");
    for (k, task) in [(1, "reach"), (2, "lift")] {
        let gif = format!("episodes/whole_stage_{k}_{task}.gif");
        assert!(summary.contains(&format!("]({gif})")), "{summary}");
        assert!(std::fs::read(whole.join("report").join(&gif))
            .unwrap()
            .starts_with(b"GIF89a"));
    }
    let plain = dir.path().join("plain");
    let o = kcacc(&[
        "report",
        whole.to_str().unwrap(),
        "--out",
        plain.to_str().unwrap(),
        "--no-render",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let summary = std::fs::read_to_string(plain.join("summary.md")).unwrap();
    assert!(!summary.contains("What the policies do") && !plain.join("episodes").exists());
}

#[test]
fn bad_input_is_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("away");
    let outside = fixture("outside.kcac");
    let o = kcacc(&[
        "run",
        outside.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("cannot be set up"), "{}", text(&o));
    assert!(!out.exists(), "nothing written");

    let broken = dir.path().join("broken.kcac");
    std::fs::write(&broken, "task t {\n  reward = 1 nothing\n}\n").unwrap();
    let o = kcacc(&[
        "run",
        broken.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("nothing"), "{}", text(&o));

    let o = kcacc(&["run", dir.path().to_str().unwrap(), "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("plan.json"), "{}", text(&o));

    let o = run_tiny(&out, &["--checkpoint-every", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));

    if !cfg!(feature = "cuda") {
        let o = run_tiny(&out, &["--device", "cuda"]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("cuda"), "{}", text(&o));
    }

    let o = kcacc(&["report", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("not a run directory"), "{}", text(&o));
}
