//! The scripted controller solves the stacking task in the simulator.

mod sim_common;

use kcac::env::Env;
use kcac::run::task_env::TaskEnv;
use kcac::sim::scripted::{Phase, ScriptParams};
use kcac::sim::ScriptedController;
use sim_common::*;

#[test]
fn scripted_controller_lifts_block_2_and_holds_it() {
    let plan = stack_plan(1666);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    let mut obs = vec![0.0f32; 84];
    env.reset(0, &mut obs).unwrap();
    let z0 = env.observables().blocks[1].position[2];
    let mut c = ScriptedController::new(ScriptParams::default(), env.control_dt());
    let mut action = [0.0f32; 9];
    // Run until the block is carried, then count how long it stays lifted.
    let mut lifted_steps = 0;
    let mut max_lift: f64 = 0.0;
    for _ in 0..600 {
        c.act(env.observables(), &mut action);
        env.step(&action, &mut obs).unwrap();
        let lift = env.observables().blocks[1].position[2] - z0;
        max_lift = max_lift.max(lift);
        if lift >= 0.05 {
            lifted_steps += 1;
        }
        if matches!(c.phase(), Phase::Lower) {
            break;
        }
    }
    assert!(max_lift >= 0.05, "block_2 rose only {max_lift} m");
    // Held for at least a quarter second (≈ 21 control steps) at or above 5 cm.
    assert!(lifted_steps >= 21, "held for {lifted_steps} steps");
    // block_1 stayed on the floor.
    assert!((env.observables().blocks[0].position[2] - 0.0325).abs() < 0.002);
}

#[test]
fn scripted_controller_stacks_block_2_on_block_1() {
    let plan = stack_plan(1666);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    let mut obs = vec![0.0f32; 84];
    env.reset(0, &mut obs).unwrap();
    let mut c = ScriptedController::new(ScriptParams::default(), env.control_dt());
    let mut action = [0.0f32; 9];
    let mut steps = 0;
    loop {
        c.act(env.observables(), &mut action);
        let s = env.step(&action, &mut obs).unwrap();
        steps += 1;
        if s.truncated || (c.phase() == Phase::Hold && steps > 700) {
            break;
        }
    }
    assert_eq!(c.phase(), Phase::Hold);
    let success = env.success();
    assert!(success > 0.9, "overlap {success}");
    let o = env.observables();
    assert!(
        (o.blocks[1].position[2] - 0.0975).abs() < 0.003,
        "{:?}",
        o.blocks[1].position
    );
}
