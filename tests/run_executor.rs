//! The stage executor against fakes: transitions at the planned episodes, transfer and
//! parameter switches, complete logs, interrupt + resume reproducing an uninterrupted run,
//! and bad input refused without losing anything.

mod run_support;

use kcac::env::EnvError;
use kcac::plan::{Plan, RunnablePlan, Task};
use kcac::rl::SacConfig;
use kcac::run::{
    self, Agent, AgentError, CheckpointEvery, RunError, RunOptions, SeedOutcome, StopAt,
    TrainingEnv,
};
use run_support::*;
use std::fs;
use std::path::Path;

fn fake_envs(plan: &Plan, task: &Task) -> Result<Box<dyn TrainingEnv>, EnvError> {
    let _ = plan;
    Ok(Box::new(FakeEnv::new(task)))
}

fn fake_agents(
    _obs: usize,
    _act: usize,
    c: &SacConfig,
    seed: u64,
) -> Result<Box<dyn Agent>, AgentError> {
    Ok(Box::new(FakeAgent::new(seed, c, None)))
}

fn opts(out: &Path) -> RunOptions {
    let mut o = RunOptions::new(out);
    o.jobs = 1;
    o
}

fn plan_json_value(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&fs::read(out.join("plan.json")).unwrap()).unwrap()
}

fn finished(summary: &run::RunSummary) -> bool {
    summary
        .seeds
        .iter()
        .all(|(_, o)| matches!(o, SeedOutcome::Finished { .. }))
}

#[test]
fn stages_transition_at_the_planned_episodes_and_carry_weights_and_params() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let plan = three_stage_plan(5);
    let calls = CallLog::default();
    let c2 = calls.clone();
    let agents =
        move |_: usize, _: usize, c: &SacConfig, seed: u64| -> Result<Box<dyn Agent>, AgentError> {
            Ok(Box::new(FakeAgent::new(seed, c, Some(c2.clone()))))
        };
    let summary = run::run(&runnable(&plan), &agents, &fake_envs, &opts(&out)).unwrap();
    assert!(finished(&summary), "{summary:?}");

    let rows = read_csv(&out.join("seed_0/episodes.csv"));
    // reach: 3 fixed; push: success >= 0 over 2 -> fires at its 2nd; place: at most 4.
    assert_eq!(
        column(&rows, "stage"),
        ["1", "1", "1", "2", "2", "3", "3", "3", "3"]
    );
    assert_eq!(
        column(&rows, "stage_episode"),
        ["1", "2", "3", "1", "2", "1", "2", "3", "4"]
    );
    assert_eq!(
        column(&rows, "episode"),
        (1..=9).map(|i| i.to_string()).collect::<Vec<_>>()
    );
    assert_eq!(column(&rows, "task")[3], "push");
    assert_eq!(
        column(&rows, "steps"),
        ["5", "5", "5", "5", "5", "7", "7", "7", "7"]
    );
    assert_eq!(column(&rows, "env_steps").last().unwrap(), "53");
    // Per-component sums add up to the return.
    for r in &rows {
        let get = |k: &str| {
            r.iter()
                .find(|(n, _)| n == k)
                .unwrap()
                .1
                .parse::<f64>()
                .unwrap()
        };
        assert!((get("r_approach") + get("r_bonus") - get("return")).abs() < 1e-9);
    }

    let events = read_events(&out.join("seed_0/events.jsonl"));
    let transitions = events_of(&events, "transition");
    assert_eq!(transitions.len(), 3);
    assert_eq!(transitions[0]["condition"]["kind"], "episodes");
    assert_eq!(transitions[1]["condition"]["kind"], "metric");
    assert_eq!(transitions[1]["stage_episode"], 2);
    assert_eq!(transitions[2]["condition"]["kind"], "at_most");
    assert_eq!(transitions[2]["episode"], 9);

    // Weights: stage k+1 starts from stage k's final weights.
    let ends = events_of(&events, "stage_end");
    let starts = events_of(&events, "stage_start");
    assert_eq!((ends.len(), starts.len()), (3, 3));
    assert_eq!(starts[1]["weights_digest"], ends[0]["weights_digest"]);
    assert_eq!(starts[2]["weights_digest"], ends[1]["weights_digest"]);
    assert_ne!(
        starts[0]["weights_digest"], ends[0]["weights_digest"],
        "stage 1 learned something"
    );
    for k in 1..=3 {
        let task = ["reach", "push", "place"][k - 1];
        assert!(out
            .join(format!("seed_0/checkpoints/stage_{k}_{task}/weights.json"))
            .exists());
    }

    // Params: each stage's learning rate reached the learner.
    assert_eq!(starts[1]["params"], "p2");
    assert_eq!(starts[2]["config"]["learning_rate"], 0.0005);
    let calls = calls.lock().unwrap().clone();
    assert_eq!(
        calls,
        vec![
            Call::New { seed: 0, lr: 0.01 },
            Call::Switch {
                lr: 0.002,
                weights: true
            },
            Call::Switch {
                lr: 0.0005,
                weights: true
            }
        ]
    );

    // Evaluations every 2 stage episodes and at every stage end, 2 episodes each.
    let evals = read_csv(&out.join("seed_0/evals.csv"));
    let rounds: Vec<(String, String)> = column(&evals, "stage")
        .into_iter()
        .zip(column(&evals, "stage_episode"))
        .step_by(2)
        .collect();
    let expect = [("1", "2"), ("1", "3"), ("2", "2"), ("3", "2"), ("3", "4")];
    assert_eq!(rounds, expect.map(|(a, b)| (a.to_string(), b.to_string())));
    assert_eq!(column(&evals, "eval_episode")[..2], ["0", "1"]);

    // plan.json is the plan that ran.
    assert_eq!(plan_json_value(&out), serde_json::to_value(&plan).unwrap());
    assert_eq!(events_of(&events, "finished").len(), 1);
}

