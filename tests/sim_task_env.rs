//! `TaskEnv`: a plan task on the simulator behind the `Env` trait.

mod sim_common;

use kcac::env::{Env, EnvError};
use kcac::num::Num;
use kcac::reward::{BinaryOp, Builtin, Entity};
use kcac::run::task_env::TaskEnv;
use sim_common::*;

fn obs() -> Vec<f32> {
    vec![0.0; 84]
}

#[test]
fn placements_apply_blocks_then_goals_in_order() {
    let plan = stack_plan(50);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    assert_eq!((env.observation_dim(), env.action_dim()), (84, 9));
    let mut o = obs();
    env.reset(0, &mut o).unwrap();
    let s = env.observables();
    // block_1 = goal_1 (the default goal_1), goal_2 = goal_1 + [0, 0, 0.065].
    assert_eq!(env.layout().blocks[0].position, [-0.06, -0.06, 0.0325]);
    assert!((s.blocks[0].position[0] + 0.06).abs() < 1e-6);
    assert_eq!(s.goals[0].position, [-0.06, -0.06, 0.0325]);
    assert!((s.goals[1].position[2] - (0.0325 + 0.065)).abs() < 1e-12);

    // Blocks come before goals even when written after them, and each placement sees the
    // layout so far: goal_1 = init(block_1) sees block_1 where the later line put it, and
    // goal_2 = goal_1 + ... sees that goal_1.
    let task = task(
        "stack",
        vec![
            place(
                Entity::Goal1,
                call(Builtin::Init, vec![ent(Entity::Block1)]),
            ),
            place(
                Entity::Goal2,
                bin(BinaryOp::Add, ent(Entity::Goal1), vec3("0", "0", "0.065")),
            ),
            place(Entity::Block1, vec3("0.05", "-0.05", "0.0325")),
        ],
        50,
    );
    let plan = plan_with(vec![task]);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    env.reset(0, &mut o).unwrap();
    let s = env.observables();
    assert_eq!(s.goals[0].position, [0.05, -0.05, 0.0325]);
    assert!((s.goals[1].position[2] - 0.0975).abs() < 1e-12);
    assert!((s.blocks[0].position[0] - 0.05).abs() < 1e-6);
}

#[test]
fn jitter_is_drawn_from_the_reset_seed() {
    let mut task = stack_task(20);
    task.placements.insert(
        0,
        kcac::plan::Placement {
            entity: Entity::Block2,
            position: call(Builtin::Init, vec![ent(Entity::Block2)]),
            jitter_xy: Some(Num::parse("0.02").unwrap()),
            yaw_deg: None,
        },
    );
    let plan = plan_with(vec![task]);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    let mut o = obs();
    let mut at = |seed| {
        env.reset(seed, &mut o).unwrap();
        env.initial_observables().blocks[1].position
    };
    let a = at(1);
    let b = at(2);
    let a2 = at(1);
    assert_eq!(a, a2);
    assert_ne!(a, b);
    for p in [a, b] {
        let d = (p[0] - 0.01).hypot(p[1] - 0.08);
        assert!(d <= 0.02 + 1e-6, "{p:?}");
    }
}

