//! The keys of a `params` set and of the `scene` block, one table each: per key its name,
//! what it means (one line: hover, completion, `explain`), the kind of value it takes, the
//! range that value must lie in (open or closed ends) and its default. Everything that
//! reads or refuses a learning parameter reads this table: the checker
//! (`check::params`), plan loading (`plan::load`), the learner's validation
//! (`rl::SacConfig`), completion and hover (`lsp`), and docs/language.md (a test keeps its
//! tables equal to these).
//!
//! A value the language refuses is refused with the same words wherever it turns up (a
//! `.kcac` file, a hand-edited plan, a learner configuration): [`Kind::refusal`].

use super::{ActionMode, EntCoef, Params, Script, TargetEntropy};
use crate::num::Num;

/// One end of a range of numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// The end itself is outside.
    Open(f64),
    /// The end itself is inside.
    Closed(f64),
    /// No end (any finite number).
    None,
}

/// The numbers between two ends; always finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub lo: End,
    pub hi: End,
}

impl Range {
    pub const ANY: Range = Range {
        lo: End::None,
        hi: End::None,
    };

    pub fn contains(&self, x: f64) -> bool {
        let lo = match self.lo {
            End::Open(a) => x > a,
            End::Closed(a) => x >= a,
            End::None => true,
        };
        let hi = match self.hi {
            End::Open(b) => x < b,
            End::Closed(b) => x <= b,
            End::None => true,
        };
        x.is_finite() && lo && hi
    }

    /// In words, after "must be": `greater than 0`, `≥ 0`, `in (0, 1]`, `finite`.
    pub fn words(&self) -> String {
        match (self.lo, self.hi) {
            (End::Open(a), End::None) => format!("greater than {a}"),
            (End::None, End::Open(b)) => format!("less than {b}"),
            (End::None, End::None) => "finite".to_string(),
            (End::None, _) | (_, End::None) => self.notation(),
            _ => format!("in {}", self.notation()),
        }
    }

    /// As the reference's range column writes it: `> 0`, `≥ 0`, `(0, 1]`, `any`.
    pub fn notation(&self) -> String {
        let num = |e: End| match e {
            End::Open(v) | End::Closed(v) => v.to_string(),
            End::None => String::new(),
        };
        match (self.lo, self.hi) {
            (End::Open(a), End::None) => format!("> {a}"),
            (End::Closed(a), End::None) => format!("≥ {a}"),
            (End::None, End::Open(b)) => format!("< {b}"),
            (End::None, End::Closed(b)) => format!("≤ {b}"),
            (End::None, End::None) => "any".to_string(),
            (lo, hi) => format!(
                "{}{}, {}{}",
                if matches!(lo, End::Closed(_)) {
                    "["
                } else {
                    "("
                },
                num(lo),
                num(hi),
                if matches!(hi, End::Closed(_)) {
                    "]"
                } else {
                    ")"
                },
            ),
        }
    }
}

/// Whole numbers `lo..=hi`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Whole {
    pub lo: u64,
    pub hi: u64,
}

/// The largest whole number a plan's JSON keeps exactly (2^53), `buffer_size`'s bound.
pub const EXACT_WHOLE: u64 = 9_007_199_254_740_992;

impl Whole {
    /// From `lo` up to what a `u32` field holds.
    const fn from(lo: u64) -> Whole {
        Whole {
            lo,
            hi: u32::MAX as u64,
        }
    }

    pub fn contains(&self, x: f64) -> bool {
        x.fract() == 0.0 && x >= self.lo as f64 && x <= self.hi as f64
    }

    /// Whether the upper end is only what the field can hold (not a bound to mention).
    fn open_above(&self) -> bool {
        self.hi >= u64::from(u32::MAX)
    }

    /// In words: `a whole number ≥ 1`, `a whole number in 1..=1000`.
    pub fn words(&self) -> String {
        if self.open_above() {
            format!("a whole number ≥ {}", self.lo)
        } else {
            format!("a whole number in {}..={}", self.lo, self.hi)
        }
    }

    /// As the reference writes it: `≥ 1`, `1..=1000`.
    pub fn notation(&self) -> String {
        if self.open_above() {
            format!("≥ {}", self.lo)
        } else {
            format!("{}..={}", self.lo, self.hi)
        }
    }
}