#[test]
fn weights_do_not_cross_when_the_plan_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let mut plan = three_stage_plan(4);
    plan.stages[1].transfer.weights = false;
    run::run(
        &runnable(&plan),
        &fake_agents,
        &fake_envs,
        &opts(dir.path()),
    )
    .unwrap();
    let events = read_events(&dir.path().join("seed_0/events.jsonl"));
    let ends = events_of(&events, "stage_end");
    let starts = events_of(&events, "stage_start");
    assert_ne!(starts[1]["weights_digest"], ends[0]["weights_digest"]);
    assert_eq!(starts[2]["weights_digest"], ends[1]["weights_digest"]);
}

/// A CSV file's rows as (column, value) pairs.
type Rows = Vec<Vec<(String, String)>>;

fn episodes_and_evals(out: &Path, seed: u64) -> (Rows, Rows) {
    let e = without_timings(&read_csv(&out.join(format!("seed_{seed}/episodes.csv"))));
    let v: Vec<_> = read_csv(&out.join(format!("seed_{seed}/evals.csv")))
        .into_iter()
        .map(|r| r.into_iter().filter(|(k, _)| k != "wall_s").collect())
        .collect();
    (e, v)
}

fn final_digest(out: &Path, seed: u64) -> serde_json::Value {
    let events = read_events(&out.join(format!("seed_{seed}/events.jsonl")));
    events_of(&events, "stage_end").last().unwrap()["weights_digest"].clone()
}

