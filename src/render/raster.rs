//! A small software rasteriser: flat-shaded triangles with a depth buffer, lines and bitmap
//! text, into a frame of palette indices. Two cameras: a perspective one and an orthographic
//! one looking straight down.

use super::font;
use super::palette::{Material, SHADES};
use nalgebra::Vector3;

pub type V3 = Vector3<f64>;

/// A rectangle of the frame a camera draws into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Viewport {
    pub x: usize,
    pub y: usize,
    pub w: usize,
    pub h: usize,
}

/// How world points (observation frame, m) map to pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Camera {
    /// A pinhole at `eye` looking at `target`, z up, `fov_y` the vertical field of view (rad).
    Perspective { eye: V3, target: V3, fov_y: f64 },
    /// Straight down onto the xy plane: `center` in the middle, `pixels_per_m`, +x right and
    /// +y up.
    Top { center: [f64; 2], pixels_per_m: f64 },
}

/// A camera bound to a viewport: projection and culling.
#[derive(Debug, Clone, Copy)]
pub struct View {
    pub viewport: Viewport,
    pub camera: Camera,
    /// Perspective basis (right, up, forward) and focal length in pixels.
    basis: [V3; 3],
    focal: f64,
}

/// Nearest distance in front of a perspective camera that is drawn (m).
const NEAR: f64 = 0.01;

impl View {
    pub fn new(viewport: Viewport, camera: Camera) -> View {
        let (basis, focal) = match camera {
            Camera::Perspective { eye, target, fov_y } => {
                let f = (target - eye).normalize();
                let r = f.cross(&V3::z()).normalize();
                let u = r.cross(&f);
                ([r, u, f], viewport.h as f64 / 2.0 / (fov_y / 2.0).tan())
            }
            Camera::Top { pixels_per_m, .. } => ([V3::x(), V3::y(), -V3::z()], pixels_per_m),
        };
        View {
            viewport,
            camera,
            basis,
            focal,
        }
    }

    /// Screen position (pixels, in the whole frame) and closeness (larger is nearer) of `p`;
    /// None behind a perspective camera.
    pub fn project(&self, p: &V3) -> Option<[f64; 3]> {
        let cx = self.viewport.x as f64 + self.viewport.w as f64 / 2.0;
        let cy = self.viewport.y as f64 + self.viewport.h as f64 / 2.0;
        match self.camera {
            Camera::Perspective { eye, .. } => {
                let d = p - eye;
                let z = d.dot(&self.basis[2]);
                if z < NEAR {
                    return None;
                }
                let x = d.dot(&self.basis[0]);
                let y = d.dot(&self.basis[1]);
                Some([cx + self.focal * x / z, cy - self.focal * y / z, 1.0 / z])
            }
            Camera::Top { center, .. } => Some([
                cx + self.focal * (p.x - center[0]),
                cy - self.focal * (p.y - center[1]),
                p.z,
            ]),
        }
    }

    /// Whether a face at `point` with outward normal `normal` faces the camera.
    pub fn faces(&self, point: &V3, normal: &V3) -> bool {
        match self.camera {
            Camera::Perspective { eye, .. } => normal.dot(&(eye - point)) > 0.0,
            Camera::Top { .. } => normal.z > 1e-9,
        }
    }
}

/// Direction toward the light (unit): from above, front left of the side camera.
fn light() -> V3 {
    V3::new(0.35, 0.25, 1.0).normalize()
}

/// The shade level of a facet with unit normal `n`.
pub fn shade(n: &V3) -> u8 {
    let lambert = n.dot(&light()).max(0.0);
    (lambert * f64::from(SHADES - 1)).round() as u8
}

/// A frame being drawn: palette indices and a depth ("closeness") buffer.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    pub w: usize,
    pub h: usize,
    pub pixels: Vec<u8>,
    pub depth: Vec<f32>,
    /// While set, triangles cover only every other pixel (a checkerboard): a see-through
    /// surface in a palette image.
    pub dither: bool,
}

impl Canvas {
    pub fn new(w: usize, h: usize, background: u8) -> Canvas {
        Canvas {
            w,
            h,
            pixels: vec![background; w * h],
            depth: vec![f32::NEG_INFINITY; w * h],
            dither: false,
        }
    }