#[test]
fn yaw_turns_the_block_about_z_by_the_reset_seed_and_leaves_the_offset_as_it_was() {
    let placed = |yaw: Option<&str>| {
        let mut task = stack_task(20);
        task.placements.insert(
            0,
            kcac::plan::Placement {
                entity: Entity::Block2,
                position: call(Builtin::Init, vec![ent(Entity::Block2)]),
                jitter_xy: Some(Num::parse("0.02").unwrap()),
                yaw_deg: yaw.map(|y| Num::parse(y).unwrap()),
            },
        );
        TaskEnv::new(&plan_with(vec![task]), "stack").unwrap()
    };
    let (mut plain, mut turned) = (placed(None), placed(Some("45")));
    let mut o = obs();
    let mut turns = Vec::new();
    for seed in 0..20 {
        plain.reset(seed, &mut o).unwrap();
        turned.reset(seed, &mut o).unwrap();
        let (p, t) = (
            plain.initial_observables().blocks[1],
            turned.initial_observables().blocks[1],
        );
        // The turn is drawn after the offset: the same position as without `yaw`.
        for k in 0..3 {
            assert!((p.position[k] - t.position[k]).abs() < 1e-4, "{p:?} {t:?}");
        }
        assert_eq!(p.orientation, [0.0, 0.0, 0.0, 1.0]);
        let [x, y, z, w] = t.orientation;
        assert!(
            x.abs() < 1e-4 && y.abs() < 1e-4,
            "a turn about z only: {t:?}"
        );
        let turn = 2.0 * z.atan2(w);
        assert!(turn.abs() <= 45f64.to_radians() + 1e-4, "{turn}");
        turns.push(turn);
    }
    // Drawn per seed: both signs, and the same again for the same seed.
    assert!(
        turns.iter().any(|t| *t > 0.1) && turns.iter().any(|t| *t < -0.1),
        "{turns:?}"
    );
    turned.reset(3, &mut o).unwrap();
    let again = turned.initial_observables().blocks[1].orientation;
    assert!((2.0 * again[2].atan2(again[3]) - turns[3]).abs() < 1e-6);
}

#[test]
fn a_goal_outside_the_arena_is_a_setup_error() {
    let mut task = stack_task(20);
    task.placements
        .push(place(Entity::Goal1, vec3("0.3", "0", "0.0325")));
    let plan = plan_with(vec![task]);
    match TaskEnv::new(&plan, "stack") {
        Err(EnvError::Setup { what }) => assert!(
            what.contains("goal_1") && what.contains("outside the arena"),
            "{what}"
        ),
        Err(e) => panic!("{e:?}"),
        Ok(_) => panic!("accepted a goal outside the arena"),
    }
    // Only reachable through jitter: refused at reset.
    let mut task = stack_task(20);
    task.placements.push(kcac::plan::Placement {
        entity: Entity::Goal2,
        position: vec3("0.14", "0", "0.0975"),
        jitter_xy: Some(Num::parse("0.1").unwrap()),
        yaw_deg: None,
    });
    let plan = plan_with(vec![task]);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    let mut o = obs();
    let refused = (0..40)
        .filter(|&s| matches!(env.reset(s, &mut o), Err(EnvError::Setup { .. })))
        .count();
    assert!(refused > 0 && refused < 40, "{refused}");
}

#[test]
fn unknown_task_and_bad_placements_are_setup_errors() {
    let plan = stack_plan(20);
    assert!(
        matches!(TaskEnv::new(&plan, "nope"), Err(EnvError::Setup { what }) if what.contains("stack"))
    );

    let mut task = stack_task(20);
    task.placements
        .push(place(Entity::Tips, vec3("0", "0", "0.1")));
    assert!(matches!(
        TaskEnv::new(&plan_with(vec![task]), "stack"),
        Err(EnvError::Setup { .. })
    ));

    // A scalar is not a position.
    let mut task = stack_task(20);
    task.placements.push(place(Entity::Goal1, num("1")));
    assert!(matches!(
        TaskEnv::new(&plan_with(vec![task]), "stack"),
        Err(EnvError::Setup { .. })
    ));

    // Infinite position (1 / 0).
    let mut task = stack_task(20);
    let inf = bin(BinaryOp::Div, num("1"), num("0"));
    task.placements.push(place(
        Entity::Goal1,
        kcac::reward::Expr::Vec3 {
            items: vec![inf, num("0"), num("0.0325")],
        },
    ));
    assert!(matches!(
        TaskEnv::new(&plan_with(vec![task]), "stack"),
        Err(EnvError::Setup { .. })
    ));

    // A reward naming a component that does not exist.
    let mut task = stack_task(20);
    task.reward.push(term("1", "missing"));
    assert!(matches!(
        TaskEnv::new(&plan_with(vec![task]), "stack"),
        Err(EnvError::Setup { .. })
    ));

    // Inconsistent timing.
    let mut plan = stack_plan(20);
    plan.scene.control_dt = 0.04;
    assert!(matches!(
        TaskEnv::new(&plan, "stack"),
        Err(EnvError::Setup { .. })
    ));
}

