//! A sweep's grid: its axis values and points, and their `key=value` settings. They live in
//! `plan::grid`, below this module, so that checking a file schedules every grid point
//! (`plan::check_and_schedule`); this module keeps their names for the sweep's users.

pub use crate::plan::grid::{settings_text, AxisValue, GridPoint, Setting};
