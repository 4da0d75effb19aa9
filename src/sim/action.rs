//! What a policy's 9 action numbers mean: the action modes.
//!
//! Every mode ends in absolute joint targets for the benchmark's PD law; they differ in what
//! the policy commands. `joint_positions` is the benchmark's (and the paper's) mode; the
//! others are learning levers (docs/results.md measures them):
//!
//! - `joint_deltas`: each joint's target moves from its *measured* angle by at most
//!   rate·dt per control step (rate: the scene's `action_rate`, default [`JOINT_DELTA_RATE`]).
//! - `tip_positions`: absolute fingertip positions in [`TIP_BOX_LOW`]..[`TIP_BOX_HIGH`]
//!   (the benchmark's `end_effector_positions` idea), turned into joint targets by inverse
//!   kinematics.
//! - `tip_deltas`: each fingertip's target moves from its *measured* position by at most
//!   rate·dt per axis and control step (default rate [`TIP_SPEED`]), then inverse kinematics.
//!
//! Deltas are taken from the measured state, not from the last command, so the observation
//! stays Markov for the learner. The three non-benchmark modes add the gravity torque the PD
//! must hold to their targets (as the scripted controller does): the all-zero action holds
//! the robot still instead of letting it sag.

use super::robot::{self, FINGERS, JOINTS, JOINTS_PER_FINGER};

pub use crate::vocab::{ActionMode, JOINT_DELTA_RATE, TIP_SPEED};

/// The box `tip_positions` maps [-1, 1]³ onto, per finger (observation frame, m).
pub const TIP_BOX_LOW: [f64; 3] = [-0.2, -0.2, 0.0];
pub const TIP_BOX_HIGH: [f64; 3] = [0.2, 0.2, 0.3];
const GRAVITY: f64 = 9.81;

/// The joint targets that `action` (9 values, clipped to [-1, 1]) commands in `mode`, from
/// the measured joint angles `q` (rad) and fingertip centres `tips` (m), `dt` seconds per
/// control step; a delta mode moves at most `rate` per second (rad/s or m/s; `None`: the
/// mode's default).
pub fn joint_targets(
    mode: ActionMode,
    rate: Option<f64>,
    action: &[f32],
    q: &[f64; JOINTS],
    tips: &[[f64; 3]; FINGERS],
    dt: f64,
) -> [f64; JOINTS] {
    let a = |k: usize| f64::from(action[k]).clamp(-1.0, 1.0);
    let rate = rate.or(mode.default_rate()).unwrap_or(0.0);
    let mut targets = [0.0; JOINTS];
    match mode {
        ActionMode::JointPositions => return robot::action_targets(action),
        ActionMode::JointDeltas => {
            for i in 0..FINGERS {
                let qi = [q[3 * i], q[3 * i + 1], q[3 * i + 2]];
                let mut wanted = [0.0; 3];
                for j in 0..3 {
                    wanted[j] = qi[j] + a(3 * i + j) * rate * dt;
                }
                hold_against_gravity(i, wanted, &mut targets);
            }
        }
        ActionMode::TipPositions | ActionMode::TipDeltas => {
            for i in 0..FINGERS {
                let mut goal = [0.0; 3];
                for (d, g) in goal.iter_mut().enumerate() {
                    let x = a(3 * i + d);
                    *g = if mode == ActionMode::TipDeltas {
                        tips[i][d] + x * rate * dt
                    } else {
                        TIP_BOX_LOW[d] + (x + 1.0) * 0.5 * (TIP_BOX_HIGH[d] - TIP_BOX_LOW[d])
                    };
                }
                let seed = [q[3 * i], q[3 * i + 1], q[3 * i + 2]];
                let sol = robot::solve_ik(i, goal, seed);
                hold_against_gravity(i, sol.q, &mut targets);
            }
        }
    }
    targets
}

/// Write finger `i`'s targets so that the PD settles at `wanted` despite gravity: the PD
/// has no integral term, so it must aim past the angle by the gravity torque over its gain.
fn hold_against_gravity(i: usize, wanted: [f64; 3], targets: &mut [f64; JOINTS]) {
    let mut clamped = wanted;
    for j in 0..3 {
        clamped[j] = clamped[j].clamp(robot::ACTION_LOWER[j], robot::ACTION_UPPER[j]);
    }
    let hold = robot::gravity_torques(i, clamped, GRAVITY);
    for j in 0..3 {
        targets[3 * i + j] = clamped[j] - hold[j] / robot::KP[j];
    }
}

/// The `joint_positions` action that holds joint targets `q` (each entry in [-1, 1]).
pub fn joint_position_action(q: &[f64; JOINTS], action: &mut [f32]) {
    for (k, a) in action.iter_mut().enumerate().take(JOINTS) {
        *a = robot::target_to_action(q[k], k % JOINTS_PER_FINGER) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rest() -> ([f64; JOINTS], [[f64; 3]; FINGERS]) {
        let q: [f64; JOINTS] = std::array::from_fn(|k| robot::REST_POSE[k % 3]);
        (q, robot::fingertips(&q))
    }

    #[test]
    fn joint_positions_is_the_benchmark_mapping() {
        let (q, tips) = rest();
        let action = [-1.0f32, 0.0, 1.0, 0.5, -0.5, 0.25, 2.0, -2.0, 0.0];
        let t = joint_targets(ActionMode::JointPositions, None, &action, &q, &tips, 0.04);
        for k in 0..JOINTS {
            let want = robot::action_to_target(f64::from(action[k]), k % 3);
            assert_eq!(t[k], want);
        }
    }

    #[test]
    fn zero_delta_actions_aim_at_the_measured_pose_plus_gravity() {
        let (q, tips) = rest();
        for mode in [ActionMode::JointDeltas, ActionMode::TipDeltas] {
            let t = joint_targets(mode, None, &[0.0; JOINTS], &q, &tips, 0.04);
            for i in 0..FINGERS {
                let hold =
                    robot::gravity_torques(i, [q[3 * i], q[3 * i + 1], q[3 * i + 2]], GRAVITY);
                for j in 0..3 {
                    let want = q[3 * i + j] - hold[j] / robot::KP[j];
                    assert!((t[3 * i + j] - want).abs() < 1e-6, "{mode:?} {i} {j}");
                }
            }
        }
    }

    #[test]
    fn tip_deltas_move_each_tip_by_speed_times_dt() {
        let (q, tips) = rest();
        let dt = 0.04;
        let mut action = [0.0f32; JOINTS];
        action[2] = 1.0; // finger 0 up
        action[3] = -1.0; // finger 1 toward -x
        let t = joint_targets(
            ActionMode::TipDeltas,
            Some(TIP_SPEED),
            &action,
            &q,
            &tips,
            dt,
        );
        // Undo the gravity offset to find where the IK aimed.
        for i in 0..2 {
            let seed = [q[3 * i], q[3 * i + 1], q[3 * i + 2]];
            let mut goal = tips[i];
            if i == 0 {
                goal[2] += TIP_SPEED * dt;
            } else {
                goal[0] -= TIP_SPEED * dt;
            }
            let sol = robot::solve_ik(i, goal, seed);
            assert!(sol.residual < 1e-4, "reachable: {}", sol.residual);
            let hold = robot::gravity_torques(i, sol.q, GRAVITY);
            for j in 0..3 {
                assert!((t[3 * i + j] - (sol.q[j] - hold[j] / robot::KP[j])).abs() < 1e-9);
            }
        }
    }
}
