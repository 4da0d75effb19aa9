//! What a reward program may read at one control step.
//!
//! Positions are in the benchmark's observation frame (z measured from the floor top),
//! metres; quaternions are (x, y, z, w); velocities in m/s and rad/s.

/// A tool block's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BlockState {
    pub position: [f64; 3],
    pub orientation: [f64; 4],
    pub linear_velocity: [f64; 3],
    pub angular_velocity: [f64; 3],
    /// Edge lengths (m).
    pub size: [f64; 3],
}

/// A goal silhouette's pose (goals never move during an episode).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GoalState {
    pub position: [f64; 3],
    pub orientation: [f64; 4],
    pub size: [f64; 3],
}

/// A snapshot of everything the language's built-ins can observe.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Observables {
    /// Seconds since reset.
    pub time: f64,
    /// Fingertip centres, one row per finger.
    pub tips: [[f64; 3]; 3],
    pub joint_positions: [f64; 9],
    pub joint_velocities: [f64; 9],
    pub blocks: [BlockState; 2],
    pub goals: [GoalState; 2],
    /// Contact force each fingertip (the finger's lower link) exerts on each block,
    /// `[finger][block]`, N in the world frame, pointing into the block; the mean over the
    /// control step's physics steps. Zero where they do not touch.
    pub tip_forces: [[[f64; 3]; 2]; 3],
    /// Contact force block_2 exerts on block_1 (N, world frame, into block_1; the mean over
    /// the control step's physics steps). Zero where they do not touch.
    pub block_contact: [f64; 3],
}

/// Half-extents of the axis-aligned box around a box of `size` rotated by `q` (x, y, z, w;
/// normalised here, so a slightly denormalised quaternion from the solver is fine).
pub fn aabb_half_extents(size: [f64; 3], q: [f64; 4]) -> [f64; 3] {
    let [x, y, z, w] = q;
    let n = (x * x + y * y + z * z + w * w).sqrt();
    let (x, y, z, w) = if n > 0.0 {
        (x / n, y / n, z / n, w / n)
    } else {
        (0.0, 0.0, 0.0, 1.0)
    };
    // Rotation matrix rows; the AABB half-extent along axis i is Σ_j |R_ij| · h_j.
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let h = [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0];
    let mut out = [0.0; 3];
    for i in 0..3 {
        out[i] = r[i][0].abs() * h[0] + r[i][1].abs() * h[1] + r[i][2].abs() * h[2];
    }
    out
}

/// The benchmark's fractional success for one block and one goal: the overlap volume of
/// their axis-aligned bounding boxes divided by the volume of the goal's box, in [0, 1].
pub fn overlap_fraction(block: &BlockState, goal: &GoalState) -> f64 {
    let hb = aabb_half_extents(block.size, block.orientation);
    let hg = aabb_half_extents(goal.size, goal.orientation);
    let mut inter = 1.0;
    let mut goal_volume = 1.0;
    for i in 0..3 {
        let lo = (block.position[i] - hb[i]).max(goal.position[i] - hg[i]);
        let hi = (block.position[i] + hb[i]).min(goal.position[i] + hg[i]);
        inter *= (hi - lo).max(0.0);
        goal_volume *= 2.0 * hg[i];
    }
    if goal_volume > 0.0 {
        (inter / goal_volume).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE: [f64; 3] = [0.065; 3];
    const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

    fn block_at(p: [f64; 3]) -> BlockState {
        BlockState {
            position: p,
            orientation: IDENTITY,
            size: CUBE,
            ..Default::default()
        }
    }

    #[test]
    fn full_partial_and_no_overlap() {
        let goal = GoalState {
            position: [0.0, 0.0, 0.0325],
            orientation: IDENTITY,
            size: CUBE,
        };
        assert!((overlap_fraction(&block_at([0.0, 0.0, 0.0325]), &goal) - 1.0).abs() < 1e-12);
        // A 6.5 mm shift along one axis costs 10 % (causalworld-facts.md).
        let shifted = overlap_fraction(&block_at([0.0065, 0.0, 0.0325]), &goal);
        assert!((shifted - 0.9).abs() < 1e-9, "{shifted}");
        assert_eq!(overlap_fraction(&block_at([0.2, 0.0, 0.0325]), &goal), 0.0);
    }

    #[test]
    fn yawed_block_has_a_larger_box() {
        let s = std::f64::consts::FRAC_PI_8.sin();
        let c = std::f64::consts::FRAC_PI_8.cos();
        let h = aabb_half_extents(CUBE, [0.0, 0.0, s, c]); // 45° about z
        assert!((h[0] - 0.0325 * 2f64.sqrt()).abs() < 1e-9);
        assert!((h[2] - 0.0325).abs() < 1e-12);
    }
}