#[test]
fn interrupted_and_resumed_runs_equal_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let mut plan = three_stage_plan(6);
    plan.seeds = vec![3, 4];
    let whole = dir.path().join("whole");
    let summary = run::run(&runnable(&plan), &fake_agents, &fake_envs, &opts(&whole)).unwrap();
    assert!(finished(&summary));

    // Interrupt mid-episode (step 8 is inside episode 2), then inside stage 2, then during
    // an evaluation round's first episode (stage 3 evaluates after its 2nd episode), with
    // two seeds on two threads; resume each time.
    let parts = dir.path().join("parts");
    let mut stops = vec![(8u64, false), (26, false), (46, true)]
        .into_iter()
        .map(|(env_steps, in_evaluation)| StopAt {
            env_steps,
            in_evaluation,
        });
    let mut o = opts(&parts);
    o.jobs = 2;
    o.stop_at = stops.next();
    let first = run::run(&runnable(&plan), &fake_agents, &fake_envs, &o).unwrap();
    assert!(first.interrupted(), "{first:?}");
    let mut sessions = 1;
    loop {
        let mut o = opts(&parts);
        o.jobs = 2;
        o.resume = true;
        o.stop_at = stops.next();
        let s = run::run(&runnable(&plan), &fake_agents, &fake_envs, &o).unwrap();
        assert!(s.resumed);
        sessions += 1;
        assert!(s.failures().next().is_none(), "{s:?}");
        if !s.interrupted() {
            break;
        }
        assert!(sessions < 10);
    }
    assert_eq!(sessions, 4);
    let mut kinds = std::collections::HashSet::new();
    for seed in [3, 4] {
        assert_eq!(
            episodes_and_evals(&parts, seed),
            episodes_and_evals(&whole, seed),
            "seed {seed}"
        );
        assert_eq!(final_digest(&parts, seed), final_digest(&whole, seed));
        let events = read_events(&parts.join(format!("seed_{seed}/events.jsonl")));
        assert!(!events_of(&events, "resumed").is_empty());
        for e in events_of(&events, "interrupted") {
            kinds.insert(if e["partial_steps"].is_number() {
                "mid-episode"
            } else if e["during"] == "evaluation" {
                "evaluation"
            } else {
                "between episodes"
            });
        }
    }
    assert!(
        kinds.contains("mid-episode") && kinds.contains("evaluation"),
        "{kinds:?}"
    );
    // A finished run resumed again has nothing to do.
    let mut o = opts(&parts);
    o.resume = true;
    let s = run::run(&runnable(&plan), &fake_agents, &fake_envs, &o).unwrap();
    assert!(s
        .seeds
        .iter()
        .all(|(_, o)| matches!(o, SeedOutcome::AlreadyFinished)));
}

#[test]
fn resume_after_a_crash_discards_what_came_after_the_last_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let plan = three_stage_plan(5);
    let whole = dir.path().join("whole");
    run::run(&runnable(&plan), &fake_agents, &fake_envs, &opts(&whole)).unwrap();

    let crashed = dir.path().join("crashed");
    let mut o = opts(&crashed);
    o.checkpoint_every = CheckpointEvery::Episodes(1000);
    o.stop_at = Some(StopAt {
        env_steps: 12,
        in_evaluation: false,
    });
    run::run(&runnable(&plan), &fake_agents, &fake_envs, &o).unwrap();
    // Simulate kill -9 after more progress than the checkpoint knows: extra complete rows
    // and a torn last line, in every log.
    let seed_dir = crashed.join("seed_0");
    let mut eps = fs::read_to_string(seed_dir.join("episodes.csv")).unwrap();
    let last = eps.lines().last().unwrap().to_string();
    eps.push_str(&format!("{last}\n1,1,rea"));
    fs::write(seed_dir.join("episodes.csv"), eps).unwrap();
    let mut ev = fs::read_to_string(seed_dir.join("events.jsonl")).unwrap();
    ev.push_str("{\"event\":\"trans");
    fs::write(seed_dir.join("events.jsonl"), ev).unwrap();
    let mut o = opts(&crashed);
    o.resume = true;
    let s = run::run(&runnable(&plan), &fake_agents, &fake_envs, &o).unwrap();
    assert!(finished(&s));
    assert_eq!(
        episodes_and_evals(&crashed, 0),
        episodes_and_evals(&whole, 0)
    );
    read_events(&seed_dir.join("events.jsonl")); // every line parses
}

#[test]
fn a_plan_the_simulator_cannot_set_up_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let plan = three_stage_plan(5);
    let envs = |p: &Plan, t: &Task| -> Result<Box<dyn TrainingEnv>, EnvError> {
        if t.name == "place" {
            Err(EnvError::Setup {
                what: "goal_2 lies outside the arena".into(),
            })
        } else {
            fake_envs(p, t)
        }
    };
    let err = run::run(&runnable(&plan), &fake_agents, &envs, &opts(&out)).unwrap_err();
    assert!(matches!(err, RunError::EnvSetup { stage: 3, .. }), "{err}");
    assert!(err.to_string().contains("outside the arena"), "{err}");
    assert!(err.to_string().contains("`place`"), "{err}");
    assert!(!out.exists());

    let mut bad = three_stage_plan(5);
    bad.stages[1].task = "juggle".into();
    let err = RunnablePlan::new(bad).unwrap_err();
    assert!(err.to_string().contains("`juggle`"), "{err}");
    assert!(!out.exists());
}

