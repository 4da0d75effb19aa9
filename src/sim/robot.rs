//! The TriFinger robot: geometry, joint limits, the benchmark's PD law, and fingertip
//! kinematics (forward kinematics, Jacobians, inverse kinematics) in f64 with nalgebra.
//!
//! Numbers follow CausalWorld's `trifinger_edu.urdf` and `trifinger.py` (see
//! docs/simulator.md). Positions are in the observation frame: z measured from the floor top,
//! which sits `FLOOR_HEIGHT` above the benchmark's world origin.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// Number of fingers, joints per finger, and joints in all.
pub const FINGERS: usize = 3;
pub const JOINTS_PER_FINGER: usize = 3;
pub const JOINTS: usize = FINGERS * JOINTS_PER_FINGER;

/// The benchmark's world z of the floor top used as the observation frame's origin (m).
pub const FLOOR_HEIGHT: f64 = 0.011;
/// Height of the finger bases (the upper joints) above the floor top (0.34 m world).
pub const BASE_Z: f64 = 0.34 - FLOOR_HEIGHT;
/// Horizontal distance of each finger base from the arena centre (m).
pub const BASE_RADIUS: f64 = 0.0455;

/// Offsets of the chain in the finger frame (x points from the base toward the arena centre,
/// z up): upper joint → middle joint → lower joint → fingertip centre.
pub const UPPER_TO_MIDDLE: [f64; 3] = [0.0, -0.014, 0.0];
pub const MIDDLE_TO_LOWER: [f64; 3] = [0.0, -0.03745, -0.16];
pub const LOWER_TO_TIP: [f64; 3] = [0.0, -0.008, -0.16];
/// Joint axes in the finger frame: the upper joint turns about the outward radial axis, the
/// middle and lower joints about the finger's y axis.
pub const JOINT_AXES: [[f64; 3]; 3] = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
/// Fingertip sphere radius (m).
pub const TIP_RADIUS: f64 = 0.0095;
/// Collision capsules standing in for the link meshes (segment ends in the link frame,
/// origin at the link's joint; radius in m). The fingertip sphere is exact.
pub const MIDDLE_LINK_CAPSULE: [[f64; 3]; 2] = [[0.0, -0.019, -0.015], [0.0, -0.019, -0.145]];
pub const MIDDLE_LINK_RADIUS: f64 = 0.011;
pub const LOWER_LINK_CAPSULE: [[f64; 3]; 2] = [[0.0, -0.009, -0.02], [0.0, -0.008, -0.135]];
pub const LOWER_LINK_RADIUS: f64 = 0.007;

/// Hard joint limits of the URDF (upper, middle, lower).
pub const URDF_LOWER: [f64; 3] = [
    -std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    -std::f64::consts::PI,
];
pub const URDF_UPPER: [f64; 3] = [
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::PI,
];
/// The range an action in [-1, 1] is mapped onto (per finger: upper, middle, lower joint).
pub const ACTION_LOWER: [f64; 3] = [-1.57, -1.2, -3.0];
pub const ACTION_UPPER: [f64; 3] = [1.0, 1.57, 3.0];
/// Initial joint positions at reset (`get_rest_pose`), per finger.
pub const REST_POSE: [f64; 3] = [
    0.0,
    std::f64::consts::FRAC_PI_4,
    -std::f64::consts::FRAC_PI_4,
];

/// PD law: τ = KP (q* − q) − KD q̇, then the safety stage.
pub const KP: [f64; 3] = [10.0, 10.0, 10.0];
pub const KD: [f64; 3] = [0.1, 0.3, 0.001];
/// Torque limit of every joint (N·m).
pub const MAX_TORQUE: f64 = 0.36;
/// Velocity damping of the safety stage (N·m·s/rad).
pub const SAFETY_KD: [f64; 3] = [0.08, 0.08, 0.04];

/// Link masses (kg), centres of mass (in the link frame, origin at the link's joint) and
/// inertia tensors about the centre of mass, from the URDF.
pub struct LinkInertia {
    pub mass: f64,
    pub com: [f64; 3],
    /// Row-major 3×3.
    pub inertia: [[f64; 3]; 3],
}

