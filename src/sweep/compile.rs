//! Compiling one grid point: the base curriculum with the point's values written in, then
//! the ordinary plan building (M included) and the plan's own consistency checks.
//!
//! The values replace what the curriculum wrote, exactly as if the sweep's author had
//! written them there: a length axis is the stage's `for N episodes`, a params axis its
//! `with P`, a rules axis the curriculum's `rules R`. Provenance points at the sweep's line.

use super::expand::PlanCompiler;
use super::spec::GridPoint;
use crate::check::model::{Loc, Sweep};
pub use crate::plan::grid::apply;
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