/// The kind of value a key takes, with its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A number in the range.
    Number(Range),
    /// A whole number in the range.
    Whole(Whole),
    /// `true` or `false`.
    Bool,
    /// One of `words`, each a `noun` (`a_noun` with its article, `plural` for the list).
    Word {
        words: &'static [&'static str],
        a_noun: &'static str,
        noun: &'static str,
        plural: &'static str,
    },
    /// A non-empty list of whole numbers in the range (layer widths).
    Widths(Whole),
    /// A number in the range, `auto`, or (with `auto_init`) `auto x`, x in the range.
    NumberOrAuto { range: Range, auto_init: bool },
}

impl Kind {
    /// What a value of this kind is, after "takes": `a number`, `` `true` or `false` ``.
    pub fn wanted(&self) -> String {
        match self {
            Kind::Number(_) => "a number".into(),
            Kind::Whole(_) => "a whole number".into(),
            Kind::Bool => "`true` or `false`".into(),
            Kind::Word { words, a_noun, .. } => format!("{a_noun}: {}", or_list(words)),
            Kind::Widths(_) => "a list of layer widths, e.g. `[256, 256]`".into(),
            Kind::NumberOrAuto {
                auto_init: true, ..
            } => "a number, `auto` or `auto <initial value>`".into(),
            Kind::NumberOrAuto { .. } => "`auto` or a number".into(),
        }
    }

    /// The range in words, after "must be" (numbers; for a list, each item's).
    pub fn range_words(&self) -> Option<String> {
        match self {
            Kind::Number(r) | Kind::NumberOrAuto { range: r, .. } => Some(r.words()),
            Kind::Whole(w) | Kind::Widths(w) => Some(w.words()),
            Kind::Bool | Kind::Word { .. } => None,
        }
    }

    /// The range as the reference's tables write it.
    pub fn notation(&self) -> String {
        match self {
            Kind::Number(r) => r.notation(),
            Kind::NumberOrAuto {
                range,
                auto_init: true,
            } => format!("number and x {}", range.notation()),
            Kind::NumberOrAuto { range, .. } => range.notation(),
            Kind::Whole(w) => w.notation(),
            Kind::Widths(w) => format!("non-empty, each {}", w.notation()),
            Kind::Bool => "`true`, `false`".into(),
            Kind::Word { words, .. } => words
                .iter()
                .map(|w| format!("`{w}`"))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }

    /// Whether the number `x` is in range (for a list, whether an item is).
    pub fn admits(&self, x: f64) -> bool {
        match self {
            Kind::Number(r) | Kind::NumberOrAuto { range: r, .. } => r.contains(x),
            Kind::Whole(w) | Kind::Widths(w) => w.contains(x),
            Kind::Bool | Kind::Word { .. } => true,
        }
    }

    /// The words that refuse the number `found` (written as given) for `key`:
    /// `` `tau` must be in (0, 1], found 0 ``; `None` when it is in range.
    pub fn refusal(&self, key: &str, x: f64, found: &str) -> Option<String> {
        if self.admits(x) {
            return None;
        }
        let range = self.range_words()?;
        Some(match self {
            Kind::Widths(_) => format!("a layer width is {range}, found {found}"),
            _ => format!("`{key}` must be {range}, found {found}"),
        })
    }

    /// The words that refuse the start value `x` of `auto x` for `key`, if out of range.
    pub fn init_refusal(&self, key: &str, x: f64, found: &str) -> Option<String> {
        let range = self.range_words().filter(|_| !self.admits(x))?;
        Some(format!(
            "the initial `{key}` must be {range}, found {found}"
        ))
    }
}

/// `a, b or c`.
pub fn or_list(words: &[&str]) -> String {
    joined(words, " or ")
}

/// `a, b and c`.
pub fn and_list(words: &[&str]) -> String {
    joined(words, " and ")
}

fn joined(words: &[&str], last: &str) -> String {
    match words {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., end] => format!("{}{last}{end}", init.join(", ")),
    }
}