#[test]
fn an_output_dir_with_another_run_is_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let plan = three_stage_plan(4);
    run::run(&runnable(&plan), &fake_agents, &fake_envs, &opts(&out)).unwrap();
    let before = fs::read(out.join("seed_0/episodes.csv")).unwrap();

    let mut other = three_stage_plan(4);
    other.stages[0].params = params("p1", "0.5");
    let err = run::run(&runnable(&other), &fake_agents, &fake_envs, &opts(&out)).unwrap_err();
    assert!(matches!(err, RunError::DifferentRun { .. }), "{err}");
    assert!(err.to_string().contains("stages"), "{err}");
    // Same plan without --resume: refused too, and says what to do.
    let err = run::run(&runnable(&plan), &fake_agents, &fake_envs, &opts(&out)).unwrap_err();
    assert!(err.to_string().contains("--resume"), "{err}");
    // --resume of a different plan is refused as well.
    let mut o = opts(&out);
    o.resume = true;
    assert!(run::run(&runnable(&other), &fake_agents, &fake_envs, &o).is_err());
    assert_eq!(
        fs::read(out.join("seed_0/episodes.csv")).unwrap(),
        before,
        "nothing lost"
    );

    // A directory of unrelated files is not a run.
    let junk = dir.path().join("junk");
    fs::create_dir_all(&junk).unwrap();
    fs::write(junk.join("notes.txt"), "mine").unwrap();
    let err = run::run(&runnable(&plan), &fake_agents, &fake_envs, &opts(&junk)).unwrap_err();
    assert!(matches!(err, RunError::NotARunDir { .. }), "{err}");

    let mut o = opts(&out);
    o.force = true;
    let s = run::run(&runnable(&other), &fake_agents, &fake_envs, &o).unwrap();
    assert!(finished(&s));
    assert_eq!(plan_json_value(&out), serde_json::to_value(&other).unwrap());
    let mut o = opts(&junk);
    o.force = true;
    run::run(&runnable(&plan), &fake_agents, &fake_envs, &o).unwrap();
    assert_eq!(
        fs::read_to_string(junk.join("notes.txt")).unwrap(),
        "mine",
        "--force removes only run files"
    );
}

fn interrupted_run(out: &Path, plan: &Plan, at: u64) {
    let mut o = opts(out);
    o.stop_at = Some(StopAt {
        env_steps: at,
        in_evaluation: false,
    });
    assert!(run::run(&runnable(plan), &fake_agents, &fake_envs, &o)
        .unwrap()
        .interrupted());
}

fn resume(out: &Path, plan: &Plan) -> Result<run::RunSummary, RunError> {
    let mut o = opts(out);
    o.resume = true;
    run::run(&runnable(plan), &fake_agents, &fake_envs, &o)
}

fn seed_error(s: &run::RunSummary) -> String {
    s.failures()
        .next()
        .map(|(_, e)| e.to_string())
        .unwrap_or_default()
}

