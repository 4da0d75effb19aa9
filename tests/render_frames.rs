//! The renderer is pure: hand-built snapshots (no physics) drawn to frames, checked by where
//! the materials' colours land, not against golden images.

mod render_support;

use kcac::render::palette::{Material, GOAL_2};
use kcac::render::{RenderOptions, Renderer, Snapshot};
use kcac::sim::layout::{CubePose, Layout};
use kcac::sim::robot::REST_POSE;
use nalgebra::Vector3;
use render_support::*;

fn snapshot(blocks: [CubePose; 2], goals: [CubePose; 2]) -> Snapshot {
    Snapshot {
        step: 1,
        time: 0.012,
        joint_positions: std::array::from_fn(|k| REST_POSE[k % 3]),
        blocks,
        goals,
        reward: 0.5,
        success: 0.25,
    }
}

fn draw(s: &Snapshot) -> (Renderer, Image) {
    let r = Renderer::new(&RenderOptions::default(), "stack");
    let f = r.frame(s, 1666);
    let img = from_indices(f.w, f.h, &f.pixels);
    (r, img)
}

#[test]
fn a_stacked_block_is_above_the_other_and_inside_goal_2() {
    let l = Layout::default();
    // block_1 on goal_1, block_2 on it: goal_2's pose.
    let s = snapshot(l.goals, l.goals);
    let (r, img) = draw(&s);
    let w = r.views()[0].viewport.w;
    // Side view: block_2's colour above block_1's (smaller y is higher on screen).
    let b1 = img.material(0, w, Material::Block1);
    let b2 = img.material(0, w, Material::Block2);
    assert!(
        b1.len() > 100 && b2.len() > 100,
        "{} {}",
        b1.len(),
        b2.len()
    );
    let (c1, c2) = (centroid(&b1), centroid(&b2));
    assert!(c2.1 < c1.1 - 10.0, "block_2 at {c2:?}, block_1 at {c1:?}");
    // In every column showing both, all of block_2 is above all of block_1.
    let mut columns = 0;
    for x in 0..w {
        let x = x as f64 + 0.5;
        let lowest_2 = b2
            .iter()
            .filter(|p| p.0 == x)
            .map(|p| p.1)
            .fold(f64::NAN, f64::max);
        let highest_1 = b1
            .iter()
            .filter(|p| p.0 == x)
            .map(|p| p.1)
            .fold(f64::NAN, f64::min);
        if lowest_2.is_finite() && highest_1.is_finite() {
            columns += 1;
            assert!(
                lowest_2 <= highest_1 + 1.0,
                "column {x}: {lowest_2} vs {highest_1}"
            );
        }
    }
    assert!(columns > 15, "{columns}");
    // Top view: block_2 covers block_1 and lies inside goal_2's outline.
    let top = img.material(w, 2 * w, Material::Block2);
    assert!(top.len() > 200, "{}", top.len());
    assert!(
        img.material(w, 2 * w, Material::Block1).len() < 10,
        "block_1 hidden"
    );
    let outline = bbox(&img.colour(w, 2 * w, GOAL_2));
    let inside = top
        .iter()
        .filter(|p| p.0 >= outline.0 && p.0 <= outline.2 && p.1 >= outline.1 && p.1 <= outline.3)
        .count();
    assert!(
        inside as f64 >= 0.95 * top.len() as f64,
        "{inside} of {}",
        top.len()
    );
}

#[test]
fn blocks_are_drawn_where_the_layout_puts_them() {
    let l = Layout::default();
    let s = snapshot(l.blocks, l.goals);
    let (r, img) = draw(&s);
    let [side, top] = *r.views();
    let w = side.viewport.w;
    for (b, m) in [(0, Material::Block1), (1, Material::Block2)] {
        let p = l.blocks[b].position;
        let centre = Vector3::new(p[0], p[1], p[2]);
        // Top view: the visible top face's centroid is the projected centre.
        let want = top
            .project(&(centre + Vector3::new(0.0, 0.0, 0.0325)))
            .unwrap();
        let got = centroid(&img.material(w, 2 * w, m));
        assert!(
            (got.0 - want[0]).abs() < 3.0 && (got.1 - want[1]).abs() < 3.0,
            "top view block_{}: {got:?} vs {want:?}",
            b + 1
        );
        // Side view: the visible faces' centroid is within a few pixels of the centre's
        // projection.
        let want = side.project(&centre).unwrap();
        let got = centroid(&img.material(0, w, m));
        assert!(
            (got.0 - want[0]).abs() < 6.0 && (got.1 - want[1]).abs() < 6.0,
            "side view block_{}: {got:?} vs {want:?}",
            b + 1
        );
    }
    // The fingers and the arena are drawn too.
    for m in [
        Material::Floor,
        Material::Wall,
        Material::MiddleLink,
        Material::LowerLink,
        Material::Fingertip,
    ] {
        assert!(!img.material(0, w, m).is_empty(), "{m:?} in the side view");
    }
    assert!(!img.material(w, 2 * w, Material::Fingertip).is_empty());
}

#[test]
fn the_same_snapshot_gives_the_same_frame_and_a_moved_block_does_not() {
    let l = Layout::default();
    let s = snapshot(l.blocks, l.goals);
    let r = Renderer::new(&RenderOptions::default(), "stack");
    assert_eq!(r.frame(&s, 10), r.frame(&s, 10));
    let mut moved = s.clone();
    moved.blocks[1].position[0] += 0.02;
    assert_ne!(r.frame(&s, 10), r.frame(&moved, 10));
}
