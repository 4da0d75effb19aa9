//! The paper's M: a curriculum's stages to lengths, learning parameters and transfer, each
//! with the reason it is what it is.
//!
//! For every consecutive pair (task_i, task_{i+1}) the rule arm holding
//! sim(task_i, task_{i+1}) is fired once. Stage i's length is its own `for`/`until` when
//! written, else that arm's `after N episodes`; stage i+1's params are its own `with P` when
//! written, else that arm's `next P`. The first stage uses `with P`, else the curriculum's
//! `default`, else the built-in default; so does a later stage whose arm names no `next`.
//! The last stage has no successor, so its length must be written. An `until` stage before
//! the last written without `at most` is capped by its arm's `after N episodes`.

use super::similarity::{Metric, TaskVectors};
use crate::check::model::{builtin_default, Curriculum, Length, Loc, ParamSet, Rules};
use crate::vocab::{Origin, Params, Provenance, Stage, Transition};
use std::fmt;
use ScheduleErrorKind as K;

/// What kind of problem a [`ScheduleError`] is. Each has its own diagnostic code, given by
/// the front door that checks and then schedules (`plan::check_and_schedule`). Only
/// [`NoLength`](Self::NoLength) and [`NoCap`](Self::NoCap) can reach a program the checker
/// passed: the checker reports the others first (the same failure under its own code), and
/// here they arise only from hand-built models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScheduleErrorKind {
    /// The curriculum names rules that are not declared.
    UnknownRules,
    /// The curriculum has no stages.
    NoStages,
    /// A stage names a task that is not declared (or that has no episode length).
    UnknownTask,
    /// A `with P`, a `default P` or a rule arm's `next P` names no declared params set.
    UnknownParams,
    /// No arm of the rules holds the similarity of a transition.
    NoArm,
    /// A stage before the last has no length (or an `until` no `at most`) and the curriculum
    /// names no rules to derive it from.
    NoRules,
    /// The last stage has no length, or an `until` without `at most`: no later stage to
    /// derive one from.
    LastLength,
    /// A stage has no length and the arm that fires for it gives no `after N episodes`.
    NoLength,
    /// A stage's `until` has no `at most` and the arm that fires for it gives no
    /// `after N episodes`.
    NoCap,
}

/// A curriculum M cannot schedule, at the source position to blame.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleError {
    pub kind: ScheduleErrorKind,
    pub loc: Loc,
    /// What the span at `loc` is, in a few words (`no length`).
    pub label: String,
    pub message: String,
    pub help: Option<String>,
    /// Another place that explains it, with its label: the rule arm that fired.
    pub related: Option<(Loc, String)>,
}

impl fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.loc.line, self.message)?;
        if let Some(h) = &self.help {
            write!(f, " (help: {h})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScheduleError {}

/// What M reads besides the curriculum.
pub struct ScheduleContext<'a> {
    pub rules: &'a [Rules],
    pub params: &'a [ParamSet],
    pub vectors: &'a TaskVectors,
    /// Control steps per episode of a task (None: unknown task).
    pub episode_steps: &'a dyn Fn(&str) -> Option<u32>,
    /// Display names of the compilation's files, by [`Loc::file`]; provenance names a file
    /// only when it is not the root (index 0).
    pub files: &'a [String],
}

/// The rule arm fired for one consecutive pair.
#[derive(Debug, Clone, PartialEq)]
struct Fired {
    arm: usize,
    from: String,
    to: String,
    similarity: f64,
}

impl<'a> ScheduleContext<'a> {
    fn rule_set(&self, name: &str) -> Option<&'a Rules> {
        self.rules.iter().find(|r| r.name == name)
    }

    fn params_set(&self, name: &str) -> Option<&'a ParamSet> {
        self.params.iter().find(|p| p.name == name)
    }

    fn file(&self, at: Loc) -> Option<String> {
        if at.file == 0 {
            None
        } else {
            self.files.get(at.file).cloned()
        }
    }

    fn explicit(&self, at: Loc) -> Origin {
        Origin::Explicit {
            line: at.line,
            file: self.file(at),
        }
    }

    fn derived(&self, set: &Rules, f: &Fired) -> Origin {
        let arm = &set.arms[f.arm];
        Origin::Derived {
            rules: set.name.clone(),
            arm: arm.text.clone(),
            line: arm.loc.line,
            from: f.from.clone(),
            to: f.to.clone(),
            similarity: f.similarity,
            file: self.file(arm.loc),
            doc: arm.doc.clone(),
        }
    }
}

