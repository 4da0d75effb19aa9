//! Every shipped task's success metric means something: a robot that does nothing (the
//! `hold` policy: the reset pose's joint targets) fails it, and the scripted controller
//! doing that task's job succeeds. Run on the tasks as `curricula/` writes them, at the
//! benchmark's scene (paper.kcac) and at the reduced profile's (reduced.kcac).

use kcac::env::Env;
use kcac::plan::{compile_file, Plan};
use kcac::run::task_env::TaskEnv;
use kcac::sim::action::joint_position_action;
use kcac::sim::scripted::ScriptParams;
use kcac::sim::{ScriptGoal, ScriptedController};
use std::path::Path;

fn plan(file: &str, curriculum: Option<&str>) -> Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("curricula")
        .join(file);
    compile_file(&path, curriculum).unwrap_or_else(|e| panic!("{file}: {e:?}"))
}

/// The episode's success value (the last step's, as every shipped task reduces it).
fn episode_success(plan: &Plan, task: &str, goal: Option<ScriptGoal>, seed: u64) -> f64 {
    let mut env = TaskEnv::new(plan, task).unwrap();
    let mut obs = vec![0.0f32; env.observation_dim()];
    env.reset(seed, &mut obs).unwrap();
    let mut action = vec![0.0f32; env.action_dim()];
    joint_position_action(env.world().joint_targets(), &mut action);
    let mut script = goal.map(|goal| {
        ScriptedController::new(
            ScriptParams {
                goal,
                ..Default::default()
            },
            env.control_dt(),
        )
    });
    loop {
        if let Some(c) = script.as_mut() {
            c.act(env.observables(), &mut action);
        }
        let step = env.step_joint_positions(&action, &mut obs).unwrap();
        if step.truncated {
            return env.success();
        }
    }
}

fn solved(plan: &Plan, task: &str, value: f64) -> bool {
    let t = plan.tasks.iter().find(|t| t.name == task).unwrap();
    value > t.success.solved_above.value
}

/// Each task and the scripted job that does it.
const JOBS: [(&str, ScriptGoal); 5] = [
    ("reach", ScriptGoal::Grasp),
    ("grasp", ScriptGoal::Grasp),
    ("lift", ScriptGoal::Lift),
    ("pick", ScriptGoal::Lift),
    ("stack", ScriptGoal::Stack),
];

fn check_tasks(plan: &Plan, tasks: &[(&str, ScriptGoal)]) {
    for &(task, goal) in tasks {
        let idle = episode_success(plan, task, None, 0);
        assert!(
            !solved(plan, task, idle),
            "{task}: a motionless robot solves it (success {idle})"
        );
        let done = episode_success(plan, task, Some(goal), 0);
        assert!(
            solved(plan, task, done),
            "{task}: the scripted {goal:?} does not solve it (success {done})"
        );
    }
}

#[test]
fn paper_tasks_fail_when_idle_and_pass_when_scripted() {
    let plan = plan("paper.kcac", None);
    check_tasks(&plan, &JOBS);
    // The gated stacking reward keeps stacking's success metric.
    check_tasks(&plan, &[("stack_gated", ScriptGoal::Stack)]);
}

#[test]
fn a_grasp_that_lifts_or_stacks_is_not_a_grasp() {
    // The grasp must leave block_2 where it was: the stacking script moves it away.
    let plan = plan("paper.kcac", None);
    let stacked = episode_success(&plan, "grasp", Some(ScriptGoal::Stack), 0);
    assert!(!solved(&plan, "grasp", stacked), "success {stacked}");
    // Holding block_2 on the floor is not picking it.
    let held = episode_success(&plan, "pick", Some(ScriptGoal::Grasp), 0);
    assert!(!solved(&plan, "pick", held), "success {held}");
}

#[test]
fn reduced_profile_tasks_fail_when_idle_and_pass_when_scripted() {
    // 25 Hz, fingertip-displacement actions, 4-8 s episodes: the scripted jobs still fit.
    let plan = plan("reduced.kcac", Some("ladder_reach"));
    let jobs: Vec<(String, ScriptGoal)> = JOBS
        .iter()
        .map(|(t, g)| (format!("{t}_r"), *g))
        .chain([("stack_gated_r".to_string(), ScriptGoal::Stack)])
        .collect();
    let jobs: Vec<(&str, ScriptGoal)> = jobs.iter().map(|(t, g)| (t.as_str(), *g)).collect();
    check_tasks(&plan, &jobs);
}

#[test]
fn the_ladders_shaped_tasks_fail_when_idle_and_pass_when_scripted() {
    // The shaped rewards the ladder learns lift, pick and stack with (docs/results.md 3c-3g,
    // section 6) keep success metrics that a motionless robot fails and the script passes.
    let high = plan("stack_high.kcac", Some("lift_stack_high"));
    check_tasks(
        &high,
        &[
            ("lift_height_r", ScriptGoal::Lift),
            ("pick_place_r", ScriptGoal::Lift),
            ("stack_kept_r", ScriptGoal::Stack),
            ("stack_way_r", ScriptGoal::Stack),
            ("stack_high_r", ScriptGoal::Stack),
        ],
    );
    let gated = plan("stack_gate.kcac", Some("a_way_gated"));
    check_tasks(&gated, &[("stack_way_gated_r", ScriptGoal::Stack)]);
    let firm = plan("stack_firm.kcac", Some("lift_stack_firm"));
    check_tasks(&firm, &[("stack_way_firm_r", ScriptGoal::Stack)]);
}