pub const UPPER_LINK: LinkInertia = LinkInertia {
    mass: 0.14854,
    com: [-0.079, 0.0, 0.0],
    inertia: [
        [0.00003, 0.00005, 0.0],
        [0.00005, 0.00041, 0.0],
        [0.0, 0.0, 0.00041],
    ],
};
pub const MIDDLE_LINK: LinkInertia = LinkInertia {
    mass: 0.14854,
    com: [0.0, -0.019, -0.079],
    inertia: [
        [0.00041, 0.0, 0.0],
        [0.0, 0.00041, 0.00005],
        [0.0, 0.00005, 0.00003],
    ],
};
/// The lower link's URDF values; the fingertip's 0.01 kg point mass is added to it when the
/// world is built (it is a fixed child link in the URDF).
pub const LOWER_LINK: LinkInertia = LinkInertia {
    mass: 0.0307,
    com: [0.0, -0.009, -0.089],
    // The URDF gives izz = 0 (a rod); a small positive value keeps the inertia invertible.
    inertia: [
        [0.00012, 0.0, 0.0],
        [0.0, 0.00012, 0.0],
        [0.0, 0.0, 0.000001],
    ],
};
pub const TIP_MASS: f64 = 0.01;

/// Yaw of finger `i`'s frame in the observation frame: the URDF's base yaw of −90° plus
/// −120° per finger (finger bases at azimuths 90°, −30°, −150°).
pub fn finger_yaw(i: usize) -> f64 {
    -std::f64::consts::FRAC_PI_2 - (i as f64) * 2.0 * std::f64::consts::FRAC_PI_3
}

/// Position of finger `i`'s upper joint (its base) in the observation frame.
pub fn finger_base(i: usize) -> Vector3<f64> {
    let yaw = finger_yaw(i);
    Vector3::new(-BASE_RADIUS * yaw.cos(), -BASE_RADIUS * yaw.sin(), BASE_Z)
}

/// Rotation from finger `i`'s frame to the observation frame.
pub fn finger_rotation(i: usize) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), finger_yaw(i))
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Map an action entry in [-1, 1] (clipped) to a joint target for joint `j` of a finger.
pub fn action_to_target(a: f64, j: usize) -> f64 {
    let a = a.clamp(-1.0, 1.0);
    ACTION_LOWER[j] + (a + 1.0) * 0.5 * (ACTION_UPPER[j] - ACTION_LOWER[j])
}

/// The benchmark's `joint_positions` mapping of a whole action (9 values, each clipped).
pub fn action_targets(action: &[f32]) -> [f64; JOINTS] {
    std::array::from_fn(|k| action_to_target(f64::from(action[k]), k % JOINTS_PER_FINGER))
}

/// The inverse of [`action_to_target`] (targets outside the action range are clipped).
pub fn target_to_action(q: f64, j: usize) -> f64 {
    (2.0 * (q - ACTION_LOWER[j]) / (ACTION_UPPER[j] - ACTION_LOWER[j]) - 1.0).clamp(-1.0, 1.0)
}

/// The benchmark's joint torque for joint `j` of a finger: PD toward `target`, clipped to
/// ±MAX_TORQUE, minus the safety damping, clipped again.
#[inline]
pub fn pd_torque(target: f64, q: f64, qd: f64, j: usize) -> f64 {
    let tau = KP[j] * (target - q) - KD[j] * qd;
    let tau = tau.clamp(-MAX_TORQUE, MAX_TORQUE) - SAFETY_KD[j] * qd;
    tau.clamp(-MAX_TORQUE, MAX_TORQUE)
}

/// Frames of one finger at a joint configuration, in the observation frame.
#[derive(Debug, Clone, Copy)]
pub struct FingerFrames {
    /// Joint origins (upper, middle, lower).
    pub joint_origins: [Vector3<f64>; 3],
    /// Joint axes (unit).
    pub joint_axes: [Vector3<f64>; 3],
    /// Link orientations (upper, middle, lower) relative to the observation frame.
    pub link_rotations: [Rotation3<f64>; 3],
    /// Fingertip centre.
    pub tip: Vector3<f64>,
}

