//! The plain data the analyses read: rules, params sets, curricula and generate requests as
//! the checker resolved them, with the source lines that provenance points at.
//!
//! These mirror the checked model closely but hold no spans or AST: the lowering in
//! `plan::lower` fills them from `check`'s output, and the benchmarks and tests build them by
//! hand.

use crate::num::Num;
use crate::vocab::{
    Cmp, EntCoef, Evaluation, Metric as StageMetric, Params, TargetEntropy, Transfer,
};

use super::similarity::Metric;

/// Where something was written: which file of the compilation (0 = the root file), the
/// 1-based line, and the byte span in that file (for diagnostics).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct At {
    pub file: usize,
    pub line: u32,
    pub span: (usize, usize),
}

impl At {
    /// A position known only by its line in the root file (hand-built models, tests).
    pub fn line(line: u32) -> At {
        At {
            file: 0,
            line,
            span: (0, 0),
        }
    }
}

/// A `rules` block: the paper's M as similarity intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleSet {
    pub name: String,
    pub at: At,
    /// The similarity measure the arms are written against (cosine unless stated).
    pub metric: Metric,
    pub arms: Vec<RuleArm>,
}

/// One arm: `similarity in lo..hi => after N episodes, next P`.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleArm {
    pub range: SimRange,
    /// The stage length this arm gives the earlier task of a pair.
    pub after_episodes: Option<u32>,
    /// The params set this arm gives the later task of a pair.
    pub next: Option<String>,
    /// The arm as written (one line, comments dropped), for provenance.
    pub text: String,
    /// The arm's `///` comment, carried into the provenance of what it derives.
    pub doc: Option<String>,
    pub at: At,
}

/// A similarity interval; a missing end is unbounded.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimRange {
    pub lo: Option<SimBound>,
    pub hi: Option<SimBound>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SimBound {
    pub value: Num,
    pub inclusive: bool,
}

/// Similarities this close to a bound count as equal to it, so that a weighted cosine that
/// comes out at 0.6499999999999999 still fires the `>= 0.65` arm. Binary cosine needs no
/// help (see `similarity::TaskVectors::sim`); this only absorbs summation noise.
pub const BOUND_TOLERANCE: f64 = 1e-9;

impl SimRange {
    pub fn contains(&self, s: f64) -> bool {
        let above_lo = match &self.lo {
            None => true,
            Some(b) => {
                if (s - b.value.value).abs() <= BOUND_TOLERANCE {
                    b.inclusive
                } else {
                    s > b.value.value
                }
            }
        };
        let below_hi = match &self.hi {
            None => true,
            Some(b) => {
                if (s - b.value.value).abs() <= BOUND_TOLERANCE {
                    b.inclusive
                } else {
                    s < b.value.value
                }
            }
        };
        above_lo && below_hi
    }
}

impl RuleSet {
    /// The index of the first arm whose interval holds `s`.
    pub fn arm_for(&self, s: f64) -> Option<usize> {
        self.arms.iter().position(|a| a.range.contains(s))
    }

    /// The shortest stage any arm gives (a lower bound on any derived pre-training stage).
    pub fn min_after(&self) -> Option<u32> {
        self.arms.iter().filter_map(|a| a.after_episodes).min()
    }
}

/// A named params set as written: keys not written are `None` and filled from the built-in
/// default when resolved.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParamsSpec {
    pub name: String,
    pub at: At,
    pub learning_rate: Option<Num>,
    pub tau: Option<Num>,
    pub gamma: Option<Num>,
    pub ent_coef: Option<EntCoef>,
    pub target_entropy: Option<TargetEntropy>,
    pub batch_size: Option<u32>,
    pub buffer_size: Option<u64>,
    pub learning_starts: Option<u32>,
    pub train_freq: Option<u32>,
    pub gradient_steps: Option<u32>,
    pub hidden: Option<Vec<u32>>,
    pub n_step: Option<u32>,
}

fn num(text: &str) -> Num {
    Num::parse(text).expect("built-in default literals are valid numbers")
}

/// The built-in default: the benchmark's SAC baseline (CausalWorld `reproduce_experiments.py`,
/// Stable-Baselines SAC): lr 1e-4, tau 1e-3, fixed ent_coef 1e-3, batch 256, buffer 1e6,
/// gamma 0.95, learning_starts 1000, train_freq 1, gradient_steps 1, MLP [256, 256].
pub fn builtin_default() -> Params {
    Params {
        name: "default".to_string(),
        learning_rate: num("1e-4"),
        tau: num("1e-3"),
        gamma: num("0.95"),
        ent_coef: EntCoef::Fixed { value: num("1e-3") },
        target_entropy: TargetEntropy::Auto,
        batch_size: 256,
        buffer_size: 1_000_000,
        learning_starts: 1000,
        train_freq: 1,
        gradient_steps: 1,
        hidden: vec![256, 256],
        n_step: 1,
    }
}

