//! The 84-value observation matches the layout documented in docs/simulator.md.

mod sim_common;

use kcac::env::Env;
use kcac::reward::{BlockState, GoalState, Observables};
use kcac::run::task_env::TaskEnv;
use kcac::sim::observation::*;

fn close(a: f32, b: f64) -> bool {
    (a as f64 - b).abs() < 1e-5
}

/// A snapshot with a distinct, easily checked value in every field.
fn snapshot() -> Observables {
    let mut o = Observables {
        time: 5.0,
        joint_positions: [-1.57, 1.57, 0.0, 1.0, -1.2, 3.0, -0.285, 0.185, -3.0],
        joint_velocities: [-50.0, 50.0, 0.0, 25.0, -25.0, 5.0, 1.0, 2.0, 3.0],
        tips: [[0.5, -0.5, 0.0], [0.0, 0.25, 0.5], [0.1, 0.2, 0.25]],
        ..Default::default()
    };
    o.blocks[0] = BlockState {
        position: [0.0, 0.0, 0.0325],
        orientation: [0.0, 0.0, 0.0, 1.0],
        linear_velocity: [0.5, -0.25, 0.0],
        angular_velocity: [std::f64::consts::PI, 0.0, -std::f64::consts::FRAC_PI_2],
        size: [0.065; 3],
    };
    o.blocks[1] = BlockState {
        position: [0.01, 0.08, 0.25],
        orientation: [0.5, -0.5, 0.5, 0.5],
        linear_velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
        size: [0.03, 0.1, 0.065],
    };
    o.goals[0] = GoalState {
        position: [-0.06, -0.06, 0.0325],
        orientation: [0.0, 0.0, 0.0, 1.0],
        size: [0.065; 3],
    };
    o.goals[1] = GoalState {
        position: [-0.5, 0.5, 0.5],
        orientation: [0.0, 0.0, 1.0, 0.0],
        size: [0.1; 3],
    };
    o
}

fn written() -> Vec<f32> {
    let mut out = vec![f32::NAN; OBS_DIM];
    write_observation(&snapshot(), 20.0, &mut out);
    assert!(out.iter().all(|v| v.is_finite()), "every entry is written");
    out
}

#[test]
fn dimension_and_index_map() {
    assert_eq!(OBS_DIM, 84);
    assert_eq!(JOINT_POSITIONS, 1..10);
    assert_eq!(JOINT_VELOCITIES, 10..19);
    assert_eq!(END_EFFECTOR_POSITIONS, 19..28);
    assert_eq!((block_start(0), block_start(1)), (28, 45));
    assert_eq!((goal_start(0), goal_start(1)), (62, 73));
    assert_eq!(goal_start(1) + 11, OBS_DIM);
    assert_eq!(entry_name(0), "time_left");
    assert_eq!(entry_name(83), "goal_block_2.orientation.qw");
    assert_eq!(entry_name(44), "tool_block_1.angular_velocity.z");
}

#[test]
fn index_0_time_left() {
    // 20 s episode, 5 s gone: 15 s left of [0, 20] -> 0.5.
    assert!(close(written()[0], 0.5));
}

#[test]
fn indices_1_to_9_joint_positions() {
    let o = written();
    let expect = [-1.0, 1.0, 0.0, 1.0, -1.0, 1.0, 0.0, 0.0, -1.0];
    for k in 0..9 {
        let lo = [-1.57, -1.2, -3.0][k % 3];
        let hi = [1.0, 1.57, 3.0][k % 3];
        let x = snapshot().joint_positions[k];
        assert!(close(o[1 + k], 2.0 * (x - lo) / (hi - lo) - 1.0), "{k}");
    }
    assert!(
        close(o[1], expect[0])
            && close(o[2], expect[1])
            && close(o[6], expect[5])
            && close(o[9], expect[8])
    );
}