/// A key's default, as the language writes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DefaultValue {
    /// A number's written text (`1e-4`).
    Number(&'static str),
    Whole(u64),
    Widths(&'static [u32]),
    Bool(bool),
    Word(&'static str),
    Auto,
    /// Off: the key does nothing unless written.
    Absent,
}

impl DefaultValue {
    /// As the language writes it; `none` for [`DefaultValue::Absent`].
    pub fn text(&self) -> String {
        match self {
            DefaultValue::Number(t) | DefaultValue::Word(t) => t.to_string(),
            DefaultValue::Whole(n) => n.to_string(),
            DefaultValue::Widths(w) => widths_text(w),
            DefaultValue::Bool(b) => b.to_string(),
            DefaultValue::Auto => "auto".into(),
            DefaultValue::Absent => "none".into(),
        }
    }

    fn num(&self) -> Num {
        match self {
            DefaultValue::Number(t) => Num::parse(t).expect("the table's defaults are numbers"),
            other => panic!("not a number default: {other:?}"),
        }
    }

    fn whole(&self) -> u64 {
        match self {
            DefaultValue::Whole(n) => *n,
            other => panic!("not a whole-number default: {other:?}"),
        }
    }
}

/// `[256, 256]`.
fn widths_text(w: &[u32]) -> String {
    let w: Vec<String> = w.iter().map(u32::to_string).collect();
    format!("[{}]", w.join(", "))
}

/// One key of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spec<K> {
    pub key: &'static str,
    /// Which setting it is.
    pub which: K,
    /// One line: what it sets.
    pub meaning: &'static str,
    pub kind: Kind,
    pub default: DefaultValue,
}

/// The learning parameters, in [`Params`] field order (= [`PARAMS`] order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Param {
    LearningRate,
    Tau,
    Gamma,
    EntCoef,
    TargetEntropy,
    BatchSize,
    BufferSize,
    LearningStarts,
    TrainFreq,
    GradientSteps,
    Hidden,
    NStep,
    CriticLayerNorm,
    Script,
    Demos,
    DemoRatio,
    DemoBc,
    ScriptedStarts,
}

const fn positive() -> Range {
    Range {
        lo: End::Open(0.0),
        hi: End::None,
    }
}

const fn share() -> Range {
    Range {
        lo: End::Closed(0.0),
        hi: End::Closed(1.0),
    }
}

