//! The learning levers of a stage on the real world and learner: demonstrations (`demos N`
//! of a `script`) go into the learner's demonstration buffer and count as environment
//! steps; scripted starts begin a share of the training episodes along a scripted episode,
//! logged in `start_step`; and an interrupted run with both resumes to the same episodes.

mod run_support;

use candle_core::Device;
use kcac::num::Num;
use kcac::plan::{compile_file, Plan, Script};
use kcac::rl::SacConfig;
use kcac::run::backends::{task_env, SacAgent};
use kcac::run::{self, Agent, AgentError, RunOptions, SeedOutcome, StopAt};
use run_support::*;
use std::path::Path;

fn sac(obs: usize, act: usize, c: &SacConfig, seed: u64) -> Result<Box<dyn Agent>, AgentError> {
    Ok(Box::new(SacAgent::new(obs, act, c, seed, &Device::Cpu)?))
}

/// lift with 2 demonstrations and scripted starts on half the episodes, 6 short episodes,
/// a tiny learner.
fn lever_plan() -> Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/lift_levers.kcac");
    let mut plan = compile_file(&path, Some("lift_demos_starts")).unwrap();
    plan.seeds = vec![7];
    set_transition(
        &mut plan,
        0,
        kcac::plan::Transition::Episodes { episodes: 6 },
    );
    let p = &mut plan.stages[0].params;
    p.demos = 2;
    p.hidden = vec![16];
    p.batch_size = 16;
    p.learning_starts = 32;
    p.scripted_starts = Some(Num::parse("0.5").unwrap());
    assert_eq!(p.script, Some(Script::Lift));
    plan.evaluation.every_episodes = 3;
    plan
}

fn opts(out: &Path) -> RunOptions {
    let mut o = RunOptions::new(out);
    o.jobs = 1;
    o
}

#[test]
fn demonstrations_and_scripted_starts_count_every_step_and_resume_exactly() {
    let plan = lever_plan();
    let episode_steps = plan
        .tasks
        .iter()
        .find(|t| t.name == "lift_r")
        .unwrap()
        .episode_steps;
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let s = run::run(&runnable(&plan), &sac, &task_env, &opts(&whole)).unwrap();
    assert!(
        matches!(s.seeds[0].1, SeedOutcome::Finished { .. }),
        "{s:?}"
    );

    let events = read_events(&whole.join("seed_7/events.jsonl"));
    let demos = events_of(&events, "demonstrations");
    assert_eq!(demos.len(), 1, "{events:?}");
    let demo_steps = demos[0]["steps"].as_u64().unwrap();
    assert_eq!(demo_steps, 2 * u64::from(episode_steps));
    // The scripted lift solves its task through the learner's interface.
    assert_eq!(demos[0]["success"].as_f64().unwrap(), 1.0);

    let rows = read_csv(&whole.join("seed_7/episodes.csv"));
    let starts: Vec<u32> = column(&rows, "start_step")
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let steps: Vec<u32> = column(&rows, "steps")
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(starts.len(), 6);
    assert!(
        starts.iter().any(|&k| k > 0),
        "no scripted start in 6 episodes: {starts:?}"
    );
    assert!(
        starts.contains(&0),
        "every episode started scripted: {starts:?}"
    );
    for (k, n) in starts.iter().zip(&steps) {
        // The learner takes over where the script stopped; the episode keeps its length.
        assert_eq!(k + n, episode_steps);
    }
    // Every environment step is counted: demonstrations, scripted prefixes, the learner's.
    let env_steps: u64 = column(&rows, "env_steps").last().unwrap().parse().unwrap();
    assert_eq!(env_steps, demo_steps + 6 * u64::from(episode_steps));

    // Interrupted inside the demonstrations' aftermath and inside a scripted-start episode,
    // then resumed: the same episodes.
    let parts = dir.path().join("parts");
    for (stop, resume) in [(demo_steps + 40, false), (demo_steps + 400, true)] {
        let mut o = opts(&parts);
        o.resume = resume;
        o.stop_at = Some(StopAt {
            env_steps: stop,
            in_evaluation: false,
        });
        assert!(run::run(&runnable(&plan), &sac, &task_env, &o)
            .unwrap()
            .interrupted());
    }
    let mut o = opts(&parts);
    o.resume = true;
    let s = run::run(&runnable(&plan), &sac, &task_env, &o).unwrap();
    assert!(
        matches!(s.seeds[0].1, SeedOutcome::Finished { .. }),
        "{s:?}"
    );
    assert_eq!(
        without_timings(&read_csv(&parts.join("seed_7/episodes.csv"))),
        without_timings(&rows)
    );
}

#[test]
fn a_stage_without_levers_logs_as_before() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/lift_levers.kcac");
    let plan = compile_file(&path, Some("lift_base")).unwrap();
    let header = String::from_utf8(run::episodes_header(&plan.basis).unwrap()).unwrap();
    assert!(!header.contains("start_step"), "{header}");
}
