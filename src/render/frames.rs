//! Snapshots to frames: the two views side by side (a perspective view from between two
//! fingers and a top view), the caption in the corner, and the choice of which control steps
//! become frames and for how long each is shown.

use super::encode::{EncodeError, Frame, GifWriter};
use super::palette::{BACKGROUND, TEXT, TEXT_SHADOW};
use super::raster::{Camera, Canvas, View, Viewport, V3};
use super::scene::{about_z, draw_goals, draw_moving, draw_static, Snapshot};

/// Frame size and frame rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderOptions {
    /// Size of each of the two views (the frame is twice as wide).
    pub view_w: usize,
    pub view_h: usize,
    /// Draw every `stride`-th control step; None: [`default_stride`].
    pub stride: Option<u32>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view_w: 320,
            view_h: 240,
            stride: None,
        }
    }
}

/// Seconds between frames the default stride aims at (about 17 frames per second).
pub const FRAME_INTERVAL_S: f64 = 0.06;
/// How long the last frame is held before the animation starts over (hundredths of a s).
pub const LAST_FRAME_HOLD_CS: u16 = 150;

/// The control steps per frame for a control period of `control_dt` seconds: the nearest
/// to [`FRAME_INTERVAL_S`] (5 at the benchmark's 0.012 s: 60 ms per frame, exactly 6 cs).
pub fn default_stride(control_dt: f64) -> u32 {
    if !(control_dt.is_finite() && control_dt > 0.0) {
        return 1;
    }
    ((FRAME_INTERVAL_S / control_dt).round() as u32).max(1)
}

/// Which snapshots become frames: the first, every one whose step is a multiple of
/// `stride`, and the last.
pub fn frame_indices(snapshots: &[Snapshot], stride: u32) -> Vec<usize> {
    let stride = stride.max(1);
    let n = snapshots.len();
    (0..n)
        .filter(|&i| i == 0 || i + 1 == n || snapshots[i].step % stride == 0)
        .collect()
}

/// How long each chosen frame is shown (hundredths of a second): until the next frame's
/// episode time, rounded so that the delays add up to the episode's time; the last is held
/// for [`LAST_FRAME_HOLD_CS`].
pub fn frame_delays(snapshots: &[Snapshot], indices: &[usize]) -> Vec<u16> {
    let cs = |i: usize| (snapshots[i].time * 100.0).round();
    indices
        .iter()
        .enumerate()
        .map(|(k, &i)| match indices.get(k + 1) {
            Some(&next) => (cs(next) - cs(i)).clamp(1.0, f64::from(u16::MAX)) as u16,
            None => LAST_FRAME_HOLD_CS,
        })
        .collect()
}

/// Draws snapshots: the static scene is drawn once per view and copied into every frame.
pub struct Renderer {
    views: [View; 2],
    background: Canvas,
    title: String,
}

/// The side camera: between the fingers at azimuths 90° and −30°, 32° above the floor, 0.7 m from a point 7 cm above the centre.
fn side_camera() -> Camera {
    let target = V3::new(0.0, 0.0, 0.07);
    let azimuth = 30f64.to_radians();
    let elevation = 32f64.to_radians();
    let distance = 0.7;
    let dir = about_z(azimuth) * V3::new(elevation.cos(), 0.0, elevation.sin());
    Camera::Perspective {
        eye: target + dir * distance,
        target,
        fov_y: 40f64.to_radians(),
    }
}

impl Renderer {
    /// A renderer for frames of two `view_w × view_h` views; `title` (the task) is written
    /// in the top view's corner.
    pub fn new(opts: &RenderOptions, title: &str) -> Renderer {
        let (w, h) = (opts.view_w, opts.view_h);
        let side = View::new(Viewport { x: 0, y: 0, w, h }, side_camera());
        let top = View::new(
            Viewport { x: w, y: 0, w, h },
            Camera::Top {
                center: [0.0, 0.0],
                // The outer floor ring (0.6 m across) and a margin fit the view's height.
                pixels_per_m: h as f64 / 0.64,
            },
        );
        let mut background = Canvas::new(2 * w, h, BACKGROUND);
        for v in [&side, &top] {
            draw_static(&mut background, v);
        }
        Renderer {
            views: [side, top],
            background,
            title: title.to_string(),
        }
    }

