//! What a frame shows, built from the simulator's own geometry (`sim::robot`,
//! `sim::layout`): the floor and the arena wall, the three fingers (middle and lower links
//! as their collision capsules, the fingertip spheres, the upper link as a capsule through
//! its centre of mass), both blocks, and both goals as outlines.

use super::palette::{Material, GOAL_1, GOAL_2};
use super::raster::{Camera, Canvas, View, V3};
use crate::sim::layout::{CubePose, BLOCK_SIZE, WALL_HEIGHT, WALL_INNER_RADIUS};
use crate::sim::robot::{self, FINGERS};
use nalgebra::{Quaternion, Rotation3, UnitQuaternion};

/// Everything drawn in one frame: the state after a control step.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// 1-based control step.
    pub step: u32,
    /// Seconds since reset.
    pub time: f64,
    /// Joint angles (rad), finger 0 upper/middle/lower, then fingers 1 and 2.
    pub joint_positions: [f64; 9],
    pub blocks: [CubePose; 2],
    pub goals: [CubePose; 2],
    /// This step's reward and the task's success value.
    pub reward: f64,
    pub success: f64,
}

/// Polygon sides of the floor disc and the wall (the simulator's wall has 38 boxes).
const WALL_SIDES: usize = 38;
/// Radius of the darker floor ring drawn outside the wall (m).
const OUTSIDE_RADIUS: f64 = 0.30;
/// Sides of a capsule's or a sphere's tessellation.
const ROUND_SIDES: usize = 10;

/// (cos, sin) of the tessellation's angles, k = 0..=ROUND_SIDES.
static RING: std::sync::LazyLock<[(f64, f64); ROUND_SIDES + 1]> = std::sync::LazyLock::new(|| {
    std::array::from_fn(|k| {
        let t = std::f64::consts::TAU * k as f64 / ROUND_SIDES as f64;
        (t.cos(), t.sin())
    })
});

fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

fn rotation(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
}

/// The corners of a cube of edge `size` at `pose`, index bits (x, y, z) = (1, 2, 4).
pub fn cube_corners(pose: &CubePose, size: f64) -> [V3; 8] {
    let r = rotation(pose.orientation);
    let c = v3(pose.position);
    let h = size / 2.0;
    std::array::from_fn(|k| {
        let s = |bit: usize| if k & bit != 0 { h } else { -h };
        c + r * V3::new(s(1), s(2), s(4))
    })
}

/// A flat-shaded solid: triangles with outward normals.
fn cube(canvas: &mut Canvas, view: &View, pose: &CubePose, material: Material) {
    let p = cube_corners(pose, BLOCK_SIZE);
    let r = rotation(pose.orientation);
    // Faces as corner quads (counter-clockwise seen from outside) with their local normals.
    let faces: [([usize; 4], [f64; 3]); 6] = [
        ([0, 2, 6, 4], [-1.0, 0.0, 0.0]),
        ([1, 5, 7, 3], [1.0, 0.0, 0.0]),
        ([0, 4, 5, 1], [0.0, -1.0, 0.0]),
        ([2, 3, 7, 6], [0.0, 1.0, 0.0]),
        ([0, 1, 3, 2], [0.0, 0.0, -1.0]),
        ([4, 6, 7, 5], [0.0, 0.0, 1.0]),
    ];
    for (q, n) in faces {
        let n = r * v3(n);
        canvas.triangle(view, [p[q[0]], p[q[1]], p[q[2]]], &n, material, true);
        canvas.triangle(view, [p[q[0]], p[q[2]], p[q[3]]], &n, material, true);
    }
}

/// Two unit vectors perpendicular to `axis` (unit) and to each other.
fn perpendiculars(axis: &V3) -> (V3, V3) {
    let helper = if axis.x.abs() < 0.9 { V3::x() } else { V3::y() };
    let u = axis.cross(&helper).normalize();
    (u, axis.cross(&u))
}

/// A capsule from `a` to `b` of radius `r`: a prism of [`ROUND_SIDES`] sides with a
/// faceted half sphere on each end.
fn capsule(canvas: &mut Canvas, view: &View, a: &V3, b: &V3, r: f64, material: Material) {
    let d = b - a;
    let len = d.norm();
    if len < 1e-9 {
        sphere(canvas, view, a, r, material);
        return;
    }
    let axis = d / len;
    let (u, w) = perpendiculars(&axis);
    let ring = |k: usize| u * RING[k].0 + w * RING[k].1;
    for k in 0..ROUND_SIDES {
        let (e0, e1) = (ring(k), ring(k + 1));
        let n = (e0 + e1).normalize();
        let quad = [a + e0 * r, a + e1 * r, b + e1 * r, b + e0 * r];
        canvas.triangle(view, [quad[0], quad[1], quad[2]], &n, material, true);
        canvas.triangle(view, [quad[0], quad[2], quad[3]], &n, material, true);
    }
    hemisphere(canvas, view, b, &axis, &u, &w, r, material);
    hemisphere(canvas, view, a, &-axis, &w, &u, r, material);
}