#[test]
fn indices_10_to_18_joint_velocities() {
    let o = written();
    let expect = [-1.0, 1.0, 0.0, 0.5, -0.5, 0.1, 0.02, 0.04, 0.06];
    for k in 0..9 {
        assert!(close(o[10 + k], expect[k]), "{k}: {}", o[10 + k]);
    }
}

#[test]
fn indices_19_to_27_fingertips() {
    let o = written();
    // x, y over [-0.5, 0.5]; z over [0, 0.5].
    let expect = [1.0, -1.0, -1.0, 0.0, 0.5, 1.0, 0.2, 0.4, 0.0];
    for k in 0..9 {
        assert!(close(o[19 + k], expect[k]), "{k}: {}", o[19 + k]);
    }
}

#[test]
fn indices_28_to_44_tool_block_1() {
    let o = written();
    let s = 28;
    assert_eq!(o[s], 1.0, "type is raw 1");
    for a in 0..3 {
        assert!(close(o[s + 1 + a], 0.0), "size 0.065 maps to 0");
    }
    assert!(close(o[s + 4], 0.0) && close(o[s + 5], 0.0) && close(o[s + 6], -0.87));
    assert!(
        close(o[s + 7], 0.0) && close(o[s + 10], 0.1),
        "quaternion / 10"
    );
    assert!(close(o[s + 11], 1.0) && close(o[s + 12], -0.5) && close(o[s + 13], 0.0));
    assert!(close(o[s + 14], 1.0) && close(o[s + 15], 0.0) && close(o[s + 16], -0.5));
}

#[test]
fn indices_45_to_61_tool_block_2() {
    let o = written();
    let s = 45;
    assert_eq!(o[s], 1.0);
    assert!(
        close(o[s + 1], -1.0) && close(o[s + 2], 1.0) && close(o[s + 3], 0.0),
        "size over [0.03, 0.1]"
    );
    assert!(close(o[s + 4], 0.02) && close(o[s + 5], 0.16) && close(o[s + 6], 0.0));
    assert!(
        close(o[s + 7], 0.05)
            && close(o[s + 8], -0.05)
            && close(o[s + 9], 0.05)
            && close(o[s + 10], 0.05)
    );
    for k in 11..17 {
        assert!(close(o[s + k], 0.0));
    }
}

#[test]
fn indices_62_to_72_goal_1() {
    let o = written();
    let s = 62;
    assert_eq!(o[s], 20.0, "goal type is raw 20");
    assert!(close(o[s + 1], 0.0));
    assert!(close(o[s + 4], -0.12) && close(o[s + 5], -0.12) && close(o[s + 6], -0.87));
    assert!(close(o[s + 10], 0.1));
}

#[test]
fn indices_73_to_83_goal_2() {
    let o = written();
    let s = 73;
    assert_eq!(o[s], 20.0);
    assert!(close(o[s + 1], 1.0) && close(o[s + 3], 1.0));
    assert!(close(o[s + 4], -1.0) && close(o[s + 5], 1.0) && close(o[s + 6], 1.0));
    assert!(close(o[s + 9], 0.1) && close(o[s + 10], 0.0));
}

#[test]
fn the_env_writes_the_same_layout() {
    let plan = sim_common::stack_plan(100);
    let mut env = TaskEnv::new(&plan, "stack").unwrap();
    let mut o = vec![0.0f32; 84];
    env.reset(0, &mut o).unwrap();
    env.step(&[0.2; 9], &mut o).unwrap();
    let mut expect = vec![0.0f32; 84];
    write_observation(env.observables(), 100.0 * env.control_dt(), &mut expect);
    assert_eq!(o, expect);
    assert_eq!((o[28], o[45], o[62], o[73]), (1.0, 1.0, 20.0, 20.0));
    // Everything except the type entries is inside [-1, 1] in a resting scene.
    for (k, v) in o.iter().enumerate() {
        if ![28, 45, 62, 73].contains(&k) {
            assert!(v.abs() <= 1.0, "{}: {v}", entry_name(k));
        }
    }
}