/// Every key of a `params` set.
pub const PARAMS: [Spec<Param>; 18] = [
    Spec {
        key: "learning_rate",
        which: Param::LearningRate,
        meaning: "the Adam learning rate of actor and critics",
        kind: Kind::Number(positive()),
        default: DefaultValue::Number("1e-4"),
    },
    Spec {
        key: "tau",
        which: Param::Tau,
        meaning: "the target networks' soft-update rate",
        kind: Kind::Number(Range {
            lo: End::Open(0.0),
            hi: End::Closed(1.0),
        }),
        default: DefaultValue::Number("1e-3"),
    },
    Spec {
        key: "gamma",
        which: Param::Gamma,
        meaning: "the discount factor",
        kind: Kind::Number(Range {
            lo: End::Open(0.0),
            hi: End::Open(1.0),
        }),
        default: DefaultValue::Number("0.95"),
    },
    Spec {
        key: "ent_coef",
        which: Param::EntCoef,
        meaning: "the entropy coefficient: a number, or `auto` / `auto 0.1` (learned)",
        kind: Kind::NumberOrAuto {
            range: positive(),
            auto_init: true,
        },
        default: DefaultValue::Number("1e-3"),
    },
    Spec {
        key: "target_entropy",
        which: Param::TargetEntropy,
        meaning: "the entropy target of a learned coefficient: `auto` or a number",
        kind: Kind::NumberOrAuto {
            range: Range::ANY,
            auto_init: false,
        },
        default: DefaultValue::Auto,
    },
    Spec {
        key: "batch_size",
        which: Param::BatchSize,
        meaning: "transitions per gradient step",
        kind: Kind::Whole(Whole::from(1)),
        default: DefaultValue::Whole(256),
    },
    Spec {
        key: "buffer_size",
        which: Param::BufferSize,
        meaning: "replay buffer capacity",
        kind: Kind::Whole(Whole {
            lo: 1,
            hi: EXACT_WHOLE,
        }),
        default: DefaultValue::Whole(1_000_000),
    },
    Spec {
        key: "learning_starts",
        which: Param::LearningStarts,
        meaning: "environment steps before the first update",
        kind: Kind::Whole(Whole::from(0)),
        default: DefaultValue::Whole(1000),
    },
    Spec {
        key: "train_freq",
        which: Param::TrainFreq,
        meaning: "environment steps between updates",
        kind: Kind::Whole(Whole::from(1)),
        default: DefaultValue::Whole(1),
    },
    Spec {
        key: "gradient_steps",
        which: Param::GradientSteps,
        meaning: "gradient steps per update",
        kind: Kind::Whole(Whole::from(1)),
        default: DefaultValue::Whole(1),
    },
    Spec {
        key: "hidden",
        which: Param::Hidden,
        meaning: "hidden layer widths, e.g. [256, 256]",
        kind: Kind::Widths(Whole { lo: 1, hi: 65536 }),
        default: DefaultValue::Widths(&[256, 256]),
    },
    Spec {
        key: "n_step",
        which: Param::NStep,
        meaning: "n-step returns (1: plain TD)",
        kind: Kind::Whole(Whole { lo: 1, hi: 1000 }),
        default: DefaultValue::Whole(1),
    },
    Spec {
        key: "critic_layer_norm",
        which: Param::CriticLayerNorm,
        meaning: "`true`: LayerNorm in the critics' hidden layers (RLPD)",
        kind: Kind::Bool,
        default: DefaultValue::Bool(false),
    },
    Spec {
        key: "script",
        which: Param::Script,
        meaning: "the scripted job demos and scripted starts come from: grasp, lift, stack",
        kind: Kind::Word {
            words: &Script::NAMES,
            a_noun: "a scripted job",
            noun: "scripted job",
            plural: "scripted jobs",
        },
        default: DefaultValue::Absent,
    },
    Spec {
        key: "demos",
        which: Param::Demos,
        meaning: "episodes of the script put into a demonstration buffer at the stage's start",
        kind: Kind::Whole(Whole::from(0)),
        default: DefaultValue::Whole(0),
    },
    Spec {
        key: "demo_ratio",
        which: Param::DemoRatio,
        meaning: "the share of every batch drawn from demonstrations",
        kind: Kind::Number(share()),
        // RLPD's symmetric sampling; recorded only where there are demos.
        default: DefaultValue::Number("0.5"),
    },
    Spec {
        key: "demo_bc",
        which: Param::DemoBc,
        meaning: "the weight of a behaviour-cloning term on the demonstrations in the actor's loss",
        kind: Kind::Number(Range {
            lo: End::Closed(0.0),
            hi: End::None,
        }),
        default: DefaultValue::Absent,
    },
    Spec {
        key: "scripted_starts",
        which: Param::ScriptedStarts,
        meaning: "the share of training episodes that start along a scripted episode",
        kind: Kind::Number(share()),
        default: DefaultValue::Absent,
    },
];

/// The settings of the `scene` block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SceneKey {
    PhysicsHz,
    SkipFrame,
    Action,
    ActionRate,
}

/// Every setting of the `scene` block.
pub const SCENE: [Spec<SceneKey>; 4] = [
    Spec {
        key: "physics_hz",
        which: SceneKey::PhysicsHz,
        meaning: "physics steps per second",
        kind: Kind::Whole(Whole { lo: 1, hi: 100_000 }),
        default: DefaultValue::Whole(250),
    },
    Spec {
        key: "skip_frame",
        which: SceneKey::SkipFrame,
        meaning: "physics steps per control step",
        kind: Kind::Whole(Whole { lo: 1, hi: 1000 }),
        default: DefaultValue::Whole(3),
    },
    Spec {
        key: "action",
        which: SceneKey::Action,
        meaning:
            "what the actions command: joint_positions, joint_deltas, tip_positions, tip_deltas",
        kind: Kind::Word {
            words: &ActionMode::NAMES,
            a_noun: "an action mode",
            noun: "action mode",
            plural: "modes",
        },
        default: DefaultValue::Word(ActionMode::JointPositions.as_str()),
    },
    Spec {
        key: "action_rate",
        which: SceneKey::ActionRate,
        meaning: "a delta mode's largest change per second",
        kind: Kind::Number(Range {
            lo: End::Open(0.0),
            hi: End::Closed(100.0),
        }),
        // The mode's own: 3 rad/s for joint_deltas, 0.5 m/s for tip_deltas.
        default: DefaultValue::Absent,
    },
];

