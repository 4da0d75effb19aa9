//! The paper's M: a curriculum's stages to lengths, learning parameters and transfer, each
//! with the reason it is what it is.
//!
//! For every consecutive pair (task_i, task_{i+1}) the rule arm holding
//! sim(task_i, task_{i+1}) is fired once. Stage i's length is its own `for`/`until` when
//! written, else that arm's `after N episodes`; stage i+1's params are its own `with P` when
//! written, else that arm's `next P`. The first stage uses `with P`, else the curriculum's
//! `default`, else the built-in default. The last stage has no successor, so its length
//! must be written.

use super::model::{CurriculumSpec, LengthSpec, ParamsSpec, RuleSet};
use super::similarity::{Metric, TaskVectors};
use crate::plan::ir::{Origin, Provenance, Stage, Transition};
use std::fmt;

/// A curriculum M cannot schedule, at the source line to blame.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleError {
    pub line: u32,
    pub message: String,
    pub help: Option<String>,
}

impl fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)?;
        if let Some(h) = &self.help {
            write!(f, " (help: {h})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScheduleError {}

/// What M reads besides the curriculum.
pub struct ScheduleContext<'a> {
    pub rules: &'a [RuleSet],
    pub params: &'a [ParamsSpec],
    pub vectors: &'a TaskVectors,
    /// Control steps per episode of a task (None: unknown task).
    pub episode_steps: &'a dyn Fn(&str) -> Option<u32>,
}

/// The rule arm fired for one consecutive pair.
#[derive(Debug, Clone, PartialEq)]
struct Fired {
    rules: String,
    arm: usize,
    from: String,
    to: String,
    similarity: f64,
}

impl<'a> ScheduleContext<'a> {
    fn rule_set(&self, name: &str) -> Option<&'a RuleSet> {
        self.rules.iter().find(|r| r.name == name)
    }

    fn params_set(&self, name: &str) -> Option<&'a ParamsSpec> {
        self.params.iter().find(|p| p.name == name)
    }
}

/// The similarity measure a curriculum's transitions use: its rules' metric, else cosine.
pub fn curriculum_metric(cur: &CurriculumSpec, rules: &[RuleSet]) -> Metric {
    cur.rules
        .as_ref()
        .and_then(|r| rules.iter().find(|s| s.name == r.name))
        .map(|r| r.metric)
        .unwrap_or_default()
}