#[test]
fn bad_input_gives_errors_and_never_nan() {
    let plan = stack_plan(20);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    let mut o = obs();
    assert_eq!(env.step(&[0.0; 9], &mut o), Err(EnvError::NotRunning));
    env.reset(3, &mut o).unwrap();
    let mut a = [0.1f32; 9];
    a[2] = f32::NAN;
    assert_eq!(
        env.step(&a, &mut o),
        Err(EnvError::NonFiniteAction { index: 2 })
    );
    assert_eq!(
        env.step(&[0.0; 10], &mut o),
        Err(EnvError::ActionLength {
            expected: 9,
            got: 10
        })
    );
    assert!(matches!(
        env.step(&[0.0; 9], &mut vec![0.0; 83]),
        Err(EnvError::Setup { .. })
    ));
    assert!(matches!(
        env.reset(0, &mut vec![0.0; 85]),
        Err(EnvError::Setup { .. })
    ));
    // Still running after refused input.
    env.reset(3, &mut o).unwrap();
    env.step(&[0.0; 9], &mut o).unwrap();
    assert!(o.iter().all(|v| v.is_finite()));

    // A blow-up ends the episode with an error; a reset starts a fresh one.
    env.world_mut()
        .set_block_velocity(1, [0.0, f64::NAN, 0.0], [0.0; 3]);
    assert!(matches!(
        env.step(&[0.0; 9], &mut o),
        Err(EnvError::Diverged { .. })
    ));
    assert_eq!(env.step(&[0.0; 9], &mut o), Err(EnvError::NotRunning));
    env.reset(3, &mut o).unwrap();
    env.step(&[0.0; 9], &mut o).unwrap();
}

#[test]
fn episodes_truncate_and_report_contributions() {
    let plan = stack_plan(12);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    assert_eq!(
        env.component_names(),
        ["end", "vert", "hori", "goal1", "goal2", "vel"]
    );
    let mut o = obs();
    env.reset(0, &mut o).unwrap();
    let mut steps = 0;
    loop {
        let s = env.step(&[0.3; 9], &mut o).unwrap();
        steps += 1;
        let sum: f64 = env.contributions().iter().sum();
        assert!((sum - s.reward).abs() < 1e-12);
        assert_eq!(s.reward, env.reward());
        assert!(!s.terminated);
        // block_1 sits on goal_1 at first: 0.5 · overlap · dt.
        if steps == 1 {
            assert!(
                (env.contributions()[3] - 0.012 * 0.5 * 1.0).abs() < 1e-3,
                "{:?}",
                env.contributions()
            );
        }
        if s.truncated {
            break;
        }
    }
    assert_eq!(steps, 12);
    assert_eq!(env.steps(), 12);
    assert_eq!(env.step(&[0.0; 9], &mut o), Err(EnvError::NotRunning));
    // Time left (obs[0]) counts down to zero over the episode.
    assert!((o[0] - -1.0).abs() < 1e-6, "{}", o[0]);
    env.reset(0, &mut o).unwrap();
    assert!((o[0] - 1.0).abs() < 1e-6);
    assert!((env.observables().time).abs() < 1e-12);
}

#[test]
fn same_seed_and_actions_replay_bit_identically() {
    let plan = stack_plan(60);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    let mut run = |seed: u64| {
        let mut o = obs();
        env.reset(seed, &mut o).unwrap();
        let mut trace: Vec<u32> = o.iter().map(|x| x.to_bits()).collect();
        for k in 0..60 {
            let a: [f32; 9] = std::array::from_fn(|j| ((k * 9 + j) as f32 * 0.37).sin());
            let s = env.step(&a, &mut o).unwrap();
            trace.extend(o.iter().map(|x| x.to_bits()));
            trace.push(s.reward.to_bits() as u32);
            trace.push((s.reward.to_bits() >> 32) as u32);
        }
        trace
    };
    let first = run(5);
    let _ = run(6);
    assert_eq!(first, run(5));
    let mut other = TaskEnv::new(&plan, "stack").unwrap();
    let mut o = obs();
    other.reset(5, &mut o).unwrap();
    assert_eq!(
        first[..84],
        o.iter().map(|x| x.to_bits()).collect::<Vec<_>>()[..]
    );
}
