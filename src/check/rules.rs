//! `rules` blocks: the similarity metric, each arm's interval and actions, and coverage of
//! similarity 0..=1 with no gap and no overlap (each named as an interval).

use super::checker::{did_you_mean, Checker, Kind};
use super::diagnostic::Diagnostic;
use super::model::{self, Bound};
use crate::num::Num;
use crate::syntax::ast::{CmpOp, RuleAction, RuleCond};
use crate::syntax::Span;

pub(crate) const METRICS: [&str; 3] = [
    model::SimilarityMetric::ALL[0].name(),
    model::SimilarityMetric::ALL[1].name(),
    model::SimilarityMetric::ALL[2].name(),
];

fn zero() -> Num {
    Num {
        value: 0.0,
        text: "0".into(),
    }
}
fn one() -> Num {
    Num {
        value: 1.0,
        text: "1".into(),
    }
}

/// `[a, b)` style text of an interval.
fn interval(lo: &Bound, hi: &Bound) -> String {
    if lo.value.value == hi.value.value && lo.inclusive && hi.inclusive {
        return format!("{{{}}}", lo.value.text);
    }
    format!(
        "{}{}, {}{}",
        if lo.inclusive { "[" } else { "(" },
        lo.value.text,
        hi.value.text,
        if hi.inclusive { "]" } else { ")" }
    )
}

/// Is the interval empty?
fn empty(lo: &Bound, hi: &Bound) -> bool {
    lo.value.value > hi.value.value
        || (lo.value.value == hi.value.value && !(lo.inclusive && hi.inclusive))
}

