//! The one adapter between the checker's public output and the language server: running
//! the checker and the schedule on a buffer (`plan::check_and_schedule_source`, what
//! `kcacc check` runs), and turning the checked compilation (tasks, presence vectors,
//! similarity, params sets, the plans of the file's curricula) into plain facts the hover
//! shows. Nothing else in `lsp` reads the checker's or the planner's models, so a change
//! there is answered here.

use crate::analysis::Metric;
use crate::check::names::NameIndex;
use crate::check::Diagnostic;
use crate::plan::explain::origin_text;
use crate::plan::{check_and_schedule_source, Compilation, Plan};
use std::collections::HashMap;
use std::path::Path;

/// A buffer the checker passed: its compilation (some of its curricula may still fail to
/// schedule; those failures are among the diagnostics, and the hover says why).
#[derive(Debug)]
pub struct Checked {
    compilation: Compilation,
}

/// Check and schedule a buffer (its imports are the open buffers, then the disk): every
/// diagnostic of every file, the schedule's included, the compilation when the checker
/// found no errors, and the checker's name index.
pub fn check(
    path: &Path,
    text: &str,
    buffers: crate::check::Overlay<'_>,
) -> (Vec<Diagnostic>, Option<Checked>, NameIndex) {
    let s = check_and_schedule_source(path, text, buffers);
    (
        s.diagnostics,
        s.compilation.map(|compilation| Checked { compilation }),
        s.names,
    )
}

/// What a task is, as computed.
#[derive(Debug, Clone, Default)]
pub struct TaskFacts {
    /// 0/1 per basis component.
    pub presence: Vec<u8>,
    /// Cosine similarity to every other task, in declaration order.
    pub similarity: Vec<(String, f64)>,
}

/// One stage of a curriculum's plan, as `kcacc explain` tells it.
#[derive(Debug, Clone, Default)]
pub struct StageFacts {
    pub of: usize,
    pub length: String,
    pub params: String,
    /// One line per decided value: where it came from.
    pub why: Vec<String>,
}

/// Everything the hover shows beyond the source text.
#[derive(Debug, Clone, Default)]
pub struct Facts {
    pub basis: Vec<String>,
    pub tasks: HashMap<String, TaskFacts>,
    /// Resolved values per params set: (key, value, filled from the built-in default).
    pub params: HashMap<String, Vec<(String, String, bool)>>,
    /// By (curriculum, stage index).
    pub stages: HashMap<(String, usize), StageFacts>,
    /// A curriculum whose plan cannot be built, with why.
    pub unplanned: HashMap<String, String>,
}

impl Checked {
    pub fn facts(&self) -> Facts {
        let c = &self.compilation;
        let mut facts = Facts::default();
        let tv = c.vectors();
        let matrix = tv.matrix(Metric::Cosine);
        facts.basis = tv.basis.clone();
        for (i, name) in tv.tasks.iter().enumerate() {
            let similarity = tv
                .tasks
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(j, other)| (other.clone(), matrix[i][j]))
                .collect();
            facts.tasks.insert(
                name.clone(),
                TaskFacts {
                    presence: tv.presence[i].clone(),
                    similarity,
                },
            );
        }
        for spec in &c.program.params {
            let (resolved, filled) = spec.resolve();
            let filled_keys: Vec<&str> = filled.iter().map(String::as_str).collect();
            facts
                .params
                .insert(spec.name.clone(), params_rows(&resolved, &filled_keys));
        }
        for name in c.curriculum_names() {
            match c.plan(Some(&name)) {
                Ok(p) => stage_facts(&p, &name, &c.files, &mut facts.stages),
                Err(e) => {
                    facts.unplanned.insert(name, e.to_string());
                }
            }
        }
        facts
    }
}

/// A resolved params set as (key, value as the language writes it, filled from the
/// built-in default), in the key table's order; the levers a set leaves off are not listed.
fn params_rows(p: &crate::vocab::Params, filled: &[&str]) -> Vec<(String, String, bool)> {
    use crate::vocab::keys::{value_text, PARAMS};
    PARAMS
        .iter()
        .filter_map(|spec| {
            let shown = value_text(p, spec.which)?;
            Some((spec.key.to_string(), shown, filled.contains(&spec.key)))
        })
        .collect()
}

fn stage_facts(
    p: &Plan,
    curriculum: &str,
    files: &[String],
    out: &mut HashMap<(String, usize), StageFacts>,
) {
    for (k, s) in p.stages.iter().enumerate() {
        // The words `kcacc explain` uses, so that the editor and the terminal agree.
        let root = files.first().map_or(p.source.file.as_str(), String::as_str);
        let length = s.transition.describe();
        let why = (s.provenance.iter())
            .map(|pv| {
                let filled = if pv.filled_from_default.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; from the built-in default: {}",
                        pv.filled_from_default.join(", ")
                    )
                };
                format!("{}: {}{filled}", pv.field, origin_text(s, pv, root))
            })
            .collect();
        out.insert(
            (curriculum.to_string(), k),
            StageFacts {
                of: p.stages.len(),
                length,
                params: s.params.name.clone(),
                why,
            },
        );
    }
}
