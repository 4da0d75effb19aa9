//! The scripted jobs are solvable through the learner's own interface: each shipped task's
//! job, driven through the reduced scene's action mode (`tip_deltas` at 0.25 m/s, 25 Hz:
//! the 9 numbers a policy emits, clipped to [-1, 1]), passes reach, grasp, lift, pick and
//! stack. The same path makes the demonstrations of `demos N` and the scripted starts. And
//! the contact the rewards may read (`force`, `grasped`) says what the script does: no
//! force at rest, a squeeze from opposite sides while it carries the block.

use kcac::env::Env;
use kcac::plan::{compile_file, Plan, Script};
use kcac::reward::{Builtin, Entity, Expr, Frames, Value};
use kcac::run::scripted::ScriptDriver;
use kcac::run::task_env::TaskEnv;
use kcac::run::TrainingEnv;
use kcac::sim::ActionMode;
use std::path::Path;

fn plan(file: &str, curriculum: Option<&str>) -> Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("curricula")
        .join(file);
    compile_file(&path, curriculum).unwrap_or_else(|e| panic!("{file}: {e:?}"))
}

struct Episode {
    success: f64,
    /// Largest |action component| the script asked for before clipping is not visible;
    /// the share of clipped components (at ±1) is.
    saturated: f64,
    /// Steps at which `grasped(block_2, 0.5)` held, and the largest total fingertip force.
    grasped_steps: u32,
    max_force: f64,
    steps: u32,
}

fn grasped_expr(newtons: f64) -> Expr {
    Expr::Call {
        call: Builtin::Grasped,
        args: vec![
            Expr::Entity {
                entity: Entity::Block2,
            },
            Expr::Num {
                value: kcac::num::Num::parse(&newtons.to_string()).unwrap(),
            },
        ],
    }
}

fn force_expr() -> Expr {
    Expr::Call {
        call: Builtin::Force,
        args: vec![Expr::Entity {
            entity: Entity::Block2,
        }],
    }
}

fn run_script(plan: &Plan, task: &str, script: Option<Script>) -> Episode {
    let mut env = TaskEnv::new(plan, task).unwrap();
    let mut obs = vec![0.0f32; env.observation_dim()];
    env.reset(0, &mut obs).unwrap();
    let mut action = vec![0.0f32; env.action_dim()];
    let mut driver = script.map(|s| ScriptDriver::new(&env, s).unwrap());
    let (grasped, force) = (grasped_expr(0.5), force_expr());
    let mut e = Episode {
        success: 0.0,
        saturated: 0.0,
        grasped_steps: 0,
        max_force: 0.0,
        steps: 0,
    };
    let mut clipped = 0usize;
    loop {
        if let Some(d) = driver.as_mut() {
            d.action(&env, &mut action).unwrap();
        }
        clipped += action.iter().filter(|a| a.abs() >= 1.0).count();
        let step = env.step(&action, &mut obs).unwrap();
        e.steps += 1;
        let o = *env.observables();
        let frames = Frames {
            now: &o,
            prev: None,
            init: env.initial_observables(),
        };
        if grasped.eval(frames).unwrap() == Value::Bool(true) {
            e.grasped_steps += 1;
        }
        if let Value::Vec3(f) = force.eval(frames).unwrap() {
            e.max_force = e.max_force.max(f.iter().sum());
        }
        if step.truncated {
            e.success = TrainingEnv::success(&env);
            e.saturated = clipped as f64 / (e.steps as usize * action.len()) as f64;
            return e;
        }
    }
}

fn solved(plan: &Plan, task: &str, value: f64) -> bool {
    let t = plan.tasks.iter().find(|t| t.name == task).unwrap();
    value > t.success.solved_above.value
}

/// Each reduced task and the script that does its job.
const JOBS: [(&str, Script); 5] = [
    ("reach_r", Script::Grasp),
    ("grasp_r", Script::Grasp),
    ("lift_r", Script::Lift),
    ("pick_r", Script::Lift),
    ("stack_r", Script::Stack),
];

#[test]
fn every_reduced_task_is_solved_by_its_script_through_the_learners_actions() {
    let plan = plan("reduced.kcac", Some("ladder_reach"));
    assert_eq!(plan.scene.action, ActionMode::TipDeltas);
    for (task, script) in JOBS {
        let idle = run_script(&plan, task, None);
        assert!(
            !solved(&plan, task, idle.success),
            "{task}: the all-zero action solves it ({})",
            idle.success
        );
        let done = run_script(&plan, task, Some(script));
        eprintln!(
            "{task}: success {:.3}, clipped {:.1} %, grasped {} of {} steps, max force {:.2} N",
            done.success,
            done.saturated * 100.0,
            done.grasped_steps,
            done.steps,
            done.max_force
        );
        assert!(
            solved(&plan, task, done.success),
            "{task}: the {script:?} script through tip_deltas does not solve it (success {})",
            done.success
        );
        // Through the clipped interface, not around it: most components stay inside.
        assert!(
            done.saturated < 0.5,
            "{task}: {:.0} % clipped",
            done.saturated * 100.0
        );
    }
}

#[test]
fn contact_reads_no_force_at_rest_and_a_two_sided_squeeze_while_lifting() {
    let plan = plan("reduced.kcac", Some("ladder_reach"));
    let idle = run_script(&plan, "lift_r", None);
    assert_eq!(idle.grasped_steps, 0);
    assert_eq!(idle.max_force, 0.0, "nothing touches block_2 at rest");

    let lift = run_script(&plan, "lift_r", Some(Script::Lift));
    // The lift holds the block up for the last part of the episode: grasped throughout.
    assert!(
        lift.grasped_steps as f64 > 0.3 * lift.steps as f64,
        "grasped in {} of {} steps",
        lift.grasped_steps,
        lift.steps
    );
    // 20 g held by friction 0.5 needs at least m·g/μ ≈ 0.4 N of squeeze in all.
    assert!(lift.max_force > 0.4, "largest squeeze {} N", lift.max_force);

    // Reaching without closing (the grasp job ends squeezing too, but a reach-only
    // episode of the hold policy never touches): a high threshold is never met.
    let strict = grasped_expr(1e6);
    let mut env = TaskEnv::new(&plan, "lift_r").unwrap();
    let mut obs = vec![0.0f32; env.observation_dim()];
    env.reset(0, &mut obs).unwrap();
    let frames = Frames {
        now: env.observables(),
        prev: None,
        init: env.initial_observables(),
    };
    assert_eq!(strict.eval(frames).unwrap(), Value::Bool(false));
}
