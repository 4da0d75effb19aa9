//! Stepping allocates nothing in kcacc's own code: the task environment's reward,
//! observables and observation add no heap allocation to what the physics engine does, and
//! the observation writer, the snapshot and the scripted controller allocate nothing at all.

mod alloc_count;
mod sim_common;

use kcac::env::Env;
use kcac::run::task_env::TaskEnv;
use kcac::sim::{write_observation, Layout, ScriptedController, SimConfig, World};

/// Heap allocations made on this thread by `f`.
fn allocations(f: impl FnOnce()) -> u64 {
    alloc_count::during(f).0
}

#[test]
fn the_task_env_adds_no_allocation_to_the_physics() {
    let plan = sim_common::stack_plan(400);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    let mut obs = vec![0.0f32; 84];
    env.reset(0, &mut obs).unwrap();
    // The same world, stepped bare: rapier is deterministic, so it allocates the same.
    let mut world = World::new(SimConfig::default(), env.layout()).unwrap();
    let mut controller = ScriptedController::new(Default::default(), env.control_dt());
    let mut action = [0.0f32; 9];
    let (mut in_env, mut in_world) = (0, 0);
    for _ in 0..400 {
        controller.act(env.observables(), &mut action);
        in_env += allocations(|| {
            env.step(&action, &mut obs).unwrap();
        });
        in_world += allocations(|| world.step(&action).unwrap());
    }
    assert_eq!(
        world.observables(),
        *env.observables(),
        "both ran the same episode"
    );
    assert_eq!(
        in_env, in_world,
        "reward, observables and observation allocated"
    );
}

#[test]
fn snapshot_observation_and_controller_allocate_nothing() {
    let mut world = World::new(SimConfig::default(), &Layout::default()).unwrap();
    let mut controller = ScriptedController::new(Default::default(), 0.012);
    let mut obs = vec![0.0f32; 84];
    let mut action = [0.0f32; 9];
    let mut snapshot = world.observables();
    for _ in 0..300 {
        let n = allocations(|| {
            world.observe(&mut snapshot);
            write_observation(&snapshot, 20.0, &mut obs);
            controller.act(&snapshot, &mut action);
        });
        assert_eq!(n, 0);
        world.step(&action).unwrap();
    }
}