impl Checker<'_> {
    pub(crate) fn rules_pass(&mut self) -> Vec<model::Rules> {
        let mut out = Vec::new();
        for i in 0..self.rules.len() {
            let d = self.rules[i];
            let file = d.file;
            let mut metric = model::SimilarityMetric::default();
            for (k, m) in d.node.metrics.iter().enumerate() {
                if k > 0 {
                    self.error(
                        "kcac::rules::metric",
                        file,
                        m.span,
                        "a second `metric` line",
                        "written again here",
                    );
                    continue;
                }
                if let Some(known) = model::SimilarityMetric::from_name(&m.name) {
                    metric = known;
                } else {
                    let help = match did_you_mean(&m.name, &METRICS) {
                        Some(s) => {
                            format!("did you mean `{s}`? The metrics are {}", METRICS.join(", "))
                        }
                        None => format!("the metrics are {}", METRICS.join(", ")),
                    };
                    self.error(
                        "kcac::rules::metric",
                        file,
                        m.span,
                        format!("unknown similarity metric `{}`", m.name),
                        "not a metric",
                    )
                    .help = Some(help);
                }
            }
            let mut arms = Vec::new();
            // (lo, hi, condition span) of every arm with a valid, non-empty interval.
            let mut intervals: Vec<(Bound, Bound, Span)> = Vec::new();
            for arm in &d.node.arms {
                let (lo, hi) = match &arm.cond {
                    RuleCond::Cmp { op, bound, .. } => {
                        let b = |inclusive| Bound {
                            value: bound.num.clone(),
                            inclusive,
                        };
                        match op {
                            CmpOp::Lt => (
                                Bound {
                                    value: zero(),
                                    inclusive: true,
                                },
                                b(false),
                            ),
                            CmpOp::Le => (
                                Bound {
                                    value: zero(),
                                    inclusive: true,
                                },
                                b(true),
                            ),
                            CmpOp::Gt => (
                                b(false),
                                Bound {
                                    value: one(),
                                    inclusive: true,
                                },
                            ),
                            CmpOp::Ge => (
                                b(true),
                                Bound {
                                    value: one(),
                                    inclusive: true,
                                },
                            ),
                        }
                    }
                    RuleCond::Range {
                        lo,
                        lo_inclusive,
                        hi,
                        hi_inclusive,
                        ..
                    } => (
                        Bound {
                            value: lo.num.clone(),
                            inclusive: *lo_inclusive,
                        },
                        Bound {
                            value: hi.num.clone(),
                            inclusive: *hi_inclusive,
                        },
                    ),
                };
                let cond_span = arm.cond.span();
                let mut valid = true;
                let bounds: Vec<(f64, Span)> = match &arm.cond {
                    RuleCond::Cmp { bound, .. } => vec![(bound.num.value, bound.span)],
                    RuleCond::Range { lo, hi, .. } => {
                        vec![(lo.num.value, lo.span), (hi.num.value, hi.span)]
                    }
                };
                for (v, span) in bounds {
                    if !(0.0..=1.0).contains(&v) {
                        self.range(
                            file,
                            span,
                            "similarity lies in [0, 1]; a bound outside it is meaningless",
                        );
                        valid = false;
                    }
                }
                if valid && empty(&lo, &hi) {
                    self.error(
                        "kcac::rules::empty",
                        file,
                        cond_span,
                        format!("this arm's interval {} is empty", interval(&lo, &hi)),
                        "no similarity satisfies this",
                    )
                    .help = Some("the lower bound must be below the upper bound".into());
                    valid = false;
                }
                // Coverage is judged on every arm whose interval itself is sound.
                let interval_ok = valid;
                let mut after = None;
                let mut next = None;
                let mut after_span: Option<Span> = None;
                let mut next_span: Option<Span> = None;
                for a in &arm.actions {
                    match a {
                        RuleAction::After { episodes, span } => {
                            if let Some(first) = after_span {
                                self.again(
                                    "kcac::rules::action",
                                    file,
                                    first,
                                    *span,
                                    "this arm says `after` twice",
                                );
                                continue;
                            }
                            after_span = Some(*span);
                            let v = episodes.num.value;
                            if v.fract() == 0.0 && (1.0..=u32::MAX as f64).contains(&v) {
                                after = Some(v as u32);
                            } else {
                                self.range(
                                    file,
                                    episodes.span,
                                    &format!(
                                        "`after` is a whole number of episodes ≥ 1, found {}",
                                        episodes.num.text
                                    ),
                                );
                            }
                        }
                        RuleAction::Next { params, span } => {
                            if let Some(first) = next_span {
                                self.again(
                                    "kcac::rules::action",
                                    file,
                                    first,
                                    *span,
                                    "this arm says `next` twice",
                                );
                                continue;
                            }
                            next_span = Some(*span);
                            if self.lookup(Kind::Params, &params.name).is_some() {
                                self.used.insert((Kind::Params, params.name.clone()));
                                next = Some(params.name.clone());
                            } else {
                                self.unknown(Kind::Params, file, params);
                            }
                        }
                    }
                }
                if interval_ok {
                    intervals.push((lo.clone(), hi.clone(), cond_span));
                }
                let text = self.files[file]
                    .slice(arm.span)
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .join(" ");
                arms.push(model::RuleArm {
                    lo,
                    hi,
                    after_episodes: after,
                    next,
                    text,
                    doc: arm.doc.clone(),
                    loc: self.loc(file, arm.span),
                });
            }
            if d.node.arms.is_empty() {
                self.error(
                    "kcac::rules::gap",
                    file,
                    d.node.name.span,
                    format!("the rules `{}` have no arms", d.node.name.name),
                    "empty rules",
                )
                .help = Some(
                    "add arms such as `similarity < 0.45 => after 60 episodes, next lr_1e4`".into(),
                );
            } else {
                self.coverage(file, d.node.name.span, &d.node.name.name, intervals);
            }
            out.push(model::Rules {
                name: d.node.name.name.clone(),
                doc: d.item.doc.clone(),
                metric,
                arms,
                loc: self.loc(file, d.node.name.span),
            });
        }
        out
    }

    /// Report every gap and overlap of the arms' intervals over [0, 1].
    fn coverage(
        &mut self,
        file: usize,
        name_span: Span,
        name: &str,
        mut arms: Vec<(Bound, Bound, Span)>,
    ) {
        // By lower end; a closed lower end sorts before an open one at the same value.
        arms.sort_by(|a, b| {
            a.0.value
                .value
                .total_cmp(&b.0.value.value)
                .then(b.0.inclusive.cmp(&a.0.inclusive))
        });
        // Covered so far: everything below `reach` (and `reach` itself if inclusive).
        let mut reach = Bound {
            value: zero(),
            inclusive: false,
        };
        let mut reach_span: Option<Span> = None;
        let mut found = Vec::new();
        for (lo, hi, span) in arms {
            let starts_after = lo.value.value > reach.value.value
                || (lo.value.value == reach.value.value && !lo.inclusive && !reach.inclusive);
            let starts_before = lo.value.value < reach.value.value
                || (lo.value.value == reach.value.value && lo.inclusive && reach.inclusive);
            if starts_after {
                let gap_lo = Bound {
                    value: reach.value.clone(),
                    inclusive: !reach.inclusive,
                };
                let gap_hi = Bound {
                    value: lo.value.clone(),
                    inclusive: !lo.inclusive,
                };
                let mut d = Diagnostic::error(
                    "kcac::rules::gap",
                    format!(
                        "similarity in {} is not covered by any arm of `{name}`",
                        interval(&gap_lo, &gap_hi)
                    ),
                )
                .at(&self.files[file], span, "the next arm starts here");
                if let Some(prev) = reach_span {
                    d = d.with_label(prev, "the arm before ends here");
                }
                found.push(d.with_help("extend an arm or add one for this interval"));
            } else if starts_before {
                // The overlap is [lo, min(reach, hi)].
                let (ov_hi, ov_hi_incl) = if hi.value.value < reach.value.value
                    || (hi.value.value == reach.value.value && (!hi.inclusive || reach.inclusive))
                {
                    (hi.value.clone(), hi.inclusive)
                } else {
                    (reach.value.clone(), reach.inclusive)
                };
                let ov = interval(
                    &lo,
                    &Bound {
                        value: ov_hi,
                        inclusive: ov_hi_incl,
                    },
                );
                let mut d = Diagnostic::error(
                    "kcac::rules::overlap",
                    format!("similarity in {ov} is covered by two arms of `{name}`"),
                )
                .at(&self.files[file], span, "this arm");
                if let Some(prev) = reach_span {
                    d = d.with_label(prev, "overlaps this one");
                }
                found.push(d.with_help(
                    "make the intervals meet without sharing a point: `< x` then `>= x`",
                ));
            }
            if hi.value.value > reach.value.value
                || (hi.value.value == reach.value.value && hi.inclusive && !reach.inclusive)
            {
                reach = hi;
                reach_span = Some(span);
            }
        }
        if reach.value.value < 1.0 || !reach.inclusive {
            let gap_lo = Bound {
                value: reach.value.clone(),
                inclusive: !reach.inclusive,
            };
            let gap = interval(
                &gap_lo,
                &Bound {
                    value: one(),
                    inclusive: true,
                },
            );
            let mut d = Diagnostic::error(
                "kcac::rules::gap",
                format!("similarity in {gap} is not covered by any arm of `{name}`"),
            );
            d = match reach_span {
                Some(prev) => d
                    .at(&self.files[file], prev, "the last arm ends here")
                    .with_label(name_span, "these rules"),
                None => d.at(&self.files[file], name_span, "these rules"),
            };
            found.push(d.with_help("rules must cover every similarity from 0 to 1"));
        }
        for d in found {
            self.push(d);
        }
    }
}