/// Forward kinematics of finger `i` at joint angles `q` (upper, middle, lower).
pub fn finger_frames(i: usize, q: [f64; 3]) -> FingerFrames {
    let r0 = finger_rotation(i);
    let base = finger_base(i);
    let mut rot = r0;
    let mut origin = base;
    let offsets = [[0.0; 3], UPPER_TO_MIDDLE, MIDDLE_TO_LOWER];
    let mut joint_origins = [Vector3::zeros(); 3];
    let mut joint_axes = [Vector3::zeros(); 3];
    let mut link_rotations = [r0; 3];
    for j in 0..3 {
        origin += rot * v3(offsets[j]);
        let axis_local = nalgebra::Unit::new_normalize(v3(JOINT_AXES[j]));
        joint_origins[j] = origin;
        joint_axes[j] = rot * axis_local.into_inner();
        rot *= Rotation3::from_axis_angle(&axis_local, q[j]);
        link_rotations[j] = rot;
    }
    let tip = origin + rot * v3(LOWER_TO_TIP);
    FingerFrames {
        joint_origins,
        joint_axes,
        link_rotations,
        tip,
    }
}

/// Fingertip centre of finger `i` at `q`.
pub fn fingertip(i: usize, q: [f64; 3]) -> Vector3<f64> {
    finger_frames(i, q).tip
}

/// The 3×3 positional Jacobian d(tip)/dq of finger `i` at `q`.
pub fn fingertip_jacobian(i: usize, q: [f64; 3]) -> Matrix3<f64> {
    let f = finger_frames(i, q);
    let mut jac = Matrix3::zeros();
    for j in 0..3 {
        let col = f.joint_axes[j].cross(&(f.tip - f.joint_origins[j]));
        jac.set_column(j, &col);
    }
    jac
}

/// Fingertip positions of all fingers for a 9-vector of joint angles.
pub fn fingertips(q: &[f64; JOINTS]) -> [[f64; 3]; FINGERS] {
    let mut out = [[0.0; 3]; FINGERS];
    for (i, tip) in out.iter_mut().enumerate() {
        let t = fingertip(i, [q[3 * i], q[3 * i + 1], q[3 * i + 2]]);
        *tip = [t.x, t.y, t.z];
    }
    out
}

/// Result of [`solve_ik`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    pub q: [f64; 3],
    /// Distance from the reached fingertip to the target (m).
    pub residual: f64,
}

/// Inverse kinematics of one fingertip: damped least squares from `seed`, joint angles kept
/// inside the action range (the only targets an action can command).
pub fn solve_ik(i: usize, target: [f64; 3], seed: [f64; 3]) -> IkSolution {
    const ITERATIONS: usize = 40;
    const DAMPING: f64 = 0.01;
    let target = v3(target);
    let mut q = seed;
    for j in 0..3 {
        q[j] = q[j].clamp(ACTION_LOWER[j], ACTION_UPPER[j]);
    }
    let mut err = target - fingertip(i, q);
    for _ in 0..ITERATIONS {
        if err.norm() < 1e-6 {
            break;
        }
        let jac = fingertip_jacobian(i, q);
        let jjt = jac * jac.transpose() + Matrix3::identity() * (DAMPING * DAMPING);
        let Some(inv) = jjt.try_inverse() else { break };
        let dq = jac.transpose() * (inv * err);
        // Limit the step so the linearisation stays valid far from the target.
        let scale = (0.3 / dq.amax()).min(1.0);
        let mut next = q;
        for j in 0..3 {
            next[j] = (q[j] + scale * dq[j]).clamp(ACTION_LOWER[j], ACTION_UPPER[j]);
        }
        let next_err = target - fingertip(i, next);
        if next_err.norm() >= err.norm() && scale * dq.amax() < 1e-9 {
            break;
        }
        q = next;
        err = next_err;
    }
    IkSolution {
        q,
        residual: err.norm(),
    }
}

