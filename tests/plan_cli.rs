//! `kcacc plan | explain | similarity | generate` from the outside: outputs, files and exit
//! codes (0 clean, 1 errors or no answer, 2 usage or I/O).

mod cli_support;
use cli_support::{kcacc, stderr, stdout};

use std::path::Path;
use std::process::Output;

fn code(o: &Output) -> i32 {
    o.status.code().expect("an exit code")
}

#[test]
fn plan_prints_the_golden_bytes_and_writes_files() {
    let o = kcacc(&["plan", "tests/golden/cases/mixed.kcac"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let golden = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/plans/cases/mixed__mixed.json"),
    )
    .expect("the golden exists");
    assert_eq!(stdout(&o), golden);

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.json");
    let o = kcacc(&[
        "plan",
        "tests/golden/cases/boundaries.kcac",
        "--curriculum",
        "at_045",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("curriculum `at_045`, 2 stage(s)"),
        "{}",
        stderr(&o)
    );
    // A plan file is accepted back (validated) and printed unchanged.
    let again = kcacc(&["plan", out.to_str().unwrap()]);
    assert_eq!(code(&again), 0, "{}", stderr(&again));
    assert_eq!(stdout(&again), std::fs::read_to_string(&out).unwrap());
}

#[test]
fn plan_errors_and_exit_codes() {
    let o = kcacc(&["plan", "tests/golden/cases/boundaries.kcac"]);
    assert_eq!(code(&o), 1);
    assert!(
        stderr(&o).contains("pick one with --curriculum"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("at_045"), "{}", stderr(&o));

    let o = kcacc(&["plan", "tests/golden/cases/boundaries.kcac", "-c", "nope"]);
    assert_eq!(code(&o), 1);
    assert!(
        stderr(&o).contains("no curriculum `nope`"),
        "{}",
        stderr(&o)
    );

    let o = kcacc(&["plan", "no/such/file.kcac"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));

    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.kcac");
    std::fs::write(&bad, "task t {\n  reward = 1 nothing\n}\n").unwrap();
    let o = kcacc(&["plan", bad.to_str().unwrap()]);
    assert_eq!(code(&o), 1);
    assert!(stderr(&o).contains("nothing"), "{}", stderr(&o));

    let json = dir.path().join("bad.json");
    std::fs::write(&json, "{\"kcac_plan\": 2}").unwrap();
    let o = kcacc(&["plan", json.to_str().unwrap()]);
    assert_eq!(code(&o), 1);
    assert!(
        stderr(&o)
            .contains("plan schema 2 is newer than this kcacc understands (1); upgrade kcacc"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn explain_says_why() {
    let o = kcacc(&["explain", "tests/golden/cases/mixed.kcac"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("curriculum mixed"), "{s}");
    // One row per stage.
    for row in [
        "grasp  300 episodes",
        "pick   until success >= 0.8 over 20, at most 1200 episodes",
        "stack  2000 episodes",
    ] {
        assert!(s.contains(row), "missing {row:?} in\n{s}");
    }
    assert!(s.contains("sim(grasp, pick) = 0.500 fires"), "{s}");
    assert!(s.contains("curricula/paper.kcac:"), "{s}");
    assert!(s.contains("the curriculum's `default`"), "{s}");
    assert!(s.contains("written on the stage"), "{s}");
    assert!(s.contains("transfer weights, buffer"), "{s}");
    assert!(s.contains("pre-training: 1500 episodes"), "{s}");

    let o = kcacc(&["explain", "curricula/paper.kcac"]);
    assert_eq!(code(&o), 1);
    assert!(
        stderr(&o).contains("declares no curriculum"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn similarity_json_has_the_documented_shape() {
    let o = kcacc(&["similarity", "curricula/paper.kcac", "--format", "json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, ["basis", "tasks", "presence", "matrix"]);
    let tasks: Vec<&str> = v["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    let idx = |t: &str| tasks.iter().position(|x| *x == t).unwrap();
    let m = |a: &str, b: &str| v["matrix"][idx(a)][idx(b)].as_f64().unwrap();
    assert_eq!(format!("{:.3}", m("grasp", "stack")), "0.408");
    assert_eq!(format!("{:.3}", m("grasp", "pick")), "0.500");
    assert_eq!(format!("{:.3}", m("pick", "stack")), "0.816");
    let basis_len = v["basis"].as_array().unwrap().len();
    for t in &tasks {
        assert_eq!(v["presence"][t].as_array().unwrap().len(), basis_len);
    }
    assert_eq!(
        v["presence"]["grasp"].as_array().unwrap()[..8],
        serde_json::json!([1, 1, 0, 1, 0, 1, 0, 0])
            .as_array()
            .unwrap()[..]
    );

    let o = kcacc(&["similarity", "curricula/paper.kcac"]);
    assert_eq!(code(&o), 0);
    let s = stdout(&o);
    assert!(
        s.contains("cosine similarity") && s.contains("0.816"),
        "{s}"
    );

    let o = kcacc(&[
        "similarity",
        "curricula/paper.kcac",
        "--metric",
        "jaccard",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    // grasp ∩ pick = {end, goal1}, grasp ∪ pick = 6 components.
    assert_eq!(v["tasks"][1], "grasp");
    assert_eq!(v["tasks"][3], "pick");
    assert_eq!(v["matrix"][1][3].as_f64().unwrap(), 2.0 / 6.0);
}

#[test]
fn generate_ranks_the_paper_chains_and_emits_a_curriculum_that_checks() {
    let o = kcacc(&[
        "generate",
        "curricula/paper.kcac",
        "--target",
        "stack",
        "--from",
        "grasp,pick",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let s = stdout(&o);
    let pos = |needle: &str| {
        s.find(needle)
            .unwrap_or_else(|| panic!("missing {needle:?} in\n{s}"))
    };
    // Fewest pre-training episodes first.
    assert!(
        pos("grasp → stack ") < pos("pick → stack ")
            && pos("pick → stack ") < pos("grasp → pick → stack"),
        "{s}"
    );
    assert!(s.contains("300 + 1200"), "{s}");
    assert!(s.contains("3 chain(s) shown of 3 valid chain(s)"), "{s}");

    // Emitted for appending: the file plus the block checks clean and schedules the same.
    let o = kcacc(&[
        "generate",
        "curricula/paper.kcac",
        "--target",
        "stack",
        "--from",
        "grasp,pick",
        "--max-stages",
        "3",
        "--emit",
        "kcac",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let block = stdout(&o);
    assert!(block.contains("curriculum stack_generated {"), "{block}");
    let dir = tempfile::tempdir().unwrap();
    let appended = dir.path().join("appended.kcac");
    let paper =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/paper.kcac"))
            .unwrap();
    std::fs::write(&appended, format!("{paper}\n{block}")).unwrap();
    let check = kcac::check::check_files(std::slice::from_ref(&appended));
    // Clean: no error anywhere and no warning about the generated block (the paper's file
    // has unused-declaration warnings of its own when it is the root).
    assert_eq!(check.error_count(), 0, "{:?}", check.diagnostics);
    for d in &check.diagnostics {
        let at = d.primary.as_ref().map_or(0, |l| l.span.start);
        assert!(
            at < paper.len(),
            "a diagnostic about the generated block: {d}"
        );
    }
    let p = kcac::plan::compile_file(&appended, Some("stack_generated")).unwrap();
    let lens: Vec<u32> = p.stages.iter().map(|s| s.max_episodes).collect();
    assert_eq!(lens, [60, 2500]);

    // Written to a file: it imports the source and checks clean on its own.
    let out = dir.path().join("sub/gen.kcac");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let o = kcacc(&[
        "generate",
        "curricula/paper.kcac",
        "--target",
        "stack",
        "--from",
        "grasp,pick",
        "--emit",
        "kcac",
        "--as",
        "mine",
        "--final-episodes",
        "900",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("import \""), "{text}");
    let check = kcac::check::check_files(std::slice::from_ref(&out));
    assert_eq!(check.error_count(), 0, "{:?}", check.diagnostics);
    for d in &check.diagnostics {
        let in_generated = d.file.as_ref().is_some_and(|f| f.path == out);
        assert!(!in_generated, "a diagnostic about the generated file: {d}");
    }
    let p = kcac::plan::compile_file(&out, Some("mine")).unwrap();
    assert_eq!(p.stages.last().unwrap().max_episodes, 900);

    // As a plan.
    let o = kcacc(&[
        "generate",
        "curricula/paper.kcac",
        "--target",
        "stack",
        "--from",
        "pick",
        "--emit",
        "plan",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let plan = kcac::plan::parse_plan(&stdout(&o), Path::new("stdout")).expect("a valid plan");
    assert_eq!(
        plan.stages
            .iter()
            .map(|s| s.max_episodes)
            .collect::<Vec<_>>(),
        [1200, 2500]
    );
    assert_eq!(plan.stages[1].params.name, "lr_1e5");
}

#[test]
fn generate_without_a_valid_chain_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("clone.kcac");
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/paper.kcac");
    std::fs::write(
        &f,
        format!(
            "import \"{}\"\n\n/// The stacking reward on another layout: no sub-task by its components.\ntask stack_far extends stack {{\n  block_2 = [0.1, 0.1, 0.0325]\n}}\n\ngenerate clones {{\n  target stack\n  from stack_far\n  rules paper\n}}\n",
            paper.display()
        ),
    )
    .unwrap();
    let o = kcacc(&["generate", f.to_str().unwrap(), "--name", "clones"]);
    assert_eq!(code(&o), 1, "{}\n{}", stdout(&o), stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("no valid chain ends in `stack`"), "{e}");
    assert!(
        e.contains("stack_far → stack does not raise similarity to the target (1.000 → 1.000)"),
        "{e}"
    );

    let o = kcacc(&["generate", f.to_str().unwrap(), "--name", "nope"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("no generate block `nope`; the file declares: clones"),
        "{}",
        stderr(&o)
    );
    let o = kcacc(&["generate", "curricula/paper.kcac"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--target TASK"), "{}", stderr(&o));
}

/// A reader that has gone away (`kcacc plan f.kcac | head -c 0`) ends `plan` as it ends any
/// Unix filter, by SIGPIPE and without a word on stderr; before, `print!` panicked on the
/// broken pipe. The pipe's read end is closed before kcacc starts, so its first write fails.
#[cfg(unix)]
#[test]
fn plan_into_a_closed_pipe_ends_quietly_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::{Command, Stdio};
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_kcacc"))
        .args(["plan", "curricula/stack_gate.kcac", "-c", "a_way"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("kcacc runs");
    assert_eq!(
        o.status.signal(),
        Some(libc::SIGPIPE),
        "{:?}: {}",
        o.status,
        stderr(&o)
    );
    assert_eq!(stderr(&o), "");
}
