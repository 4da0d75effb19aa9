//! The rapier world on its own: resting blocks, joint limits, PD tracking, pushing,
//! determinism, and failures that must be errors.

use kcac::env::EnvError;
use kcac::sim::layout::CubePose;
use kcac::sim::robot::{self, JOINTS};
use kcac::sim::{Layout, SimConfig, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rest_targets() -> [f64; JOINTS] {
    std::array::from_fn(|k| robot::REST_POSE[k % 3])
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn blocks_settle_on_the_floor_and_stay_put() {
    let layout = Layout::default();
    let mut w = World::new(SimConfig::default(), &layout).unwrap();
    // Hold the rest pose for 4 s: the fingers never reach the blocks.
    for _ in 0..333 {
        w.step_to_targets(&rest_targets()).unwrap();
    }
    let o = w.observables();
    for b in 0..2 {
        let start = layout.blocks[b].position;
        let now = o.blocks[b].position;
        assert!((now[2] - 0.0325).abs() < 0.0005, "block {b} z {}", now[2]);
        assert!(
            dist(now, start) < 0.001,
            "block {b} moved {:?} -> {:?}",
            start,
            now
        );
        let v = o.blocks[b].linear_velocity;
        assert!(
            v.iter().all(|x| x.abs() < 1e-3),
            "block {b} still moving: {v:?}"
        );
    }
}

#[test]
fn blocks_clear_of_the_fingers_stay_put_under_the_zero_action() {
    // The zero action sends every joint to the middle of its range, which sweeps the
    // fingertips through the default layout (as in the benchmark); blocks placed beyond
    // that sweep must not move.
    let mut layout = Layout::default();
    layout.blocks[0] = CubePose::at([0.12, 0.08, 0.0325]);
    layout.blocks[1] = CubePose::at([-0.12, 0.08, 0.0325]);
    let mut w = World::new(SimConfig::default(), &layout).unwrap();
    for _ in 0..333 {
        w.step(&[0.0; 9]).unwrap();
    }
    let o = w.observables();
    for b in 0..2 {
        assert!(
            dist(o.blocks[b].position, layout.blocks[b].position) < 0.001,
            "block {b}: {:?}",
            o.blocks[b].position
        );
    }
    // And the joints went to the middle of the action range.
    for k in 0..JOINTS {
        let j = k % 3;
        let mid = 0.5 * (robot::ACTION_LOWER[j] + robot::ACTION_UPPER[j]);
        assert!(
            (o.joint_positions[k] - mid).abs() < 0.03,
            "joint {k}: {}",
            o.joint_positions[k]
        );
    }
}

#[test]
fn joints_stay_inside_their_limits_under_random_actions() {
    let mut w = World::new(SimConfig::default(), &Layout::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut action = [0.0f32; 9];
    for step in 0..600 {
        // Hold each random action for a few steps so the joints actually travel.
        if step % 20 == 0 {
            action
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..=1.0) * 1.5);
        }
        w.step(&action).unwrap();
        for (k, q) in w.joint_positions().iter().enumerate() {
            let j = k % 3;
            assert!(
                *q >= robot::URDF_LOWER[j] - 0.02 && *q <= robot::URDF_UPPER[j] + 0.02,
                "step {step} joint {k} at {q}"
            );
        }
        for t in w.joint_targets().iter().enumerate() {
            let j = t.0 % 3;
            assert!(*t.1 >= robot::ACTION_LOWER[j] && *t.1 <= robot::ACTION_UPPER[j]);
        }
        for tau in w.joint_torques() {
            assert!(tau.abs() <= robot::MAX_TORQUE + 1e-12);
        }
    }
}

#[test]
fn fingertips_reach_commanded_joint_targets() {
    // Blocks out of the way so only the PD and gravity act.
    let mut layout = Layout::default();
    layout.blocks[0] = CubePose::at([0.12, 0.12, 0.0325]);
    layout.blocks[1] = CubePose::at([-0.16, 0.06, 0.0325]);
    let mut w = World::new(SimConfig::default(), &layout).unwrap();
    let poses = [[0.3, 0.5, -1.2], [-0.4, 0.9, -1.6], [0.0, 0.2, -0.6]];
    for pose in poses {
        let targets: [f64; JOINTS] = std::array::from_fn(|k| pose[k % 3]);
        for _ in 0..150 {
            w.step_to_targets(&targets).unwrap();
        }
        let q = *w.joint_positions();
        let tips = w.observables().tips;
        let expected = robot::fingertips(&targets);
        for i in 0..3 {
            // The PD has no integral term: gravity leaves a small offset (benchmark behaviour).
            for j in 0..3 {
                assert!(
                    (q[3 * i + j] - targets[3 * i + j]).abs() < 0.03,
                    "finger {i} joint {j}: {q:?}"
                );
            }
            let err = dist(tips[i], expected[i]);
            assert!(
                err < 0.01,
                "finger {i}: tip {:?} vs {:?} ({err} m)",
                tips[i],
                expected[i]
            );
        }
        // The simulated tips agree with our own forward kinematics at the reached angles.
        let fk = robot::fingertips(&q);
        for i in 0..3 {
            assert!(
                dist(tips[i], fk[i]) < 2e-4,
                "finger {i}: {:?} vs {:?}",
                tips[i],
                fk[i]
            );
        }
    }
}

#[test]
fn a_fingertip_pushes_a_block() {
    let mut layout = Layout::default();
    layout.blocks[0] = CubePose::at([0.12, 0.12, 0.0325]);
    let mut w = World::new(SimConfig::default(), &layout).unwrap();
    let start = w.observables().blocks[1].position;
    // Finger 0 (azimuth 90°) drags its tip from beyond block_2 toward the centre, low.
    let mut q = [
        w.joint_positions()[0],
        w.joint_positions()[1],
        w.joint_positions()[2],
    ];
    let path = [[0.01, 0.16, 0.06], [0.01, 0.16, 0.03], [0.01, 0.02, 0.03]];
    let mut targets = rest_targets();
    for goal in path {
        for _ in 0..120 {
            let sol = robot::solve_ik(0, goal, q);
            q = sol.q;
            targets[..3].copy_from_slice(&q);
            w.step_to_targets(&targets).unwrap();
        }
    }
    let end = w.observables().blocks[1].position;
    assert!(
        start[1] - end[1] > 0.02,
        "block_2 moved from {start:?} to {end:?}"
    );
    assert!(
        (end[2] - 0.0325).abs() < 0.005,
        "block_2 should slide, not fly: {end:?}"
    );
}

fn run_actions(w: &mut World, seed: u64, steps: usize) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = vec![0.0f32; kcac::sim::OBS_DIM];
    let mut all = Vec::new();
    for _ in 0..steps {
        let action: [f32; 9] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
        w.step(&action).unwrap();
        kcac::sim::write_observation(&w.observables(), 20.0, &mut obs);
        all.extend_from_slice(&obs);
    }
    all
}