/// Generalised gravity force (N·m) on finger `i`'s joints at `q` (= −dV/dq); the PD must
/// supply its negative to hold still.
/// Used by the scripted controller to offset its targets (the PD has no integral term).
pub fn gravity_torques(i: usize, q: [f64; 3], gravity: f64) -> [f64; 3] {
    let f = finger_frames(i, q);
    // Link centres of mass in the observation frame, with their masses.
    let links = [&UPPER_LINK, &MIDDLE_LINK, &LOWER_LINK];
    let mut coms = [(Vector3::zeros(), 0.0); 4];
    for k in 0..3 {
        coms[k] = (
            f.joint_origins[k] + f.link_rotations[k] * v3(links[k].com),
            links[k].mass,
        );
    }
    coms[3] = (f.tip, TIP_MASS);
    let force = Vector3::new(0.0, 0.0, -gravity);
    let mut tau = [0.0; 3];
    for j in 0..3 {
        for (k, (com, mass)) in coms.iter().enumerate() {
            // Link k hangs from joint j when it lies at or below it in the chain.
            let below = if k == 3 { true } else { k >= j };
            if below {
                tau[j] += f.joint_axes[j].dot(&(com - f.joint_origins[j]).cross(&(force * *mass)));
            }
        }
    }
    tau
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_down_and_rest_pose_match_the_benchmark() {
        // q = 0: tips hang straight down at world z 0.020 (obs 0.009).
        for i in 0..3 {
            let t = fingertip(i, [0.0; 3]);
            assert!((t.z - (0.020 - FLOOR_HEIGHT)).abs() < 1e-9, "{t}");
        }
        // Rest pose: obs z ≈ 0.056, ≈ 0.17 m from the centre.
        for i in 0..3 {
            let t = fingertip(i, REST_POSE);
            assert!((t.z - 0.056).abs() < 0.001, "{t}");
            let r = (t.x * t.x + t.y * t.y).sqrt();
            assert!((r - 0.17).abs() < 0.002, "{r}");
        }
        // Finger bases at azimuths 90°, −30°, −150°.
        for (i, az) in [90.0f64, -30.0, -150.0].iter().enumerate() {
            let b = finger_base(i);
            let got = b.y.atan2(b.x).to_degrees();
            assert!((got - az).abs() < 1e-9, "{got}");
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let q = [0.3, 0.5, -1.1];
        for i in 0..3 {
            let jac = fingertip_jacobian(i, q);
            for j in 0..3 {
                let mut qp = q;
                let mut qm = q;
                qp[j] += 1e-6;
                qm[j] -= 1e-6;
                let fd = (fingertip(i, qp) - fingertip(i, qm)) / 2e-6;
                assert!((fd - jac.column(j)).norm() < 1e-6);
            }
        }
    }

    #[test]
    fn ik_reaches_reachable_points() {
        let q_true = [0.2, 0.6, -1.3];
        for i in 0..3 {
            let target = fingertip(i, q_true);
            let sol = solve_ik(i, [target.x, target.y, target.z], REST_POSE);
            assert!(sol.residual < 1e-5, "finger {i}: {sol:?}");
        }
    }

    #[test]
    fn gravity_torque_matches_potential_gradient() {
        // τ_g = −dV/dq with V = Σ m g z.
        let q = [0.3, 0.4, -0.9];
        let potential = |q: [f64; 3]| {
            let f = finger_frames(0, q);
            let links = [&UPPER_LINK, &MIDDLE_LINK, &LOWER_LINK];
            let mut v = 0.0;
            for k in 0..3 {
                v += links[k].mass
                    * 9.81
                    * (f.joint_origins[k] + f.link_rotations[k] * v3(links[k].com)).z;
            }
            v + TIP_MASS * 9.81 * f.tip.z
        };
        let tau = gravity_torques(0, q, 9.81);
        for j in 0..3 {
            let mut qp = q;
            let mut qm = q;
            qp[j] += 1e-6;
            qm[j] -= 1e-6;
            let grad = (potential(qp) - potential(qm)) / 2e-6;
            assert!((tau[j] + grad).abs() < 1e-6, "{j}: {} vs {}", tau[j], -grad);
        }
    }

    #[test]
    fn pd_law_clips_and_damps() {
        assert_eq!(pd_torque(1.0, 0.0, 0.0, 0), MAX_TORQUE);
        assert_eq!(pd_torque(-1.0, 0.0, 0.0, 2), -MAX_TORQUE);
        let t = pd_torque(0.01, 0.0, 0.5, 1);
        assert!((t - ((0.1f64 - 0.15).clamp(-0.36, 0.36) - 0.04)).abs() < 1e-12);
        assert_eq!(action_to_target(-1.0, 1), -1.2);
        assert_eq!(action_to_target(1.0, 2), 3.0);
        assert!((target_to_action(action_to_target(0.3, 0), 0) - 0.3).abs() < 1e-12);
    }
}
