//! A sweep's grid: the checked `sweep` block (`check::model::Sweep`: the base curriculum and
//! the axes to vary, names resolved, stages located), the points of its cartesian product,
//! and each point as a curriculum ([`apply`]). Here, below `sweep`, so that the front door
//! that checks and schedules a file (`check_and_schedule`) schedules every grid point too;
//! `sweep` re-exports it (`sweep::spec`) and builds its jobs from it.

use crate::check::model::{Curriculum, Length, Named, Sweep, SweepAxis, SweepAxisKind};
use std::fmt;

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

impl SweepAxis {
    /// How the axis is named in job listings: `grasp.episodes`, `stack.params`, `rules`.
    pub fn key(&self) -> String {
        match &self.kind {
            SweepAxisKind::StageEpisodes { task, .. } => format!("{task}.episodes"),
            SweepAxisKind::StageParams { task, .. } => format!("{task}.params"),
            SweepAxisKind::Rules { .. } => "rules".to_string(),
        }
    }

    pub fn values(&self) -> Vec<AxisValue> {
        match &self.kind {
            SweepAxisKind::StageEpisodes { values, .. } => {
                values.iter().copied().map(AxisValue::Episodes).collect()
            }
            SweepAxisKind::StageParams { values, .. } => {
                values.iter().cloned().map(AxisValue::Params).collect()
            }
            SweepAxisKind::Rules { values } => {
                values.iter().cloned().map(AxisValue::Rules).collect()
            }
        }
    }

    pub fn len(&self) -> usize {
        match &self.kind {
            SweepAxisKind::StageEpisodes { values, .. } => values.len(),
            SweepAxisKind::StageParams { values, .. } | SweepAxisKind::Rules { values } => {
                values.len()
            }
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

impl Sweep {
    /// Grid points in order; an axis without values makes the grid empty.
    pub fn points(&self) -> Vec<GridPoint> {
        let axes: Vec<Vec<AxisValue>> = self.axes.iter().map(SweepAxis::values).collect();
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

/// Write a point's values into a copy of the base curriculum, exactly as if the sweep's
/// author had written them there: a length axis is the stage's `for N episodes` (replacing
/// a `for` or `until`), a params axis its `with P`, a rules axis the curriculum's `rules R`;
/// each value's location is the axis line, so provenance (and a diagnostic) points there.
pub fn apply(spec: &Sweep, point: &GridPoint, cur: &mut Curriculum) -> Result<(), Vec<String>> {
    let mut errors = Vec::new();
    for (axis, value) in spec.axes.iter().zip(&point.values) {
        let stage_of = |idx: usize, task: &str, errors: &mut Vec<String>| -> Option<usize> {
            match cur.stages.get(idx) {
                Some(st) if st.task == task => Some(idx),
                _ => {
                    errors.push(format!(
                        "the sweep names stage {} (`{task}`), but curriculum `{}` has no such stage",
                        idx + 1,
                        cur.name
                    ));
                    None
                }
            }
        };
        match (&axis.kind, value) {
            (SweepAxisKind::StageEpisodes { stage, task, .. }, AxisValue::Episodes(n)) => {
                if let Some(i) = stage_of(*stage, task, &mut errors) {
                    cur.stages[i].length = Some(Length::Episodes {
                        episodes: *n,
                        loc: axis.loc,
                    });
                }
            }
            (SweepAxisKind::StageParams { stage, task, .. }, AxisValue::Params(p)) => {
                if let Some(i) = stage_of(*stage, task, &mut errors) {
                    cur.stages[i].with = Some(Named {
                        name: p.clone(),
                        loc: axis.loc,
                    });
                }
            }
            (SweepAxisKind::Rules { .. }, AxisValue::Rules(r)) => {
                cur.rules = Some(Named {
                    name: r.clone(),
                    loc: axis.loc,
                });
            }
            (kind, value) => errors.push(format!("axis {kind:?} cannot take the value {value}")),
        }
    }
    if let Some(seeds) = &spec.seeds {
        cur.seeds = seeds.clone();
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::check::model::Loc;

    fn spec(axes: Vec<SweepAxisKind>) -> Sweep {
        Sweep {
            name: "s".into(),
            doc: None,
            loc: Loc::line(1),
            curriculum: "c".into(),
            axes: axes
                .into_iter()
                .map(|kind| SweepAxis {
                    loc: Loc::line(2),
                    kind,
                })
                .collect(),
            seeds: None,
        }
    }

    #[test]
    fn the_grid_is_the_product_with_the_first_axis_slowest() {
        let s = spec(vec![
            SweepAxisKind::StageEpisodes {
                stage: 0,
                task: "grasp".into(),
                values: vec![60, 300],
            },
            SweepAxisKind::StageParams {
                stage: 1,
                task: "stack".into(),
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
        let s = spec(vec![SweepAxisKind::Rules { values: vec![] }]);
        assert!(s.points().is_empty());
    }
}