#[test]
fn same_actions_replay_bit_identically() {
    let layout = Layout::default();
    let mut a = World::new(SimConfig::default(), &layout).unwrap();
    let first = run_actions(&mut a, 11, 150);
    // A world rebuilt at reset after an unrelated episode.
    let _ = run_actions(&mut a, 99, 50);
    a.reset(&layout).unwrap();
    let again = run_actions(&mut a, 11, 150);
    // A second world built independently.
    let mut b = World::new(SimConfig::default(), &layout).unwrap();
    let other = run_actions(&mut b, 11, 150);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&first), bits(&again));
    assert_eq!(bits(&first), bits(&other));
    // And the episode did something (random actions move the robot).
    assert!(first.iter().zip(first.iter().skip(84)).any(|(x, y)| x != y));
}

#[test]
fn bad_actions_are_errors() {
    let mut w = World::new(SimConfig::default(), &Layout::default()).unwrap();
    let mut a = [0.0f32; 9];
    a[4] = f32::NAN;
    assert_eq!(w.step(&a), Err(EnvError::NonFiniteAction { index: 4 }));
    assert_eq!(
        w.step(&[0.0; 8]),
        Err(EnvError::ActionLength {
            expected: 9,
            got: 8
        })
    );
    a[4] = f32::INFINITY;
    assert!(matches!(
        w.step(&a),
        Err(EnvError::NonFiniteAction { index: 4 })
    ));
    let mut t = rest_targets();
    t[0] = f64::NAN;
    assert!(matches!(
        w.step_to_targets(&t),
        Err(EnvError::NonFiniteAction { index: 0 })
    ));
    // The world is unharmed.
    w.step(&[0.0; 9]).unwrap();
    assert_eq!(w.control_steps(), 1);
}

