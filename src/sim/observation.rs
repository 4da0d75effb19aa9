//! The benchmark's structured observation: 84 values, normalised to [-1, 1] except the
//! `type` entries (documented index by index in docs/simulator.md).

use crate::reward::Observables;
use std::ops::Range;

/// Length of the observation vector.
pub const OBS_DIM: usize = 84;

/// Index ranges of each part (see docs/simulator.md).
pub const TIME_LEFT: usize = 0;
pub const JOINT_POSITIONS: Range<usize> = 1..10;
pub const JOINT_VELOCITIES: Range<usize> = 10..19;
pub const END_EFFECTOR_POSITIONS: Range<usize> = 19..28;
/// Start of tool block `b` (0 or 1): type, size(3), position(3), quaternion(4), linear
/// velocity(3), angular velocity(3).
pub const fn block_start(b: usize) -> usize {
    28 + 17 * b
}
/// Start of goal `g` (0 or 1): type, size(3), position(3), quaternion(4).
pub const fn goal_start(g: usize) -> usize {
    62 + 11 * g
}
/// Offsets inside a block or goal section.
pub const TYPE: usize = 0;
pub const SIZE: usize = 1;
pub const POSITION: usize = 4;
pub const ORIENTATION: usize = 7;
pub const LINEAR_VELOCITY: usize = 11;
pub const ANGULAR_VELOCITY: usize = 14;

/// Raw `type` values: the benchmark leaves these unnormalised.
pub const BLOCK_TYPE: f32 = 1.0;
pub const GOAL_TYPE: f32 = 20.0;

/// Bounds used for normalisation, x̂ = 2 (x − lo) / (hi − lo) − 1 (no clipping).
pub mod bounds {
    pub const JOINT_POSITION_LOW: [f64; 3] = [-1.57, -1.2, -3.0];
    pub const JOINT_POSITION_HIGH: [f64; 3] = [1.0, 1.57, 3.0];
    pub const JOINT_VELOCITY: f64 = 50.0;
    pub const POSITION_LOW: [f64; 3] = [-0.5, -0.5, 0.0];
    pub const POSITION_HIGH: [f64; 3] = [0.5, 0.5, 0.5];
    pub const SIZE_LOW: f64 = 0.03;
    pub const SIZE_HIGH: f64 = 0.1;
    pub const QUATERNION: f64 = 10.0;
    pub const LINEAR_VELOCITY: f64 = 0.5;
    pub const ANGULAR_VELOCITY: f64 = std::f64::consts::PI;
}

#[inline]
fn norm(x: f64, lo: f64, hi: f64) -> f32 {
    (2.0 * (x - lo) / (hi - lo) - 1.0) as f32
}

fn write_position(p: &[f64; 3], out: &mut [f32]) {
    for a in 0..3 {
        out[a] = norm(p[a], bounds::POSITION_LOW[a], bounds::POSITION_HIGH[a]);
    }
}

fn write_size(s: &[f64; 3], out: &mut [f32]) {
    for a in 0..3 {
        out[a] = norm(s[a], bounds::SIZE_LOW, bounds::SIZE_HIGH);
    }
}

fn write_symmetric(v: &[f64], bound: f64, out: &mut [f32]) {
    for (o, x) in out.iter_mut().zip(v) {
        *o = norm(*x, -bound, bound);
    }
}

