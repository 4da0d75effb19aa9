//! The executor driving the real SAC learner (tiny networks) on the fake task environment:
//! weights really cross stage boundaries, parameters switch, and an interrupted + resumed
//! run reproduces the uninterrupted one bit for bit (learner checkpoints included).

mod run_support;

use candle_core::Device;
use kcac::env::EnvError;
use kcac::plan::{Plan, Task};
use kcac::rl::SacConfig;
use kcac::run::backends::{weights_digest_of, SacAgent, STAGE_WEIGHTS};
use kcac::run::{self, Agent, AgentError, RunOptions, SeedOutcome, StopAt, TrainingEnv};
use run_support::*;
use std::fs;
use std::path::Path;

fn envs(_: &Plan, task: &Task) -> Result<Box<dyn TrainingEnv>, EnvError> {
    Ok(Box::new(FakeEnv::new(task)))
}

fn sac(obs: usize, act: usize, c: &SacConfig, seed: u64) -> Result<Box<dyn Agent>, AgentError> {
    Ok(Box::new(SacAgent::new(obs, act, c, seed, &Device::Cpu)?))
}

fn opts(out: &Path) -> RunOptions {
    let mut o = RunOptions::new(out);
    o.jobs = 1;
    o
}

#[test]
fn sac_weights_cross_stages_and_resume_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let mut plan = three_stage_plan(12);
    plan.stages[2].params.batch_size = 4; // a parameter the learner must really switch to
    let whole = dir.path().join("whole");
    let s = run::run(&runnable(&plan), &sac, &envs, &opts(&whole)).unwrap();
    assert!(
        s.seeds
            .iter()
            .all(|(_, o)| matches!(o, SeedOutcome::Finished { .. })),
        "{s:?}"
    );

    let events = read_events(&whole.join("seed_0/events.jsonl"));
    let starts = events_of(&events, "stage_start");
    let ends = events_of(&events, "stage_end");
    for k in 0..2 {
        assert_eq!(starts[k + 1]["weights_digest"], ends[k]["weights_digest"]);
        // The stage's weights file holds exactly those weights.
        let task = ["reach", "push"][k];
        let file = whole.join(format!(
            "seed_0/checkpoints/stage_{}_{task}/{STAGE_WEIGHTS}",
            k + 1
        ));
        let digest = weights_digest_of(&fs::read(file).unwrap()).unwrap();
        assert_eq!(serde_json::Value::from(digest), ends[k]["weights_digest"]);
    }
    assert_ne!(
        starts[0]["weights_digest"], ends[0]["weights_digest"],
        "stage 1 trained"
    );
    assert_eq!(starts[2]["config"]["batch_size"], 4);
    let rows = read_csv(&whole.join("seed_0/episodes.csv"));
    let updates: u64 = column(&rows, "updates")
        .iter()
        .map(|u| u.parse::<u64>().unwrap())
        .sum();
    assert!(updates > 0);
    assert!(column(&rows, "critic_loss")
        .last()
        .unwrap()
        .parse::<f64>()
        .is_ok());

    // Interrupt mid-episode twice and resume.
    let parts = dir.path().join("parts");
    let mut o = opts(&parts);
    o.stop_at = Some(StopAt {
        env_steps: 17,
        in_evaluation: false,
    });
    assert!(run::run(&runnable(&plan), &sac, &envs, &o)
        .unwrap()
        .interrupted());
    let mut o = opts(&parts);
    o.resume = true;
    o.stop_at = Some(StopAt {
        env_steps: 50,
        in_evaluation: false,
    });
    assert!(run::run(&runnable(&plan), &sac, &envs, &o)
        .unwrap()
        .interrupted());
    let mut o = opts(&parts);
    o.resume = true;
    let s = run::run(&runnable(&plan), &sac, &envs, &o).unwrap();
    assert!(
        matches!(s.seeds[0].1, SeedOutcome::Finished { .. }),
        "{s:?}"
    );
    assert_eq!(
        without_timings(&read_csv(&parts.join("seed_0/episodes.csv"))),
        without_timings(&rows)
    );
    let final_events = read_events(&parts.join("seed_0/events.jsonl"));
    assert_eq!(
        events_of(&final_events, "stage_end").last().unwrap()["weights_digest"],
        ends.last().unwrap()["weights_digest"]
    );
}