impl Param {
    pub fn spec(self) -> &'static Spec<Param> {
        &PARAMS[self as usize]
    }

    pub fn key(self) -> &'static str {
        self.spec().key
    }

    pub fn kind(self) -> Kind {
        self.spec().kind
    }

    /// The words that refuse `x` for this key, if it is out of range.
    pub fn refusal(self, x: f64) -> Option<String> {
        self.kind().refusal(self.key(), x, &x.to_string())
    }

    /// The words that refuse the start value of `auto x` (written `found`), if it is out of
    /// range: `` the initial `ent_coef` must be greater than 0, found 0 ``.
    pub fn init_refusal(self, x: f64, found: &str) -> Option<String> {
        self.kind().init_refusal(self.key(), x, found)
    }
}

impl SceneKey {
    pub fn spec(self) -> &'static Spec<SceneKey> {
        &SCENE[self as usize]
    }
}

/// The spec of a key, if it is one.
pub fn find<K: Copy>(table: &'static [Spec<K>], key: &str) -> Option<&'static Spec<K>> {
    table.iter().find(|s| s.key == key)
}

/// The keys of a table, in order.
pub fn keys<K>(table: &[Spec<K>]) -> Vec<&'static str> {
    table.iter().map(|s| s.key).collect()
}

/// The built-in default set: the table's defaults, which are the benchmark's SAC baseline
/// (CausalWorld `reproduce_experiments.py`, Stable-Baselines SAC): lr 1e-4, tau 1e-3, fixed
/// ent_coef 1e-3, batch 256, buffer 1e6, gamma 0.95, learning_starts 1000, train_freq 1,
/// gradient_steps 1, MLP [256, 256]; the levers off.
pub fn builtin_default() -> Params {
    let d = |p: Param| p.spec().default;
    let count = |p: Param| u32::try_from(d(p).whole()).expect("a u32 default");
    Params {
        name: "default".to_string(),
        learning_rate: d(Param::LearningRate).num(),
        tau: d(Param::Tau).num(),
        gamma: d(Param::Gamma).num(),
        ent_coef: EntCoef::Fixed {
            value: d(Param::EntCoef).num(),
        },
        target_entropy: match d(Param::TargetEntropy) {
            DefaultValue::Auto => TargetEntropy::Auto,
            n => TargetEntropy::Value { value: n.num() },
        },
        batch_size: count(Param::BatchSize),
        buffer_size: d(Param::BufferSize).whole(),
        learning_starts: count(Param::LearningStarts),
        train_freq: count(Param::TrainFreq),
        gradient_steps: count(Param::GradientSteps),
        hidden: match d(Param::Hidden) {
            DefaultValue::Widths(w) => w.to_vec(),
            other => panic!("not widths: {other:?}"),
        },
        n_step: count(Param::NStep),
        critic_layer_norm: matches!(d(Param::CriticLayerNorm), DefaultValue::Bool(true)),
        script: None,
        demos: count(Param::Demos),
        demo_ratio: None,
        demo_bc: None,
        scripted_starts: None,
    }
}

