//! Values the analysis tests share: similarity bounds and the paper's rules (section 6).

use super::similarity::Metric;
use crate::check::model::{Bound, Loc, RuleArm, Rules};
use crate::num::Num;

pub fn bound(v: &str, inclusive: bool) -> Bound {
    Bound {
        value: Num::parse(v).unwrap(),
        inclusive,
    }
}

/// The paper's M: below 0.45 → 60 episodes, 0.45..0.65 → 300, from 0.65 → 1200 (lr_1e5);
/// arm k on line k + 1.
pub fn paper_rules() -> Rules {
    let arm = |lo, hi, after, next: &str, line| RuleArm {
        lo,
        hi,
        after_episodes: Some(after),
        next: Some(next.to_string()),
        text: format!("arm {line}"),
        doc: None,
        loc: Loc::line(line),
    };
    Rules {
        name: "paper".into(),
        doc: None,
        loc: Loc::line(1),
        metric: Metric::Cosine,
        arms: vec![
            arm(bound("0", true), bound("0.45", false), 60, "lr_1e4", 2),
            arm(bound("0.45", true), bound("0.65", false), 300, "lr_1e4", 3),
            arm(bound("0.65", true), bound("1", true), 1200, "lr_1e5", 4),
        ],
    }
}