/// Write the 84-value observation of `o` into `out` (which must hold [`OBS_DIM`] values).
/// `episode_seconds` is the episode's length T_max; time left = T_max − o.time.
pub fn write_observation(o: &Observables, episode_seconds: f64, out: &mut [f32]) {
    debug_assert_eq!(out.len(), OBS_DIM);
    let out = &mut out[..OBS_DIM];
    out[TIME_LEFT] = if episode_seconds > 0.0 {
        norm(episode_seconds - o.time, 0.0, episode_seconds)
    } else {
        -1.0
    };
    for k in 0..9 {
        let j = k % 3;
        out[JOINT_POSITIONS.start + k] = norm(
            o.joint_positions[k],
            bounds::JOINT_POSITION_LOW[j],
            bounds::JOINT_POSITION_HIGH[j],
        );
    }
    write_symmetric(
        &o.joint_velocities,
        bounds::JOINT_VELOCITY,
        &mut out[JOINT_VELOCITIES],
    );
    for (i, tip) in o.tips.iter().enumerate() {
        let s = END_EFFECTOR_POSITIONS.start + 3 * i;
        write_position(tip, &mut out[s..s + 3]);
    }
    for (b, block) in o.blocks.iter().enumerate() {
        let s = block_start(b);
        out[s + TYPE] = BLOCK_TYPE;
        write_size(&block.size, &mut out[s + SIZE..s + SIZE + 3]);
        write_position(&block.position, &mut out[s + POSITION..s + POSITION + 3]);
        write_symmetric(
            &block.orientation,
            bounds::QUATERNION,
            &mut out[s + ORIENTATION..s + ORIENTATION + 4],
        );
        write_symmetric(
            &block.linear_velocity,
            bounds::LINEAR_VELOCITY,
            &mut out[s + LINEAR_VELOCITY..s + LINEAR_VELOCITY + 3],
        );
        write_symmetric(
            &block.angular_velocity,
            bounds::ANGULAR_VELOCITY,
            &mut out[s + ANGULAR_VELOCITY..s + ANGULAR_VELOCITY + 3],
        );
    }
    for (g, goal) in o.goals.iter().enumerate() {
        let s = goal_start(g);
        out[s + TYPE] = GOAL_TYPE;
        write_size(&goal.size, &mut out[s + SIZE..s + SIZE + 3]);
        write_position(&goal.position, &mut out[s + POSITION..s + POSITION + 3]);
        write_symmetric(
            &goal.orientation,
            bounds::QUATERNION,
            &mut out[s + ORIENTATION..s + ORIENTATION + 4],
        );
    }
}

/// Human-readable name of observation entry `k` (for traces and docs).
pub fn entry_name(k: usize) -> String {
    const AXES: [&str; 3] = ["x", "y", "z"];
    const QUAT: [&str; 4] = ["qx", "qy", "qz", "qw"];
    const JOINT: [&str; 3] = ["upper", "middle", "lower"];
    match k {
        TIME_LEFT => "time_left".into(),
        1..=9 => format!(
            "joint_position[finger {} {}]",
            (k - 1) / 3,
            JOINT[(k - 1) % 3]
        ),
        10..=18 => format!(
            "joint_velocity[finger {} {}]",
            (k - 10) / 3,
            JOINT[(k - 10) % 3]
        ),
        19..=27 => format!(
            "end_effector[finger {}].{}",
            (k - 19) / 3,
            AXES[(k - 19) % 3]
        ),
        28..=61 => {
            let b = (k - 28) / 17;
            let o = (k - 28) % 17;
            let field = match o {
                0 => "type".to_string(),
                1..=3 => format!("size.{}", AXES[o - 1]),
                4..=6 => format!("position.{}", AXES[o - 4]),
                7..=10 => format!("orientation.{}", QUAT[o - 7]),
                11..=13 => format!("linear_velocity.{}", AXES[o - 11]),
                _ => format!("angular_velocity.{}", AXES[o - 14]),
            };
            format!("tool_block_{}.{field}", b + 1)
        }
        62..=83 => {
            let g = (k - 62) / 11;
            let o = (k - 62) % 11;
            let field = match o {
                0 => "type".to_string(),
                1..=3 => format!("size.{}", AXES[o - 1]),
                4..=6 => format!("position.{}", AXES[o - 4]),
                _ => format!("orientation.{}", QUAT[o - 7]),
            };
            format!("goal_block_{}.{field}", g + 1)
        }
        _ => format!("out_of_range[{k}]"),
    }
}