/// Every value of a resolved set that its key's row refuses, with the words that refuse
/// it (the checker's words for the same value in a `.kcac` file), in [`PARAMS`] order. Only
/// each value against its own row: what keys require of each other is the caller's.
pub fn refusals(p: &Params) -> Vec<(Param, String)> {
    fn check(out: &mut Vec<(Param, String)>, param: Param, x: f64, text: &str) {
        if let Some(m) = param.kind().refusal(param.key(), x, text) {
            out.push((param, m));
        }
    }
    let mut out = Vec::new();
    let o = &mut out;
    let num = |o: &mut Vec<_>, param: Param, n: &Num| check(o, param, n.value, &n.text);
    let whole = |o: &mut Vec<_>, param: Param, n: u64| check(o, param, n as f64, &n.to_string());
    num(o, Param::LearningRate, &p.learning_rate);
    num(o, Param::Tau, &p.tau);
    num(o, Param::Gamma, &p.gamma);
    match &p.ent_coef {
        EntCoef::Fixed { value } => num(o, Param::EntCoef, value),
        EntCoef::Auto { init } => {
            if let Some(m) = Param::EntCoef.init_refusal(init.value, &init.text) {
                o.push((Param::EntCoef, m));
            }
        }
    }
    if let TargetEntropy::Value { value } = &p.target_entropy {
        num(o, Param::TargetEntropy, value);
    }
    whole(o, Param::BatchSize, u64::from(p.batch_size));
    whole(o, Param::BufferSize, p.buffer_size);
    whole(o, Param::LearningStarts, u64::from(p.learning_starts));
    whole(o, Param::TrainFreq, u64::from(p.train_freq));
    whole(o, Param::GradientSteps, u64::from(p.gradient_steps));
    if p.hidden.is_empty() {
        o.push((
            Param::Hidden,
            "`hidden` lists at least one layer width".to_string(),
        ));
    }
    for &w in &p.hidden {
        whole(o, Param::Hidden, u64::from(w));
    }
    whole(o, Param::NStep, u64::from(p.n_step));
    whole(o, Param::Demos, u64::from(p.demos));
    for (param, n) in [
        (Param::DemoRatio, &p.demo_ratio),
        (Param::DemoBc, &p.demo_bc),
        (Param::ScriptedStarts, &p.scripted_starts),
    ] {
        if let Some(n) = n {
            num(o, param, n);
        }
    }
    out
}

/// A resolved value as the language writes it (`1e-5`, `auto 0.1`, `[256, 256]`, `lift`);
/// `None` where the plan leaves the key out (a lever at its default: `n_step` 1,
/// `critic_layer_norm` false, no `script`, no `demos`, ...).
pub fn value_text(p: &Params, param: Param) -> Option<String> {
    let text = |n: &Option<Num>| n.as_ref().map(|n| n.text.clone());
    match param {
        Param::LearningRate => Some(p.learning_rate.text.clone()),
        Param::Tau => Some(p.tau.text.clone()),
        Param::Gamma => Some(p.gamma.text.clone()),
        Param::EntCoef => Some(match &p.ent_coef {
            EntCoef::Fixed { value } => value.text.clone(),
            EntCoef::Auto { init } => format!("auto {}", init.text),
        }),
        Param::TargetEntropy => Some(match &p.target_entropy {
            TargetEntropy::Auto => "auto".into(),
            TargetEntropy::Value { value } => value.text.clone(),
        }),
        Param::BatchSize => Some(p.batch_size.to_string()),
        Param::BufferSize => Some(p.buffer_size.to_string()),
        Param::LearningStarts => Some(p.learning_starts.to_string()),
        Param::TrainFreq => Some(p.train_freq.to_string()),
        Param::GradientSteps => Some(p.gradient_steps.to_string()),
        Param::Hidden => Some(widths_text(&p.hidden)),
        Param::NStep => (p.n_step != 1).then(|| p.n_step.to_string()),
        Param::CriticLayerNorm => p.critic_layer_norm.then(|| "true".into()),
        Param::Script => p.script.map(|s| s.as_str().to_string()),
        Param::Demos => (p.demos > 0).then(|| p.demos.to_string()),
        Param::DemoRatio => text(&p.demo_ratio),
        Param::DemoBc => text(&p.demo_bc),
        Param::ScriptedStarts => text(&p.scripted_starts),
    }
}