/// Run M over a curriculum: every stage resolved, or every problem found.
pub fn schedule(cur: &CurriculumSpec, cx: &ScheduleContext<'_>) -> Result<Vec<Stage>, Vec<ScheduleError>> {
    let mut errors = Vec::new();
    let rules = match &cur.rules {
        None => None,
        Some(r) => match cx.rule_set(&r.name) {
            Some(set) => Some(set),
            None => {
                errors.push(ScheduleError {
                    line: r.line,
                    message: format!("curriculum `{}` names rules `{}`, which are not declared", cur.name, r.name),
                    help: None,
                });
                None
            }
        },
    };
    if cur.stages.is_empty() {
        errors.push(ScheduleError {
            line: cur.line,
            message: format!("curriculum `{}` has no stages", cur.name),
            help: Some("add at least one `stage TASK for N episodes`".into()),
        });
        return Err(errors);
    }
    let mut indices = Vec::with_capacity(cur.stages.len());
    for st in &cur.stages {
        match cx.vectors.index(&st.task) {
            Some(i) => indices.push(i),
            None => {
                errors.push(ScheduleError {
                    line: st.line,
                    message: format!("stage names task `{}`, which is not declared", st.task),
                    help: None,
                });
            }
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }

    // One fired arm per consecutive pair (None without rules or when no arm holds).
    let metric = rules.map(|r| r.metric).unwrap_or_default();
    let mut fired: Vec<Option<Fired>> = Vec::with_capacity(cur.stages.len().saturating_sub(1));
    for (i, pair) in cur.stages.windows(2).enumerate() {
        let Some(set) = rules else {
            fired.push(None);
            continue;
        };
        let s = cx.vectors.sim(metric, indices[i], indices[i + 1]);
        match set.arm_for(s) {
            Some(arm) => fired.push(Some(Fired {
                rules: set.name.clone(),
                arm,
                from: pair[0].task.clone(),
                to: pair[1].task.clone(),
                similarity: s,
            })),
            None => {
                // Only a hand-built rule set can get here: the checker rejects gaps.
                let needed = pair[0].length.is_none() || pair[1].params.is_none();
                if needed {
                    errors.push(ScheduleError {
                        line: pair[1].line,
                        message: format!(
                            "no arm of rules `{}` holds similarity {:.3} of `{}` → `{}`",
                            set.name, s, pair[0].task, pair[1].task
                        ),
                        help: Some("make the rules cover 0..=1 without gaps".into()),
                    });
                }
                fired.push(None);
            }
        }
    }

    let default_params = match &cur.default {
        None => Ok((crate::analysis::model::builtin_default(), Vec::new(), Origin::Default { line: None })),
        Some(d) => match cx.params_set(&d.name) {
            Some(p) => {
                let (params, filled) = p.resolve();
                Ok((params, filled, Origin::Default { line: Some(d.line) }))
            }
            None => Err(ScheduleError {
                line: d.line,
                message: format!("`default {}`: no params set `{}` is declared", d.name, d.name),
                help: None,
            }),
        },
    };

    let last = cur.stages.len() - 1;
    let mut stages = Vec::with_capacity(cur.stages.len());
    for (i, st) in cur.stages.iter().enumerate() {
        let arm_out = if i < last { fired[i].as_ref() } else { None };
        let arm_in = if i > 0 { fired[i - 1].as_ref() } else { None };

        // Length.
        let length = match (&st.length, arm_out) {
            (Some(spec), _) => Some((transition_of(spec), Origin::Explicit { line: spec.line() })),
            (None, Some(f)) => {
                let set = rules.expect("an arm fired, so the rules exist");
                let arm = &set.arms[f.arm];
                match arm.after_episodes {
                    Some(n) => Some((Transition::Episodes { episodes: n }, derived(set, f))),
                    None => {
                        errors.push(ScheduleError {
                            line: st.line,
                            message: format!(
                                "stage `{}` has no length and the arm that fires for it (line {}: `{}`) gives none",
                                st.task, arm.line, arm.text
                            ),
                            help: Some("write `for N episodes` on the stage or `after N episodes` in the arm".into()),
                        });
                        None
                    }
                }
            }
            (None, None) => {
                let (message, help) = if i == last {
                    (
                        format!("the last stage (`{}`) has no length: no later stage to derive one from", st.task),
                        "write `for N episodes` or `until success >= X over K episodes, at most N episodes`",
                    )
                } else if rules.is_none() && cur.rules.is_none() {
                    (
                        format!("stage `{}` has no length and curriculum `{}` names no rules", st.task, cur.name),
                        "write `for N episodes` on the stage, or `rules R` in the curriculum",
                    )
                } else {
                    // Unknown rules or no arm held: already reported above.
                    continue;
                };
                errors.push(ScheduleError { line: st.line, message, help: Some(help.into()) });
                None
            }
        };

        // Params.
        let params = if let Some(w) = &st.params {
            match cx.params_set(&w.name) {
                Some(p) => {
                    let (params, filled) = p.resolve();
                    Some((params, filled, Origin::Explicit { line: w.line }))
                }
                None => {
                    errors.push(ScheduleError {
                        line: w.line,
                        message: format!("`with {}`: no params set `{}` is declared", w.name, w.name),
                        help: None,
                    });
                    None
                }
            }
        } else if let (Some(f), Some(set)) = (arm_in, rules) {
            match &set.arms[f.arm].next {
                Some(next) => match cx.params_set(next) {
                    Some(p) => {
                        let (params, filled) = p.resolve();
                        Some((params, filled, derived(set, f)))
                    }
                    None => {
                        errors.push(ScheduleError {
                            line: set.arms[f.arm].line,
                            message: format!("rule arm names params `{next}`, which are not declared"),
                            help: None,
                        });
                        None
                    }
                },
                // An arm without `next` leaves the stage on the default parameters.
                None => default_params.clone().ok(),
            }
        } else {
            match &default_params {
                Ok(d) => Some(d.clone()),
                Err(e) => {
                    if !errors.contains(e) {
                        errors.push(e.clone());
                    }
                    None
                }
            }
        };

        let transfer = st.transfer.or(cur.transfer).unwrap_or_default();
        if let (Some((transition, length_origin)), Some((params, filled, params_origin))) = (length, params) {
            let max_episodes = match &transition {
                Transition::Episodes { episodes } => *episodes,
                Transition::Metric { at_most, .. } => *at_most,
            };
            let Some(steps) = (cx.episode_steps)(&st.task) else {
                errors.push(ScheduleError {
                    line: st.line,
                    message: format!("task `{}` has no episode length", st.task),
                    help: None,
                });
                continue;
            };
            stages.push(Stage {
                task: st.task.clone(),
                transition,
                max_episodes,
                max_steps: u64::from(max_episodes) * u64::from(steps),
                params,
                transfer,
                provenance: vec![
                    Provenance { field: "length".into(), origin: length_origin, filled_from_default: Vec::new() },
                    Provenance { field: "params".into(), origin: params_origin, filled_from_default: filled },
                ],
            });
        }
    }
    if errors.is_empty() {
        Ok(stages)
    } else {
        Err(errors)
    }
}

fn derived(set: &RuleSet, f: &Fired) -> Origin {
    let arm = &set.arms[f.arm];
    Origin::Derived {
        rules: set.name.clone(),
        arm: arm.text.clone(),
        line: arm.line,
        from: f.from.clone(),
        to: f.to.clone(),
        similarity: f.similarity,
    }
}

fn transition_of(spec: &LengthSpec) -> Transition {
    match spec {
        LengthSpec::Episodes { episodes, .. } => Transition::Episodes { episodes: *episodes },
        LengthSpec::Until { metric, cmp, threshold, window, at_most, .. } => Transition::Metric {
            metric: *metric,
            cmp: *cmp,
            threshold: threshold.clone(),
            window: *window,
            at_most: *at_most,
        },
    }
}