impl ParamsSpec {
    /// Fully resolved parameters and the keys that were filled from the built-in default
    /// (in [`Params`] field order).
    pub fn resolve(&self) -> (Params, Vec<String>) {
        let d = builtin_default();
        let mut filled = Vec::new();
        macro_rules! pick {
            ($field:ident) => {
                match &self.$field {
                    Some(v) => v.clone(),
                    None => {
                        filled.push(stringify!($field).to_string());
                        d.$field.clone()
                    }
                }
            };
        }
        let params = Params {
            name: self.name.clone(),
            learning_rate: pick!(learning_rate),
            tau: pick!(tau),
            gamma: pick!(gamma),
            ent_coef: pick!(ent_coef),
            target_entropy: pick!(target_entropy),
            batch_size: pick!(batch_size),
            buffer_size: pick!(buffer_size),
            learning_starts: pick!(learning_starts),
            train_freq: pick!(train_freq),
            gradient_steps: pick!(gradient_steps),
            hidden: pick!(hidden),
            // An optional lever: not listed as filled when absent (plans without it stay
            // as they were).
            n_step: self.n_step.unwrap_or(d.n_step),
        };
        (params, filled)
    }
}

/// A name written at a line (`default lr_1e4`, `with lr_1e5`).
#[derive(Debug, Clone, PartialEq)]
pub struct Named {
    pub name: String,
    pub at: At,
}

/// A stage's own length, when written.
#[derive(Debug, Clone, PartialEq)]
pub enum LengthSpec {
    /// `for N episodes`
    Episodes { episodes: u32, at: At },
    /// `until METRIC CMP X over K episodes[, at most N episodes]`; without `at most` (only
    /// before the last stage) the cap comes from the rules.
    Until {
        metric: StageMetric,
        cmp: Cmp,
        threshold: Num,
        window: u32,
        at_most: Option<u32>,
        at: At,
    },
}

impl LengthSpec {
    pub fn at(&self) -> At {
        match self {
            LengthSpec::Episodes { at, .. } | LengthSpec::Until { at, .. } => *at,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct StageSpec {
    pub task: String,
    pub at: At,
    pub length: Option<LengthSpec>,
    /// `with P`
    pub params: Option<Named>,
    /// What crosses into this stage; the curriculum's, else weights only.
    pub transfer: Option<Transfer>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CurriculumSpec {
    pub name: String,
    pub doc: Option<String>,
    pub at: At,
    pub rules: Option<Named>,
    pub default: Option<Named>,
    pub stages: Vec<StageSpec>,
    pub transfer: Option<Transfer>,
    pub seeds: Vec<u64>,
    pub evaluation: Evaluation,
}

/// A `generate` block: the paper's G as a request.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateSpec {
    pub name: String,
    pub at: At,
    pub target: String,
    /// Candidate sub-tasks; empty = every other task of the compilation.
    pub from: Vec<String>,
    pub rules: Option<String>,
    pub max_stages: Option<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::test_support::bound;

    #[test]
    fn ranges_are_exact_at_bounds() {
        let low = SimRange {
            lo: None,
            hi: bound("0.45", false),
        };
        let mid = SimRange {
            lo: bound("0.45", true),
            hi: bound("0.65", false),
        };
        let high = SimRange {
            lo: bound("0.65", true),
            hi: None,
        };
        assert!(low.contains(0.0) && low.contains(0.4499) && !low.contains(0.45));
        assert!(mid.contains(0.45) && mid.contains(0.6499) && !mid.contains(0.65));
        assert!(high.contains(0.65) && high.contains(1.0));
        // Summation noise right under a bound belongs to the bound.
        assert!(high.contains(0.65 - 1e-12) && !mid.contains(0.65 - 1e-12));
    }

    #[test]
    fn params_are_filled_from_the_builtin_default() {
        let spec = ParamsSpec {
            name: "lr_1e5".into(),
            learning_rate: Some(Num::parse("1e-5").unwrap()),
            batch_size: Some(1024),
            ..Default::default()
        };
        let (p, filled) = spec.resolve();
        assert_eq!(p.name, "lr_1e5");
        assert_eq!(p.learning_rate.text, "1e-5");
        assert_eq!(p.batch_size, 1024);
        assert_eq!(p.tau.text, "1e-3");
        assert_eq!(p.hidden, vec![256, 256]);
        assert!(!filled.contains(&"learning_rate".to_string()));
        assert_eq!(filled.len(), 9);
    }
}