/// The similarity measure a curriculum's transitions use: its rules' metric, else cosine.
pub fn curriculum_metric(cur: &Curriculum, rules: &[Rules]) -> Metric {
    cur.rules
        .as_ref()
        .and_then(|r| rules.iter().find(|s| s.name == r.name))
        .map(|r| r.metric)
        .unwrap_or_default()
}

fn err(
    kind: ScheduleErrorKind,
    at: Loc,
    label: &str,
    message: String,
    help: Option<&str>,
) -> ScheduleError {
    ScheduleError {
        kind,
        loc: at,
        label: label.to_string(),
        message,
        help: help.map(str::to_string),
        related: None,
    }
}

/// Resolved params, the keys filled from the built-in default, and why.
type ParamsChoice = (Params, Vec<String>, Origin);

/// Run M over a curriculum: every stage resolved, or every problem found.
pub fn schedule(
    cur: &Curriculum,
    cx: &ScheduleContext<'_>,
) -> Result<Vec<Stage>, Vec<ScheduleError>> {
    let mut errors = Vec::new();
    let rules = match &cur.rules {
        None => None,
        Some(r) => {
            let found = cx.rule_set(&r.name);
            if found.is_none() {
                errors.push(err(
                    K::UnknownRules,
                    r.loc,
                    "not declared",
                    format!(
                        "curriculum `{}` names rules `{}`, which are not declared",
                        cur.name, r.name
                    ),
                    None,
                ));
            }
            found
        }
    };
    if cur.stages.is_empty() {
        errors.push(err(
            K::NoStages,
            cur.loc,
            "no `stage` lines",
            format!("curriculum `{}` has no stages", cur.name),
            Some("add at least one `stage TASK for N episodes`"),
        ));
        return Err(errors);
    }
    let mut indices = Vec::with_capacity(cur.stages.len());
    for st in &cur.stages {
        match cx.vectors.index(&st.task) {
            Some(i) => indices.push(i),
            None => errors.push(err(
                K::UnknownTask,
                st.loc,
                "not declared",
                format!("stage names task `{}`, which is not declared", st.task),
                None,
            )),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }

    let fired = fire_arms(cur, cx, rules, &indices, &mut errors);
    let default_params = default_params(cur, cx);

    let last = cur.stages.len() - 1;
    let mut stages = Vec::with_capacity(cur.stages.len());
    for (i, st) in cur.stages.iter().enumerate() {
        let arm_out = if i < last {
            fired[i].as_ref().zip(rules)
        } else {
            None
        };
        let arm_in = if i > 0 {
            fired[i - 1].as_ref().zip(rules)
        } else {
            None
        };
        let mut provenance = Vec::with_capacity(2);

        // Length.
        // The stage (or its `until`) without a length, and the arm that fired without one.
        let no_arm_length = |kind: ScheduleErrorKind, at: Loc, set: &Rules, f: &Fired| {
            let arm = &set.arms[f.arm];
            let (what, label, help) = match kind {
                K::NoCap => (
                    "`until` without `at most`",
                    "`until` without `at most`",
                    "write `at most N episodes` on the `until`, or `after N episodes` in the arm",
                ),
                _ => (
                    "no length",
                    "no length",
                    "write `for N episodes` on the stage, or `after N episodes` in the arm",
                ),
            };
            let line = match cx.file(arm.loc) {
                Some(file) if arm.loc.file != at.file => format!("{file} line {}", arm.loc.line),
                _ => format!("line {}", arm.loc.line),
            };
            let mut e = err(
                kind,
                at,
                label,
                format!(
                    "stage `{}` has {what} and the arm that fires for sim({}, {}) = {:.3} ({line}: `{}`) gives no `after N episodes`",
                    st.task, f.from, f.to, f.similarity, arm.text
                ),
                Some(help),
            );
            e.related = Some((
                arm.loc,
                format!(
                    "fires for sim({}, {}) = {:.3}; no `after N episodes`",
                    f.from, f.to, f.similarity
                ),
            ));
            e
        };
        let transition = match (&st.length, arm_out) {
            (Some(Length::Episodes { episodes, loc }), _) => {
                provenance.push(prov("length", cx.explicit(*loc), Vec::new()));
                Some(Transition::Episodes {
                    episodes: *episodes,
                })
            }
            (
                Some(Length::Until {
                    metric,
                    cmp,
                    threshold,
                    window,
                    at_most,
                    loc,
                }),
                arm,
            ) => {
                provenance.push(prov("length", cx.explicit(*loc), Vec::new()));
                let cap = match (at_most, arm) {
                    (Some(n), _) => Some(*n),
                    (None, Some((f, set))) => match set.arms[f.arm].after_episodes {
                        Some(n) => {
                            provenance.push(prov("at_most", cx.derived(set, f), Vec::new()));
                            Some(n)
                        }
                        None => {
                            errors.push(no_arm_length(K::NoCap, *loc, set, f));
                            None
                        }
                    },
                    (None, None) => {
                        if i == last || cur.rules.is_none() {
                            errors.push(err(
                                if i == last { K::LastLength } else { K::NoRules },
                                *loc,
                                "`until` without `at most`",
                                format!(
                                    "stage `{}`: `until` needs `at most N episodes` here",
                                    st.task
                                ),
                                Some(if i == last {
                                    "the last stage has no later stage to derive a cap from"
                                } else {
                                    "or name `rules R` in the curriculum to derive the cap"
                                }),
                            ));
                        }
                        None
                    }
                };
                cap.map(|at_most| Transition::Metric {
                    metric: *metric,
                    cmp: *cmp,
                    threshold: threshold.clone(),
                    window: *window,
                    at_most,
                })
            }
            (None, Some((f, set))) => match set.arms[f.arm].after_episodes {
                Some(n) => {
                    provenance.push(prov("length", cx.derived(set, f), Vec::new()));
                    Some(Transition::Episodes { episodes: n })
                }
                None => {
                    errors.push(no_arm_length(K::NoLength, st.loc, set, f));
                    None
                }
            },
            (None, None) => {
                if i == last {
                    errors.push(err(
                        K::LastLength,
                        st.loc,
                        "no length",
                        format!("the last stage (`{}`) has no length: no later stage to derive one from", st.task),
                        Some("write `for N episodes` or `until success >= X over K episodes, at most N episodes`"),
                    ));
                } else if cur.rules.is_none() {
                    errors.push(err(
                        K::NoRules,
                        st.loc,
                        "no length",
                        format!(
                            "stage `{}` has no length and curriculum `{}` names no rules",
                            st.task, cur.name
                        ),
                        Some("write `for N episodes` on the stage, or `rules R` in the curriculum"),
                    ));
                } // else: unknown rules or no arm held, already reported.
                None
            }
        };

        let params = stage_params(cx, st, arm_in, &default_params, &mut errors);

        let (Some(transition), Some((params, filled, params_origin))) = (transition, params) else {
            continue;
        };
        let Some(steps) = (cx.episode_steps)(&st.task) else {
            errors.push(err(
                K::UnknownTask,
                st.loc,
                "no episode length",
                format!("task `{}` has no episode length", st.task),
                None,
            ));
            continue;
        };
        let max_episodes = match &transition {
            Transition::Episodes { episodes } => *episodes,
            Transition::Metric { at_most, .. } => *at_most,
        };
        // `length` first, then `at_most` when derived, then `params`.
        provenance.push(prov("params", params_origin, filled));
        stages.push(Stage {
            task: st.task.clone(),
            transition,
            max_episodes,
            max_steps: u64::from(max_episodes) * u64::from(steps),
            params,
            transfer: st.transfer.or(cur.transfer).unwrap_or_default(),
            provenance,
        });
    }
    if errors.is_empty() {
        Ok(stages)
    } else {
        Err(errors)
    }
}

/// One fired arm per consecutive pair of stages (None without rules, or when no arm holds).
fn fire_arms(
    cur: &Curriculum,
    cx: &ScheduleContext<'_>,
    rules: Option<&Rules>,
    indices: &[usize],
    errors: &mut Vec<ScheduleError>,
) -> Vec<Option<Fired>> {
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
                arm,
                from: pair[0].task.clone(),
                to: pair[1].task.clone(),
                similarity: s,
            })),
            None => {
                // Only a hand-built rule set gets here: the checker rejects gaps.
                let needed = !matches!(pair[0].length, Some(Length::Episodes { .. }))
                    || pair[1].with.is_none();
                if needed {
                    errors.push(err(
                        K::NoArm,
                        pair[1].loc,
                        &format!("no arm holds {s:.3}"),
                        format!(
                            "no arm of rules `{}` holds similarity {:.3} of `{}` → `{}`",
                            set.name, s, pair[0].task, pair[1].task
                        ),
                        Some("make the rules cover 0..=1 without gaps"),
                    ));
                }
                fired.push(None);
            }
        }
    }

    fired
}

