//! Where the blocks and goals are at reset, and the arena they must fit in.

use crate::env::EnvError;

/// Edge length of every block and goal silhouette (m).
pub const BLOCK_SIZE: f64 = 0.065;
/// Mass of each tool block (kg).
pub const BLOCK_MASS: f64 = 0.02;
/// Inner radius of the arena wall (m).
pub const WALL_INNER_RADIUS: f64 = 0.242;
/// Height of the arena wall above the floor (m).
pub const WALL_HEIGHT: f64 = 0.25;
/// The benchmark's `ARENA_BB` (observation frame): a goal must have at least half its
/// volume inside it.
pub const ARENA_MIN: [f64; 3] = [-0.15, -0.15, 0.0];
pub const ARENA_MAX: [f64; 3] = [0.15, 0.15, 0.3];
/// Quaternion (x, y, z, w) of no rotation.
pub const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

/// Position (observation frame, m) and orientation (unit quaternion x, y, z, w) of a cube.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubePose {
    pub position: [f64; 3],
    pub orientation: [f64; 4],
}

impl CubePose {
    pub const fn at(position: [f64; 3]) -> CubePose {
        CubePose {
            position,
            orientation: IDENTITY,
        }
    }
}

/// The two tool blocks and the two goal silhouettes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    pub blocks: [CubePose; 2],
    pub goals: [CubePose; 2],
}

impl Default for Layout {
    /// The benchmark's stacking2 initial layout.
    fn default() -> Self {
        Layout {
            blocks: [
                CubePose::at([0.0, 0.0, 0.0325]),
                CubePose::at([0.01, 0.08, 0.0325]),
            ],
            goals: [
                CubePose::at([-0.06, -0.06, 0.0325]),
                CubePose::at([-0.06, -0.06, 0.0975]),
            ],
        }
    }
}

/// Half-extents of the axis-aligned box around a cube of edge `size` rotated by `q` (the
/// same box the overlap metric uses).
pub fn aabb_half_extents(size: f64, q: [f64; 4]) -> [f64; 3] {
    crate::reward::aabb_half_extents([size; 3], q)
}

/// Fraction of a goal's (axis-aligned) box that lies inside `ARENA_BB`.
pub fn fraction_inside_arena(goal: &CubePose) -> f64 {
    let h = aabb_half_extents(BLOCK_SIZE, goal.orientation);
    let mut inside = 1.0;
    let mut volume = 1.0;
    for i in 0..3 {
        let lo = (goal.position[i] - h[i]).max(ARENA_MIN[i]);
        let hi = (goal.position[i] + h[i]).min(ARENA_MAX[i]);
        inside *= (hi - lo).max(0.0);
        volume *= 2.0 * h[i];
    }
    inside / volume
}

fn describe(name: &str, p: &CubePose) -> String {
    let [x, y, z] = p.position;
    format!("{name} at ({x:.4}, {y:.4}, {z:.4})")
}

impl Layout {
    /// Check what can be checked without physics: finite numbers, unit quaternions (they are
    /// normalised in place), blocks above the floor and inside the wall, goals inside the
    /// arena. Collisions between bodies are checked by the world, which knows the fingers.
    pub fn validate(&mut self) -> Result<(), EnvError> {
        let names = ["block_1", "block_2", "goal_1", "goal_2"];
        let (blocks, goals) = (&mut self.blocks, &mut self.goals);
        for (k, pose) in blocks.iter_mut().chain(goals.iter_mut()).enumerate() {
            let finite = pose
                .position
                .iter()
                .chain(pose.orientation.iter())
                .all(|v| v.is_finite());
            if !finite {
                return Err(EnvError::Setup {
                    what: format!("{} has a non-finite position or orientation", names[k]),
                });
            }
            let n = pose.orientation.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n < 1e-9 {
                return Err(EnvError::Setup {
                    what: format!("{} has a zero quaternion", names[k]),
                });
            }
            pose.orientation.iter_mut().for_each(|v| *v /= n);
        }
        for (k, block) in self.blocks.iter().enumerate() {
            let h = aabb_half_extents(BLOCK_SIZE, block.orientation);
            if block.position[2] - h[2] < -1e-3 {
                return Err(EnvError::Setup {
                    what: format!(
                        "{} is below the floor (its centre must be at z >= {:.4})",
                        describe(names[k], block),
                        h[2]
                    ),
                });
            }
            let r = block.position[0].hypot(block.position[1]) + h[0].hypot(h[1]);
            if r > WALL_INNER_RADIUS - 0.002 {
                return Err(EnvError::Setup {
                    what: format!(
                        "{} does not fit inside the arena wall (radius {WALL_INNER_RADIUS} m)",
                        describe(names[k], block)
                    ),
                });
            }
            if block.position[2] > WALL_HEIGHT {
                return Err(EnvError::Setup {
                    what: format!("{} is above the arena wall", describe(names[k], block)),
                });
            }
        }
        for (k, goal) in self.goals.iter().enumerate() {
            let inside = fraction_inside_arena(goal);
            if inside < 0.5 {
                return Err(EnvError::Setup {
                    what: format!(
                        "{} is outside the arena: {:.0} % of it lies inside [-0.15, 0.15]² × [0, 0.3], at least 50 % must",
                        describe(names[k + 2], goal),
                        inside * 100.0
                    ),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_layout_is_valid_and_far_goal_is_not() {
        let mut l = Layout::default();
        assert!(l.validate().is_ok());
        l.goals[1].position = [0.3, 0.0, 0.0975];
        assert!(matches!(l.validate(), Err(EnvError::Setup { .. })));
        let mut l = Layout::default();
        l.blocks[0].position[2] = 0.0;
        assert!(matches!(l.validate(), Err(EnvError::Setup { .. })));
        let mut l = Layout::default();
        l.blocks[1].position[0] = f64::NAN;
        assert!(matches!(l.validate(), Err(EnvError::Setup { .. })));
    }

    #[test]
    fn half_inside_is_the_limit() {
        let g = CubePose::at([0.15, 0.0, 0.0325]);
        assert!((fraction_inside_arena(&g) - 0.5).abs() < 1e-12);
    }
}
