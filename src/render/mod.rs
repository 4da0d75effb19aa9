//! Seeing the robot: episodes drawn as animations (see docs/render.md).
//!
//! The drawing is pure: [`Snapshot`]s (joint angles, block and goal poses, time, reward,
//! success) → frames of palette indices ([`frames`]: two views side by side, caption) →
//! encoded bytes ([`encode`]: GIF, PNG). No physics is needed to draw; the geometry is the
//! simulator's own (`sim::robot`, `sim::layout`). [`front`] joins it to episodes: run here
//! with a policy ([`crate::run::rollout`]) or read from a `kcacc sim --trace` file
//! ([`crate::run::trace`]); [`report`] adds one episode per stage to `kcacc report`.
//!
//! - [`palette`]: the fixed palette (materials × shades); [`font`]: a 5 × 7 bitmap font.
//! - [`raster`]: flat-shaded triangles with a depth buffer, lines, text; the cameras.
//! - [`scene`]: what is drawn, from the simulator's constants.

pub mod encode;
pub mod font;
pub mod frames;
pub mod front;
pub mod palette;
pub mod raster;
pub mod report;
pub mod scene;

pub use frames::{default_stride, RenderOptions, Renderer};
pub use front::{render_episode, render_trace, write_records, Outputs, RenderError, Rendered};
pub use scene::Snapshot;