#[test]
fn missing_or_corrupt_checkpoints_are_clear_errors_and_lose_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let plan = three_stage_plan(5);
    let out = dir.path().join("run");
    interrupted_run(&out, &plan, 13);
    let seed_dir = out.join("seed_0");
    let logs_before = fs::read(seed_dir.join("episodes.csv")).unwrap();
    let cp = seed_dir.join("checkpoints");

    // A corrupt state file.
    let state = cp.join("latest/state.json");
    let good_state = fs::read(&state).unwrap();
    fs::write(&state, b"{\"format\": 1, \"seed\"").unwrap();
    let s = resume(&out, &plan).unwrap();
    let e = seed_error(&s);
    assert!(e.contains("corrupt") && e.contains("state.json"), "{e}");
    fs::write(&state, &good_state).unwrap();

    // A corrupt learner checkpoint.
    let agent_file = cp.join("latest/agent/fake_agent.json");
    let good_agent = fs::read(&agent_file).unwrap();
    fs::write(&agent_file, b"garbage").unwrap();
    let e = seed_error(&resume(&out, &plan).unwrap());
    assert!(e.contains("learner's checkpoint"), "{e}");
    fs::write(&agent_file, &good_agent).unwrap();

    // The checkpoint of another plan.json.
    let mut other_state: serde_json::Value = serde_json::from_slice(&good_state).unwrap();
    other_state["plan_sha256"] = "ab".repeat(32).into();
    fs::write(&state, serde_json::to_vec(&other_state).unwrap()).unwrap();
    let e = seed_error(&resume(&out, &plan).unwrap());
    assert!(e.contains("different plan"), "{e}");
    fs::write(&state, &good_state).unwrap();

    // No checkpoint at all.
    fs::rename(cp.join("latest"), dir.path().join("latest")).unwrap();
    fs::rename(cp.join("previous"), dir.path().join("previous")).unwrap();
    let e = seed_error(&resume(&out, &plan).unwrap());
    assert!(e.contains("no checkpoint"), "{e}");
    assert_eq!(
        fs::read(seed_dir.join("episodes.csv")).unwrap(),
        logs_before,
        "nothing lost"
    );

    // Only `previous` (a crash while rotating): it is used.
    fs::rename(dir.path().join("previous"), cp.join("previous")).unwrap();
    let s = resume(&out, &plan).unwrap();
    assert!(finished(&s), "{s:?}");
    let events = read_events(&seed_dir.join("events.jsonl"));
    assert_eq!(
        events_of(&events, "resumed")[0]["fell_back_to_previous"],
        true
    );
    let whole = dir.path().join("whole");
    run::run(&runnable(&plan), &fake_agents, &fake_envs, &opts(&whole)).unwrap();
    assert_eq!(episodes_and_evals(&out, 0), episodes_and_evals(&whole, 0));
}

#[test]
fn a_write_failure_stops_the_seed_cleanly_and_a_resume_completes_it() {
    let dir = tempfile::tempdir().unwrap();
    let plan = three_stage_plan(5);
    let out = dir.path().join("run");
    interrupted_run(&out, &plan, 7);
    // Block the directory stage 1's weights go to.
    let blocker = out.join("seed_0/checkpoints/stage_1_reach");
    fs::write(&blocker, "in the way").unwrap();
    let s = resume(&out, &plan).unwrap();
    let e = seed_error(&s);
    assert!(e.contains("stage_1_reach"), "{e}");
    // Logs stay complete and parse; the failure is logged.
    let rows = read_csv(&out.join("seed_0/episodes.csv"));
    assert_eq!(rows.len(), 3);
    let events = read_events(&out.join("seed_0/events.jsonl"));
    assert_eq!(events_of(&events, "error").len(), 1);
    fs::remove_file(&blocker).unwrap();
    assert!(finished(&resume(&out, &plan).unwrap()));
    let whole = dir.path().join("whole");
    run::run(&runnable(&plan), &fake_agents, &fake_envs, &opts(&whole)).unwrap();
    assert_eq!(episodes_and_evals(&out, 0), episodes_and_evals(&whole, 0));
}

#[test]
fn environment_errors_end_the_episode_and_repeated_ones_stop_the_seed() {
    let dir = tempfile::tempdir().unwrap();
    let plan = three_stage_plan(5);
    let envs = |_: &Plan, t: &Task| -> Result<Box<dyn TrainingEnv>, EnvError> {
        let mut e = FakeEnv::new(t);
        if t.name == "reach" {
            e.fail_at_step = Some(2);
        }
        Ok(Box::new(e))
    };
    let s = run::run(&runnable(&plan), &fake_agents, &envs, &opts(dir.path())).unwrap();
    let e = seed_error(&s);
    assert!(
        e.contains("fake divergence") && e.contains("`reach`"),
        "{e}"
    );
    let rows = read_csv(&dir.path().join("seed_0/episodes.csv"));
    assert_eq!(
        column(&rows, "ended"),
        ["env_error", "env_error", "env_error"]
    );
    assert_eq!(column(&rows, "steps")[0], "2");
    let events = read_events(&dir.path().join("seed_0/events.jsonl"));
    let errors = events_of(&events, "env_error");
    // Three training episodes, and both episodes of the evaluation after episode 2.
    assert_eq!(
        errors
            .iter()
            .filter(|e| e["stage_episode"].is_number())
            .count(),
        3
    );
    assert_eq!(
        errors
            .iter()
            .filter(|e| e["evaluation"].is_number())
            .count(),
        2
    );
}