/// `demo_ratio` where a set has demonstrations and does not write one.
pub fn demo_ratio_default() -> Num {
    Param::DemoRatio.spec().default.num()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_in_the_order_of_their_settings() {
        for (i, s) in PARAMS.iter().enumerate() {
            assert_eq!(s.which as usize, i, "{}", s.key);
        }
        for (i, s) in SCENE.iter().enumerate() {
            assert_eq!(s.which as usize, i, "{}", s.key);
        }
    }

    #[test]
    fn the_keys_are_the_plan_fields_in_order() {
        let v = serde_json::to_value(all_on()).unwrap();
        let fields: Vec<&str> = v
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .filter(|k| *k != "name")
            .collect();
        assert_eq!(fields, keys(&PARAMS));
        // Each value is shown exactly where the plan writes it.
        for p in [builtin_default(), all_on()] {
            let v = serde_json::to_value(&p).unwrap();
            for spec in &PARAMS {
                assert_eq!(
                    value_text(&p, spec.which).is_some(),
                    v.get(spec.key).is_some(),
                    "{}",
                    spec.key
                );
            }
        }
    }

    fn all_on() -> Params {
        Params {
            script: Some(Script::Lift),
            demos: 1,
            demo_ratio: Some(demo_ratio_default()),
            demo_bc: Some(Num::parse("1").unwrap()),
            scripted_starts: Some(Num::parse("0.5").unwrap()),
            n_step: 2,
            critic_layer_norm: true,
            ..builtin_default()
        }
    }

    #[test]
    fn ranges_in_words() {
        assert_eq!(
            Param::Tau.kind().refusal("tau", 0.0, "0").as_deref(),
            Some("`tau` must be in (0, 1], found 0")
        );
        assert_eq!(
            Param::Gamma.refusal(1.0).as_deref(),
            Some("`gamma` must be in (0, 1), found 1")
        );
        assert_eq!(Param::Gamma.refusal(0.99), None);
        assert_eq!(
            Param::LearningRate.refusal(0.0).as_deref(),
            Some("`learning_rate` must be greater than 0, found 0")
        );
        assert_eq!(
            Param::BatchSize.kind().refusal("batch_size", 0.5, "0.5"),
            Some("`batch_size` must be a whole number ≥ 1, found 0.5".into())
        );
        assert_eq!(
            Param::NStep.refusal(1001.0).as_deref(),
            Some("`n_step` must be a whole number in 1..=1000, found 1001")
        );
        assert!(Param::DemoBc.refusal(f64::INFINITY).is_some());
        assert!(Param::TargetEntropy.refusal(f64::NAN).is_some());
        assert_eq!(Param::TargetEntropy.refusal(-9.0), None);
        assert_eq!(Param::Tau.kind().notation(), "(0, 1]");
        assert_eq!(Param::LearningRate.kind().notation(), "> 0");
        assert_eq!(Param::Hidden.kind().notation(), "non-empty, each 1..=65536");
        assert_eq!(or_list(&Script::NAMES), "grasp, lift or stack");
    }

    /// docs/language.md's tables of params keys and scene settings: the same keys in the
    /// same order, each with this table's range and default.
    #[test]
    fn the_reference_tables_are_this_table() {
        let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/language.md"))
            .expect("docs/language.md");
        fn section<'d>(doc: &'d str, heading: &str) -> &'d str {
            let start = doc.find(heading).unwrap_or_else(|| panic!("no {heading}"));
            let rest = &doc[start + heading.len()..];
            &rest[..rest.find("\n## ").unwrap_or(rest.len())]
        }
        fn rows<K>(text: &str, table: &[Spec<K>], what: &str) {
            let documented: Vec<(String, String, String)> = text
                .lines()
                .filter(|l| l.starts_with("| `"))
                .filter_map(|l| {
                    let cells: Vec<&str> = l.trim_matches('|').split(" | ").collect();
                    let key = cells[0].trim().trim_matches('`');
                    if !table.iter().any(|s| s.key == key) {
                        return None;
                    }
                    let n = cells.len();
                    assert!(n >= 4, "{l}");
                    Some((
                        key.to_string(),
                        cells[n - 2].trim().to_string(),
                        cells[n - 1].trim().to_string(),
                    ))
                })
                .collect();
            let want: Vec<(String, String, String)> = table
                .iter()
                .map(|s| (s.key.to_string(), s.kind.notation(), s.default.text()))
                .collect();
            assert_eq!(
                documented, want,
                "docs/language.md's {what} table (key, range, default)"
            );
        }
        rows(section(&doc, "\n## Params\n"), &PARAMS, "params");
        rows(section(&doc, "\n## Scene\n"), &SCENE, "scene");
    }
}