    /// The side view and the top view.
    pub fn views(&self) -> &[View; 2] {
        &self.views
    }

    /// Frame width and height.
    pub fn size(&self) -> (usize, usize) {
        (self.background.w, self.background.h)
    }

    /// One frame of `s`, its caption `of` steps.
    pub fn frame(&self, s: &Snapshot, of: u32) -> Frame {
        let mut c = self.background.clone();
        for v in &self.views {
            draw_moving(&mut c, v, s);
        }
        for v in &self.views {
            draw_goals(&mut c, v, s);
        }
        let lines = [
            format!("t {:.2} s  step {}/{of}", s.time, s.step),
            format!("reward {:+.4}", s.reward),
            format!("success {:.3}", s.success),
        ];
        for (k, line) in lines.iter().enumerate() {
            c.text(4, 4 + 10 * k, line, TEXT, TEXT_SHADOW);
        }
        c.text(
            self.views[1].viewport.x + 4,
            4,
            &self.title,
            TEXT,
            TEXT_SHADOW,
        );
        Frame {
            w: c.w,
            h: c.h,
            pixels: c.pixels,
        }
    }
}

/// The frames an episode's snapshots give (with their delays), in order.
pub fn frames<'a>(
    snapshots: &'a [Snapshot],
    opts: &RenderOptions,
    control_dt: f64,
    title: &str,
) -> impl Iterator<Item = (Frame, u16)> + 'a {
    let stride = opts.stride.unwrap_or_else(|| default_stride(control_dt));
    let indices = frame_indices(snapshots, stride);
    let delays = frame_delays(snapshots, &indices);
    let renderer = Renderer::new(opts, title);
    let of = snapshots.last().map_or(0, |s| s.step);
    indices
        .into_iter()
        .zip(delays)
        .map(move |(i, d)| (renderer.frame(&snapshots[i], of), d))
}

/// The animated GIF of an episode's snapshots.
pub fn gif(
    snapshots: &[Snapshot],
    opts: &RenderOptions,
    control_dt: f64,
    title: &str,
) -> Result<Vec<u8>, EncodeError> {
    let mut writer = GifWriter::new(2 * opts.view_w, opts.view_h)?;
    for (frame, delay) in frames(snapshots, opts, control_dt, title) {
        writer.push(&frame, delay)?;
    }
    writer.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::layout::Layout;

    fn snapshots(n: u32, dt: f64) -> Vec<Snapshot> {
        let l = Layout::default();
        (1..=n)
            .map(|step| Snapshot {
                step,
                time: f64::from(step) * dt,
                joint_positions: std::array::from_fn(|k| crate::sim::robot::REST_POSE[k % 3]),
                blocks: l.blocks,
                goals: l.goals,
                reward: 0.0,
                success: 0.0,
            })
            .collect()
    }

    #[test]
    fn frames_are_chosen_by_stride_and_last_and_delays_add_up() {
        assert_eq!(default_stride(0.012), 5);
        assert_eq!(default_stride(0.004), 15);
        assert_eq!(default_stride(0.5), 1);
        let s = snapshots(12, 0.012);
        let idx = frame_indices(&s, 5);
        assert_eq!(idx, vec![0, 4, 9, 11]);
        let delays = frame_delays(&s, &idx);
        // Steps 1, 5, 10, 12 at 1.2, 6, 12, 14.4 cs.
        assert_eq!(delays, vec![5, 6, 2, LAST_FRAME_HOLD_CS]);
        assert_eq!(frame_indices(&s[..1], 5), vec![0]);
    }
}