/// A half sphere on `centre` bulging along `pole` (unit), tessellated in two bands.
#[allow(clippy::too_many_arguments)]
fn hemisphere(
    canvas: &mut Canvas,
    view: &View,
    centre: &V3,
    pole: &V3,
    u: &V3,
    w: &V3,
    r: f64,
    material: Material,
) {
    const BANDS: usize = 2;
    // (cos, sin) of the bands' latitudes: 0, 45°, 90°.
    const LAT: [(f64, f64); BANDS + 1] = [
        (1.0, 0.0),
        (
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ),
        (0.0, 1.0),
    ];
    let point = |band: usize, k: usize| {
        let dir = (u * RING[k].0 + w * RING[k].1) * LAT[band].0 + pole * LAT[band].1;
        centre + dir * r
    };
    for band in 0..BANDS {
        for k in 0..ROUND_SIDES {
            let (p0, p1) = (point(band, k), point(band, k + 1));
            let (p2, p3) = (point(band + 1, k + 1), point(band + 1, k));
            let n = ((p0 + p1 + p2 + p3) / 4.0 - centre).normalize();
            canvas.triangle(view, [p0, p1, p2], &n, material, true);
            if band + 1 < BANDS {
                canvas.triangle(view, [p0, p2, p3], &n, material, true);
            }
        }
    }
}

fn sphere(canvas: &mut Canvas, view: &View, c: &V3, r: f64, material: Material) {
    let (u, w) = perpendiculars(&V3::z());
    hemisphere(canvas, view, c, &V3::z(), &u, &w, r, material);
    hemisphere(canvas, view, c, &-V3::z(), &w, &u, r, material);
}

/// The parts that never move: the floor (inside and outside the wall) and the wall's inner
/// faces, culled where they face away so the near half does not hide the arena.
pub fn draw_static(canvas: &mut Canvas, view: &View) {
    let corner = |r: f64, k: usize, z: f64| {
        let t = std::f64::consts::TAU * (k as f64 + 0.5) / WALL_SIDES as f64;
        V3::new(r * t.cos(), r * t.sin(), z)
    };
    let up = V3::z();
    let inner = WALL_INNER_RADIUS;
    for k in 0..WALL_SIDES {
        let (a, b) = (corner(inner, k, 0.0), corner(inner, k + 1, 0.0));
        canvas.triangle(view, [V3::zeros(), a, b], &up, Material::Floor, false);
        let (c, d) = (
            corner(OUTSIDE_RADIUS, k, 0.0),
            corner(OUTSIDE_RADIUS, k + 1, 0.0),
        );
        canvas.triangle(view, [a, c, d], &up, Material::Outside, false);
        canvas.triangle(view, [a, d, b], &up, Material::Outside, false);
        let (at, bt) = (
            corner(inner, k, WALL_HEIGHT),
            corner(inner, k + 1, WALL_HEIGHT),
        );
        let inward = -((a + b) / 2.0).normalize();
        canvas.triangle(view, [a, b, bt], &inward, Material::Wall, true);
        canvas.triangle(view, [a, bt, at], &inward, Material::Wall, true);
    }
}

/// The upper link has no collider in the simulator; it is drawn as a capsule of the middle
/// link's radius from its joint to twice its centre of mass (the motor housing reaches out
/// from the finger base).
fn upper_link_segment() -> [V3; 2] {
    [V3::zeros(), v3(robot::UPPER_LINK.com) * 2.0]
}

/// The fingers at `q` and both blocks. Seen from the top the fingers hang over the blocks,
/// so there they are drawn see-through (dithered).
pub fn draw_moving(canvas: &mut Canvas, view: &View, s: &Snapshot) {
    let q = &s.joint_positions;
    canvas.dither = matches!(view.camera, Camera::Top { .. });
    for i in 0..FINGERS {
        let f = robot::finger_frames(i, [q[3 * i], q[3 * i + 1], q[3 * i + 2]]);
        let at = |link: usize, p: &V3| f.joint_origins[link] + f.link_rotations[link] * p;
        let link_segment = |link: usize, seg: [[f64; 3]; 2]| {
            let [a, b] = seg.map(v3);
            (at(link, &a), at(link, &b))
        };
        let [u0, u1] = upper_link_segment();
        let (a, b) = (at(0, &u0), at(0, &u1));
        capsule(
            canvas,
            view,
            &a,
            &b,
            robot::MIDDLE_LINK_RADIUS,
            Material::UpperLink,
        );
        let (a, b) = link_segment(1, robot::MIDDLE_LINK_CAPSULE);
        capsule(
            canvas,
            view,
            &a,
            &b,
            robot::MIDDLE_LINK_RADIUS,
            Material::MiddleLink,
        );
        let (a, b) = link_segment(2, robot::LOWER_LINK_CAPSULE);
        capsule(
            canvas,
            view,
            &a,
            &b,
            robot::LOWER_LINK_RADIUS,
            Material::LowerLink,
        );
        sphere(canvas, view, &f.tip, robot::TIP_RADIUS, Material::Fingertip);
    }
    canvas.dither = false;
    cube(canvas, view, &s.blocks[0], Material::Block1);
    cube(canvas, view, &s.blocks[1], Material::Block2);
}

/// The goals' edges, over everything.
pub fn draw_goals(canvas: &mut Canvas, view: &View, s: &Snapshot) {
    const EDGES: [(usize, usize); 12] = [
        (0, 1),
        (2, 3),
        (4, 5),
        (6, 7),
        (0, 2),
        (1, 3),
        (4, 6),
        (5, 7),
        (0, 4),
        (1, 5),
        (2, 6),
        (3, 7),
    ];
    for (goal, colour) in s.goals.iter().zip([GOAL_1, GOAL_2]) {
        let p = cube_corners(goal, BLOCK_SIZE);
        for (i, j) in EDGES {
            canvas.line(view, &p[i], &p[j], colour);
        }
    }
}

/// A rotation about z (for the cameras' placement).
pub fn about_z(angle: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&V3::z_axis(), angle)
}