/// The curriculum's `default` params set resolved, or the built-in default without one.
/// (Computed once per curriculum and read by every stage that falls back on it, so the
/// error's size does not matter.)
#[allow(clippy::result_large_err)]
fn default_params(
    cur: &Curriculum,
    cx: &ScheduleContext<'_>,
) -> Result<ParamsChoice, ScheduleError> {
    match &cur.default {
        None => Ok((
            builtin_default(),
            Vec::new(),
            Origin::Default {
                line: None,
                file: None,
            },
        )),
        Some(d) => match cx.params_set(&d.name) {
            Some(p) => {
                let (params, filled) = p.resolve();
                Ok((
                    params,
                    filled,
                    Origin::Default {
                        line: Some(d.loc.line),
                        file: cx.file(d.loc),
                    },
                ))
            }
            None => Err(err(
                K::UnknownParams,
                d.loc,
                "not declared",
                format!(
                    "`default {}`: no params set `{}` is declared",
                    d.name, d.name
                ),
                None,
            )),
        },
    }
}

/// A stage's params: its `with`, else the `next` of the arm that fired into it, else the
/// curriculum's default.
fn stage_params(
    cx: &ScheduleContext<'_>,
    st: &crate::check::model::Stage,
    arm_in: Option<(&Fired, &Rules)>,
    default_params: &Result<ParamsChoice, ScheduleError>,
    errors: &mut Vec<ScheduleError>,
) -> Option<ParamsChoice> {
    if let Some(w) = &st.with {
        match cx.params_set(&w.name) {
            Some(p) => {
                let (params, filled) = p.resolve();
                Some((params, filled, cx.explicit(w.loc)))
            }
            None => {
                errors.push(err(
                    K::UnknownParams,
                    w.loc,
                    "not declared",
                    format!("`with {}`: no params set `{}` is declared", w.name, w.name),
                    None,
                ));
                None
            }
        }
    } else if let Some((f, set)) = arm_in.filter(|(f, set)| set.arms[f.arm].next.is_some()) {
        let next = set.arms[f.arm].next.as_deref().expect("filtered on next");
        match cx.params_set(next) {
            Some(p) => {
                let (params, filled) = p.resolve();
                Some((params, filled, cx.derived(set, f)))
            }
            None => {
                errors.push(err(
                    K::UnknownParams,
                    set.arms[f.arm].loc,
                    "not declared",
                    format!("rule arm names params `{next}`, which are not declared"),
                    None,
                ));
                None
            }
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
    }
}

fn prov(field: &str, origin: Origin, filled: Vec<String>) -> Provenance {
    Provenance {
        field: field.to_string(),
        origin,
        filled_from_default: filled,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::test_support::paper_rules;
    use crate::check::model::{Named, Stage as StageSpec};
    use crate::num::Num;
    use crate::vocab::{Cmp, Evaluation, Metric as StageMetric};

    fn params() -> Vec<ParamSet> {
        ["lr_1e4", "lr_1e5"]
            .iter()
            .map(|n| ParamSet {
                name: n.to_string(),
                learning_rate: Some(Num::parse(&n[3..].replace("e", "e-")).unwrap()),
                ..Default::default()
            })
            .collect()
    }

    fn vectors() -> TaskVectors {
        let rows: [(&str, [u8; 8]); 3] = [
            ("grasp", [1, 1, 0, 1, 0, 1, 0, 0]),
            ("pick", [1, 0, 1, 1, 1, 0, 0, 0]),
            ("stack", [1, 0, 1, 1, 1, 0, 1, 1]),
        ];
        TaskVectors::from_vectors(
            (0..8).map(|i| format!("c{i}")).collect(),
            rows.iter().map(|r| r.0.to_string()).collect(),
            rows.iter().map(|r| r.1.to_vec()).collect(),
            rows.iter()
                .map(|r| r.1.iter().map(|&x| f64::from(x)).collect())
                .collect(),
        )
    }

    fn stage(task: &str, line: u32, length: Option<Length>, with: Option<&str>) -> StageSpec {
        StageSpec {
            task: task.into(),
            loc: Loc::line(line),
            length,
            with: with.map(|w| Named {
                name: w.into(),
                loc: Loc::line(line),
            }),
            transfer: None,
        }
    }

    fn curriculum(stages: Vec<StageSpec>, rules: bool, default: Option<&str>) -> Curriculum {
        Curriculum {
            name: "c".into(),
            doc: None,
            loc: Loc::line(10),
            rules: rules.then(|| Named {
                name: "paper".into(),
                loc: Loc::line(11),
            }),
            default: default.map(|d| Named {
                name: d.into(),
                loc: Loc::line(12),
            }),
            stages,
            transfer: None,
            seeds: vec![0],
            evaluation: Evaluation {
                every_episodes: 0,
                episodes: 0,
            },
        }
    }

    fn run(cur: &Curriculum) -> Result<Vec<Stage>, Vec<ScheduleError>> {
        let rules = [paper_rules()];
        let params = params();
        let tv = vectors();
        let steps = |_: &str| Some(1666);
        let files = ["root.kcac".to_string()];
        schedule(
            cur,
            &ScheduleContext {
                rules: &rules,
                params: &params,
                vectors: &tv,
                episode_steps: &steps,
                files: &files,
            },
        )
    }

    fn episodes(n: u32) -> Option<Length> {
        Some(Length::Episodes {
            episodes: n,
            loc: Loc::line(20),
        })
    }

    #[test]
    fn derives_lengths_and_params_from_the_arms() {
        let cur = curriculum(
            vec![
                stage("grasp", 13, None, None),
                stage("pick", 14, None, None),
                stage("stack", 15, episodes(2500), None),
            ],
            true,
            Some("lr_1e4"),
        );
        let st = run(&cur).unwrap();
        let lens: Vec<u32> = st.iter().map(|s| s.max_episodes).collect();
        assert_eq!(lens, [300, 1200, 2500]);
        let names: Vec<&str> = st.iter().map(|s| s.params.name.as_str()).collect();
        assert_eq!(names, ["lr_1e4", "lr_1e4", "lr_1e5"]);
        assert_eq!(st[2].max_steps, 2500 * 1666);
        assert_eq!(
            st[0].provenance[1].origin,
            Origin::Default {
                line: Some(12),
                file: None
            }
        );
        match &st[2].provenance[1].origin {
            Origin::Derived {
                from,
                to,
                similarity,
                line,
                ..
            } => {
                assert_eq!((from.as_str(), to.as_str(), *line), ("pick", "stack", 4));
                assert_eq!(format!("{similarity:.3}"), "0.816");
            }
            o => panic!("{o:?}"),
        }
        assert!(st[2].provenance[1]
            .filled_from_default
            .contains(&"tau".to_string()));
        assert_eq!(
            st[2].provenance[0].origin,
            Origin::Explicit {
                line: 20,
                file: None
            }
        );
    }

    #[test]
    fn explicit_values_win_and_the_builtin_default_starts() {
        let cur = curriculum(
            vec![
                stage("grasp", 13, episodes(60), None),
                stage("stack", 15, episodes(100), Some("lr_1e4")),
            ],
            true,
            None,
        );
        let st = run(&cur).unwrap();
        assert_eq!(st[0].max_episodes, 60);
        assert_eq!(st[0].params, builtin_default());
        assert_eq!(
            st[0].provenance[1].origin,
            Origin::Default {
                line: None,
                file: None
            }
        );
        assert_eq!(st[1].params.name, "lr_1e4");
        assert_eq!(
            st[1].provenance[1].origin,
            Origin::Explicit {
                line: 15,
                file: None
            }
        );
    }

    #[test]
    fn until_without_cap_takes_the_arm_length() {
        let until = |at_most| {
            Some(Length::Until {
                metric: StageMetric::Success,
                cmp: Cmp::Ge,
                threshold: Num::parse("0.9").unwrap(),
                window: 20,
                at_most,
                loc: Loc::line(30),
            })
        };
        let cur = curriculum(
            vec![
                stage("pick", 13, until(None), None),
                stage("stack", 15, episodes(10), None),
            ],
            true,
            None,
        );
        let st = run(&cur).unwrap();
        assert_eq!(st[0].max_episodes, 1200);
        assert_eq!(
            st[0]
                .provenance
                .iter()
                .map(|p| p.field.as_str())
                .collect::<Vec<_>>(),
            ["length", "at_most", "params"]
        );
        // Without rules the cap cannot be derived.
        let bare = curriculum(
            vec![
                stage("pick", 13, until(None), None),
                stage("stack", 15, episodes(10), None),
            ],
            false,
            None,
        );
        let e = run(&bare).unwrap_err();
        assert!(e[0].message.contains("needs `at most"), "{e:?}");
    }

    #[test]
    fn reports_every_problem() {
        let cur = curriculum(
            vec![
                stage("grasp", 13, None, Some("nope")),
                stage("stack", 15, None, None),
            ],
            false,
            Some("missing"),
        );
        let e = run(&cur).unwrap_err();
        let msgs: Vec<&str> = e.iter().map(|e| e.message.as_str()).collect();
        assert_eq!(e.len(), 4, "{msgs:?}");
        assert!(msgs[0].contains("names no rules"));
        assert!(msgs[1].contains("`with nope`"));
        assert!(msgs[2].contains("last stage (`stack`) has no length"));
        assert!(msgs[3].contains("`default missing`"));
        let unknown = curriculum(vec![stage("ghost", 13, episodes(1), None)], false, None);
        assert!(run(&unknown).unwrap_err()[0]
            .message
            .contains("task `ghost`"));
    }

    #[test]
    fn an_arm_without_after_fails_the_stage_it_fires_for_by_kind() {
        // The high arm (pick → stack, 0.816) gives no length; the others do.
        let mut rules = paper_rules();
        rules.arms[2].after_episodes = None;
        let until = Some(Length::Until {
            metric: StageMetric::Success,
            cmp: Cmp::Ge,
            threshold: Num::parse("0.9").unwrap(),
            window: 20,
            at_most: None,
            loc: Loc::line(30),
        });
        let cur = curriculum(
            vec![
                stage("grasp", 13, None, None),
                stage("pick", 14, None, None),
                stage("pick", 15, until, None),
                stage("stack", 16, episodes(10), None),
            ],
            true,
            None,
        );
        let params = params();
        let tv = vectors();
        let steps = |_: &str| Some(1666);
        let files = ["root.kcac".to_string()];
        let rules = [rules];
        let cx = ScheduleContext {
            rules: &rules,
            params: &params,
            vectors: &tv,
            episode_steps: &steps,
            files: &files,
        };
        let e = schedule(&cur, &cx).unwrap_err();
        let kinds: Vec<ScheduleErrorKind> = e.iter().map(|e| e.kind).collect();
        // grasp → pick (0.5) has an `after`; pick → pick (1.0) and pick → stack do not.
        assert_eq!(kinds, [K::NoLength, K::NoCap], "{e:?}");
        assert_eq!(e[0].loc.line, 14);
        assert_eq!(e[0].label, "no length");
        assert_eq!(e[1].loc.line, 30, "the `until` is blamed");
        assert_eq!(
            e[1].related.as_ref().map(|r| r.0.line),
            Some(4),
            "and the arm"
        );
        assert!(e[0]
            .message
            .contains("(line 4: `arm 4`) gives no `after N episodes`"));
    }
}
