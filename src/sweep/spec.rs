//! A sweep as plain data: the base curriculum and the axes to vary, as the checker resolved
//! them (names known, stages located), with the source positions that provenance points at.
//!
//! Tests and other callers build these by hand; `check` fills them from a `sweep` block.

use crate::analysis::At;
use std::fmt;

/// `sweep NAME { curriculum C  stage T for [..] episodes  stage T with [..]  rules [..]  seeds .. }`
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    pub name: String,
    pub doc: Option<String>,
    pub at: At,
    /// The base curriculum every job starts from.
    pub curriculum: String,
    /// In the order written; the grid is their cartesian product, the first axis slowest.
    pub axes: Vec<Axis>,
    /// The seeds every grid point runs; `None`: the base curriculum's.
    pub seeds: Option<Vec<u64>>,
}

/// One axis: the thing varied and its values, in the order written.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Where the axis is written; overridden values point their provenance here.
    pub at: At,
    pub kind: AxisKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum AxisKind {
    /// `stage T for [a, b, ..] episodes`: the stage's length (replaces its `for`/`until`).
    StageEpisodes { stage: StageRef, values: Vec<u32> },
    /// `stage T with [P, Q, ..]`: the stage's params set (replaces its `with` or the
    /// rule-derived `next`).
    StageParams {
        stage: StageRef,
        values: Vec<String>,
    },
    /// `rules [R, S, ..]`: the curriculum's rules (M), so derived values change with them.
    Rules { values: Vec<String> },
}

/// A stage of the base curriculum: its position (0-based) and its task, for people.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StageRef {
    pub index: usize,
    pub task: String,
}

/// One value of one axis.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AxisValue {
    Episodes(u32),
    Params(String),
    Rules(String),
}

impl fmt::Display for AxisValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AxisValue::Episodes(n) => write!(f, "{n}"),
            AxisValue::Params(p) | AxisValue::Rules(p) => f.write_str(p),
        }
    }
}

impl Axis {
    /// How the axis is named in job listings: `grasp.episodes`, `stack.params`, `rules`.
    pub fn key(&self) -> String {
        match &self.kind {
            AxisKind::StageEpisodes { stage, .. } => format!("{}.episodes", stage.task),
            AxisKind::StageParams { stage, .. } => format!("{}.params", stage.task),
            AxisKind::Rules { .. } => "rules".to_string(),
        }
    }

    pub fn values(&self) -> Vec<AxisValue> {
        match &self.kind {
            AxisKind::StageEpisodes { values, .. } => {
                values.iter().copied().map(AxisValue::Episodes).collect()
            }
            AxisKind::StageParams { values, .. } => {
                values.iter().cloned().map(AxisValue::Params).collect()
            }
            AxisKind::Rules { values } => values.iter().cloned().map(AxisValue::Rules).collect(),
        }
    }

    pub fn len(&self) -> usize {
        match &self.kind {
            AxisKind::StageEpisodes { values, .. } => values.len(),
            AxisKind::StageParams { values, .. } | AxisKind::Rules { values } => values.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One point of the grid: one value per axis, in axis order.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPoint {
    /// Position in the grid (row-major, the first axis slowest).
    pub index: usize,
    pub values: Vec<AxisValue>,
}

impl SweepSpec {
    /// Grid points in order; an axis without values makes the grid empty.
    pub fn points(&self) -> Vec<GridPoint> {
        let axes: Vec<Vec<AxisValue>> = self.axes.iter().map(Axis::values).collect();
        if axes.iter().any(Vec::is_empty) {
            return Vec::new();
        }
        let total: usize = axes.iter().map(Vec::len).product();
        (0..total)
            .map(|index| {
                // Mixed-radix digits of `index`, the last axis fastest.
                let mut rest = index;
                let mut values = vec![AxisValue::Episodes(0); axes.len()];
                for (slot, axis) in values.iter_mut().zip(&axes).rev() {
                    *slot = axis[rest % axis.len()].clone();
                    rest /= axis.len();
                }
                GridPoint { index, values }
            })
            .collect()
    }

    /// `key=value` for each axis of a point, in axis order.
    pub fn settings(&self, point: &GridPoint) -> Vec<Setting> {
        self.axes
            .iter()
            .zip(&point.values)
            .map(|(axis, value)| Setting {
                key: axis.key(),
                value: value.to_string(),
            })
            .collect()
    }
}

/// An axis value as shown to people and written to the manifest.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Setting {
    pub key: String,
    pub value: String,
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.key, self.value)
    }
}

/// `a=1 b=x` for a list of settings.
pub fn settings_text(settings: &[Setting]) -> String {
    settings
        .iter()
        .map(Setting::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage(index: usize, task: &str) -> StageRef {
        StageRef {
            index,
            task: task.into(),
        }
    }

    fn spec(axes: Vec<AxisKind>) -> SweepSpec {
        SweepSpec {
            name: "s".into(),
            doc: None,
            at: At::line(1),
            curriculum: "c".into(),
            axes: axes
                .into_iter()
                .map(|kind| Axis {
                    at: At::line(2),
                    kind,
                })
                .collect(),
            seeds: None,
        }
    }

    #[test]
    fn the_grid_is_the_product_with_the_first_axis_slowest() {
        let s = spec(vec![
            AxisKind::StageEpisodes {
                stage: stage(0, "grasp"),
                values: vec![60, 300],
            },
            AxisKind::StageParams {
                stage: stage(1, "stack"),
                values: vec!["a".into(), "b".into(), "c".into()],
            },
        ]);
        let pts = s.points();
        assert_eq!(pts.len(), 6);
        let shown: Vec<String> = pts.iter().map(|p| settings_text(&s.settings(p))).collect();
        assert_eq!(
            shown,
            [
                "grasp.episodes=60 stack.params=a",
                "grasp.episodes=60 stack.params=b",
                "grasp.episodes=60 stack.params=c",
                "grasp.episodes=300 stack.params=a",
                "grasp.episodes=300 stack.params=b",
                "grasp.episodes=300 stack.params=c",
            ]
        );
        assert_eq!(
            pts.iter().map(|p| p.index).collect::<Vec<_>>(),
            [0, 1, 2, 3, 4, 5]
        );
    }

    #[test]
    fn no_axes_is_one_point_and_an_empty_axis_is_none() {
        assert_eq!(spec(vec![]).points().len(), 1);
        let s = spec(vec![AxisKind::Rules { values: vec![] }]);
        assert!(s.points().is_empty());
    }
}