#[test]
fn a_forced_blow_up_is_a_diverged_error_until_reset() {
    let layout = Layout::default();
    let mut w = World::new(SimConfig::default(), &layout).unwrap();
    w.step(&[0.0; 9]).unwrap();
    w.set_block_velocity(0, [f64::NAN, 0.0, 0.0], [0.0; 3]);
    let err = w.step(&[0.0; 9]).unwrap_err();
    assert!(matches!(err, EnvError::Diverged { .. }), "{err:?}");
    assert!(w.is_diverged());
    assert_eq!(w.step(&[0.0; 9]), Err(EnvError::NotRunning));
    w.reset(&layout).unwrap();
    w.step(&[0.0; 9]).unwrap();
    assert!(!w.is_diverged());
}

#[test]
fn a_huge_kick_never_panics() {
    // A block thrown at an absurd speed: whatever rapier makes of it, the world answers
    // with states or errors, never a panic or a NaN observation.
    let layout = Layout::default();
    let mut w = World::new(SimConfig::default(), &layout).unwrap();
    w.set_block_velocity(1, [0.0, -1.0e6, 0.0], [1.0e6, 0.0, 0.0]);
    for _ in 0..50 {
        match w.step(&[0.0; 9]) {
            Ok(()) => {
                let o = w.observables();
                assert!(o
                    .blocks
                    .iter()
                    .all(|b| b.position.iter().all(|v| v.is_finite())));
            }
            Err(e) => {
                assert!(matches!(e, EnvError::Diverged { .. }), "{e:?}");
                break;
            }
        }
    }
}

#[test]
fn bad_layouts_are_setup_errors() {
    let cfg = SimConfig::default();
    let mut l = Layout::default();
    l.blocks[1] = CubePose::at([0.02, 0.0, 0.0325]); // inside block_1
    let e = World::new(cfg, &l).err().unwrap();
    assert!(
        matches!(&e, EnvError::Setup { what } if what.contains("other block")),
        "{e:?}"
    );

    let mut l = Layout::default();
    l.goals[0].position = [0.5, 0.0, 0.0325];
    assert!(matches!(World::new(cfg, &l), Err(EnvError::Setup { .. })));

    let mut l = Layout::default();
    // Where finger 0's tip rests.
    l.blocks[1] = CubePose::at([-0.059, 0.159, 0.06]);
    let e = World::new(cfg, &l).err().unwrap();
    assert!(
        matches!(&e, EnvError::Setup { what } if what.contains("finger")),
        "{e:?}"
    );

    let bad = SimConfig {
        physics_hz: 0,
        ..SimConfig::default()
    };
    assert!(matches!(
        World::new(bad, &Layout::default()),
        Err(EnvError::Setup { .. })
    ));
}

#[test]
fn skip_frame_sets_physics_steps_per_control_step() {
    for skip in [1, 3, 10] {
        let mut w = World::new(
            SimConfig {
                physics_hz: 250,
                skip_frame: skip,
                ..SimConfig::default()
            },
            &Layout::default(),
        )
        .unwrap();
        for _ in 0..4 {
            w.step(&[0.0; 9]).unwrap();
        }
        assert_eq!(w.physics_steps(), 4 * skip as u64);
        assert!((w.time() - 4.0 * skip as f64 / 250.0).abs() < 1e-12);
    }
}