    /// Fill a triangle (world points), flat shaded from its outward `normal`, depth-tested,
    /// clipped to the view's viewport; skipped when it faces away (`cull`) or lies partly
    /// behind the camera.
    pub fn triangle(
        &mut self,
        view: &View,
        tri: [V3; 3],
        normal: &V3,
        material: Material,
        cull: bool,
    ) {
        let centre = (tri[0] + tri[1] + tri[2]) / 3.0;
        if cull && !view.faces(&centre, normal) {
            return;
        }
        let (Some(a), Some(b), Some(c)) = (
            view.project(&tri[0]),
            view.project(&tri[1]),
            view.project(&tri[2]),
        ) else {
            return;
        };
        let colour = material.index(shade(normal));
        self.fill(view.viewport, [a, b, c], colour);
    }

    /// Rasterise a screen-space triangle ([x, y, closeness] per corner).
    fn fill(&mut self, vp: Viewport, p: [[f64; 3]; 3], colour: u8) {
        let area =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        if area.abs() < 1e-12 {
            return;
        }
        let min_x = p.iter().map(|q| q[0]).fold(f64::INFINITY, f64::min);
        let max_x = p.iter().map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max);
        let min_y = p.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min);
        let max_y = p.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max);
        let x0 = (min_x.floor().max(vp.x as f64)) as usize;
        let y0 = (min_y.floor().max(vp.y as f64)) as usize;
        let x1 = (max_x.ceil().min((vp.x + vp.w) as f64)) as isize;
        let y1 = (max_y.ceil().min((vp.y + vp.h) as f64)) as isize;
        if x1 <= x0 as isize || y1 <= y0 as isize {
            return;
        }
        let inv = 1.0 / area;
        // Edge function of the edge from corner i to corner j at (x, y), divided by the area:
        // the barycentric weight of the third corner.
        let edge = |i: usize, j: usize| {
            let (ax, ay, bx, by) = (p[i][0], p[i][1], p[j][0], p[j][1]);
            // w(x, y) = ((bx - ax) (y - ay) - (by - ay) (x - ax)) / area
            let dx = -(by - ay) * inv;
            let dy = (bx - ax) * inv;
            let c = ((by - ay) * ax - (bx - ax) * ay) * inv;
            (dx, dy, c)
        };
        let e = [edge(1, 2), edge(2, 0), edge(0, 1)];
        let z = [p[0][2], p[1][2], p[2][2]];
        // Depth is affine in the screen: d = ddx x + Σ (w_i's y and constant terms) z_i.
        let ddx: f64 = (0..3).map(|i| e[i].0 * z[i]).sum();
        for y in y0..y1 as usize {
            let fy = y as f64 + 0.5;
            // The span of pixel centres x + 0.5 where all three weights are >= 0.
            let (mut lo, mut hi) = (x0 as f64, x1 as f64 - 1.0);
            let mut d0 = 0.0;
            for (i, &(dx, dy, c)) in e.iter().enumerate() {
                let k = dy * fy + c;
                d0 += k * z[i];
                if dx > 0.0 {
                    lo = lo.max((-k / dx - 0.5).ceil());
                } else if dx < 0.0 {
                    hi = hi.min((-k / dx - 0.5).floor());
                } else if k < 0.0 {
                    hi = lo - 1.0;
                }
            }
            if hi < lo {
                continue;
            }
            let row = y * self.w;
            for x in lo as usize..=hi as usize {
                if self.dither && (x + y) % 2 == 1 {
                    continue;
                }
                let d = (d0 + ddx * (x as f64 + 0.5)) as f32;
                let k = row + x;
                if d > self.depth[k] {
                    self.depth[k] = d;
                    self.pixels[k] = colour;
                }
            }
        }
    }

    /// A one-pixel line between two world points, drawn over everything (no depth test).
    pub fn line(&mut self, view: &View, a: &V3, b: &V3, colour: u8) {
        let (Some(p), Some(q)) = (view.project(a), view.project(b)) else {
            return;
        };
        let n = (q[0] - p[0]).abs().max((q[1] - p[1]).abs()).ceil().max(1.0) as usize;
        let vp = view.viewport;
        for s in 0..=n {
            let t = s as f64 / n as f64;
            let x = (p[0] + t * (q[0] - p[0])).floor();
            let y = (p[1] + t * (q[1] - p[1])).floor();
            if x >= vp.x as f64
                && y >= vp.y as f64
                && x < (vp.x + vp.w) as f64
                && y < (vp.y + vp.h) as f64
            {
                self.pixels[y as usize * self.w + x as usize] = colour;
            }
        }
    }

    /// Text with its top-left corner at (`x`, `y`), with a one-pixel shadow to the lower
    /// right; clipped to the canvas.
    pub fn text(&mut self, x: usize, y: usize, s: &str, colour: u8, shadow: u8) {
        for (offset, c) in [(1, shadow), (0, colour)] {
            for (i, ch) in s.chars().enumerate() {
                for gy in 0..font::GLYPH_H {
                    for gx in 0..font::GLYPH_W {
                        if !font::pixel(ch, gx, gy) {
                            continue;
                        }
                        let px = x + i * font::ADVANCE + gx + offset;
                        let py = y + gy + offset;
                        if px < self.w && py < self.h {
                            self.pixels[py * self.w + px] = c;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::palette::BACKGROUND;

    fn top() -> View {
        View::new(
            Viewport {
                x: 0,
                y: 0,
                w: 100,
                h: 100,
            },
            Camera::Top {
                center: [0.0, 0.0],
                pixels_per_m: 100.0,
            },
        )
    }

    #[test]
    fn the_nearer_triangle_wins_whatever_the_drawing_order() {
        let square = |z: f64| {
            [
                [
                    V3::new(-0.2, -0.2, z),
                    V3::new(0.2, -0.2, z),
                    V3::new(0.2, 0.2, z),
                ],
                [
                    V3::new(-0.2, -0.2, z),
                    V3::new(0.2, 0.2, z),
                    V3::new(-0.2, 0.2, z),
                ],
            ]
        };
        let up = V3::z();
        let mut first = Canvas::new(100, 100, BACKGROUND);
        let mut second = first.clone();
        for (canvas, order) in [(&mut first, [0.1, 0.0]), (&mut second, [0.0, 0.1])] {
            for z in order {
                let m = if z > 0.05 {
                    Material::Block1
                } else {
                    Material::Block2
                };
                for t in square(z) {
                    canvas.triangle(&top(), t, &up, m, true);
                }
            }
        }
        assert_eq!(first, second);
        // 0.4 m square at 100 px/m: 40 × 40 pixels around the centre, all block_1.
        let count = |c: &Canvas, m: Material| {
            c.pixels
                .iter()
                .filter(|&&p| Material::of_index(p) == Some(m))
                .count()
        };
        assert_eq!(count(&first, Material::Block1), 1600);
        assert_eq!(count(&first, Material::Block2), 0);
        assert_eq!(
            first.pixels[50 * 100 + 50],
            Material::Block1.index(shade(&up))
        );
        assert_eq!(first.pixels[5 * 100 + 5], BACKGROUND);
        // A face turned away is culled.
        let mut c = Canvas::new(100, 100, BACKGROUND);
        c.triangle(&top(), square(0.0)[0], &-up, Material::Block1, true);
        assert!(c.pixels.iter().all(|&p| p == BACKGROUND));
    }

    #[test]
    fn perspective_projects_the_target_to_the_centre_and_far_is_smaller() {
        let view = View::new(
            Viewport {
                x: 100,
                y: 0,
                w: 200,
                h: 100,
            },
            Camera::Perspective {
                eye: V3::new(1.0, 0.0, 0.5),
                target: V3::new(0.0, 0.0, 0.0),
                fov_y: 0.8,
            },
        );
        let c = view.project(&V3::zeros()).unwrap();
        assert!((c[0] - 200.0).abs() < 1e-9 && (c[1] - 50.0).abs() < 1e-9);
        let near = view.project(&V3::new(0.5, 0.1, 0.0)).unwrap();
        let far = view.project(&V3::new(-0.5, 0.1, 0.0)).unwrap();
        assert!(near[2] > far[2]);
        assert!((near[0] - 200.0).abs() > (far[0] - 200.0).abs());
        assert!(view.project(&V3::new(2.0, 0.0, 0.5)).is_none(), "behind");
    }
}
