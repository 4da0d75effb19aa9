//! Compiling one grid point: the base curriculum with the point's values written in, then
//! the ordinary plan building (M included) and the plan's own consistency checks.
//!
//! The values replace what the curriculum wrote, exactly as if the sweep's author had
//! written them there: a length axis is the stage's `for N episodes`, a params axis its
//! `with P`, a rules axis the curriculum's `rules R`. Provenance points at the sweep's line.

use super::expand::PlanCompiler;
use super::spec::{AxisValue, GridPoint};
use crate::check::model::{Curriculum, Length, Loc, Named, Sweep, SweepAxisKind};
use crate::plan::{validate, BuildError, Compilation, Plan};

/// Builds job plans from a checked compilation.
pub struct FromCompilation<'a> {
    pub compilation: &'a Compilation,
}

impl FromCompilation<'_> {
    fn place(&self, at: Loc) -> String {
        let file = self
            .compilation
            .files
            .get(at.file)
            .unwrap_or(&self.compilation.file);
        format!("{file}:{}", at.line)
    }

    fn build_errors(&self, e: BuildError) -> Vec<String> {
        match e {
            BuildError::Schedule { errors, .. } => errors
                .into_iter()
                .map(|e| match e.help {
                    Some(h) => format!("{}: {} (help: {h})", self.place(e.loc), e.message),
                    None => format!("{}: {}", self.place(e.loc), e.message),
                })
                .collect(),
            BuildError::Episode { task, loc, message } => {
                vec![format!("{}: task `{task}`: {message}", self.place(loc))]
            }
            other => vec![other.to_string()],
        }
    }
}

/// Write a point's values into a copy of the base curriculum.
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

impl PlanCompiler for FromCompilation<'_> {
    fn compile(&self, spec: &Sweep, point: &GridPoint) -> Result<Plan, Vec<String>> {
        let mut comp = self.compilation.clone();
        let Some(cur) = comp
            .program
            .curricula
            .iter_mut()
            .find(|c| c.name == spec.curriculum)
        else {
            return Err(vec![format!("no curriculum `{}`", spec.curriculum)]);
        };
        apply(spec, point, cur)?;
        let plan = comp
            .plan(Some(&spec.curriculum))
            .map_err(|e| self.build_errors(e))?;
        let issues = validate(&plan);
        if !issues.is_empty() {
            return Err(issues
                .into_iter()
                .map(|i| {
                    let path = i.path.to_string();
                    match stage_of_path(&path).and_then(|k| plan.stages.get(k).map(|st| (k, st))) {
                        Some((k, st)) => format!(
                            "stage {} (`{}`): {} (plan: {path})",
                            k + 1,
                            st.task,
                            i.message
                        ),
                        None => format!("{} (plan: {path})", i.message),
                    }
                })
                .collect());
        }
        Ok(plan)
    }
}

/// `stages[2].max_episodes` → 2.
fn stage_of_path(path: &str) -> Option<usize> {
    let rest = path.strip_prefix("stages[")?;
    rest[..rest.find(']')?].parse().ok()
}
