//! The checked model: one root file and its imports after resolution, types and range
//! checks. Everything here is valid (a [`Program`] exists only when there were no errors),
//! resolved (names refer to declarations that exist, `extends` is applied) and lowered
//! where the plan needs it (expressions are [`reward::Expr`], rewards are
//! [`reward::RewardItem`]). This is the one model of a curriculum: `analysis` (similarity,
//! M, G), `plan` (building `plan::Plan`), `sweep` and the CLI all read these types; tests and
//! benchmarks build them by hand ([`Loc::line`]).
//!
//! Declaration order is kept everywhere: a file's imports (depth-first, in `import` order)
//! come before its own declarations, and each file's declarations are in source order. Every declaration carries
//! a [`Loc`] (file, span, 1-based line) for provenance and for errors found later.

use super::diagnostic::SourceFile;
use crate::num::Num;
use crate::reward::{self, Entity};
use crate::syntax::Span;
/// The shared vocabulary where the model means exactly the same.
pub use crate::vocab::keys::builtin_default;
pub use crate::vocab::{
    ActionMode, Cmp, EntCoef, Evaluation, Metric, Params, Reduce, Script, SimilarityMetric,
    TargetEntropy, Transfer,
};
use std::path::PathBuf;
use std::sync::Arc;

/// Where a declaration or setting was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Loc {
    /// Index into [`Program::files`] (0 = the root file).
    pub file: usize,
    pub span: Span,
    /// 1-based line of `span.start`.
    pub line: u32,
}

impl Loc {
    /// A position known only by its line in the root file (hand-built models, tests).
    pub fn line(line: u32) -> Loc {
        Loc {
            file: 0,
            span: Span::default(),
            line,
        }
    }
}

/// A name written at a place (`rules paper`, `default lr_1e4`, `with lr_1e5`).
#[derive(Debug, Clone, PartialEq)]
pub struct Named {
    pub name: String,
    pub loc: Loc,
}

/// A checked root file with everything it imports.
#[derive(Debug, Clone)]
pub struct Program {
    /// The root file as given.
    pub root: PathBuf,
    /// Every file in load order: the root first, then imports depth-first in the order
    /// their `import` lines appear (each file once).
    pub files: Vec<Arc<SourceFile>>,
    pub scene: Scene,
    pub components: Vec<Component>,
    pub tasks: Vec<Task>,
    pub params: Vec<ParamSet>,
    pub rules: Vec<Rules>,
    pub curricula: Vec<Curriculum>,
    pub generates: Vec<Generate>,
    /// `sweep` blocks (docs/sweeps.md).
    pub sweeps: Vec<Sweep>,
}

impl Program {
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }
    pub fn task(&self, name: &str) -> Option<&Task> {
        self.tasks.iter().find(|t| t.name == name)
    }
    pub fn params_set(&self, name: &str) -> Option<&ParamSet> {
        self.params.iter().find(|p| p.name == name)
    }
    pub fn rules_named(&self, name: &str) -> Option<&Rules> {
        self.rules.iter().find(|r| r.name == name)
    }
    pub fn curriculum(&self, name: &str) -> Option<&Curriculum> {
        self.curricula.iter().find(|c| c.name == name)
    }
    pub fn generate(&self, name: &str) -> Option<&Generate> {
        self.generates.iter().find(|g| g.name == name)
    }
    pub fn sweep(&self, name: &str) -> Option<&Sweep> {
        self.sweeps.iter().find(|s| s.name == name)
    }
    /// The file a [`Loc`] points into.
    pub fn file_of(&self, loc: Loc) -> &Arc<SourceFile> {
        &self.files[loc.file]
    }
}

/// Physics and control timing (`scene { physics_hz 250, skip_frame 3 }`).
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Physics steps per second (default 250, the benchmark's).
    pub physics_hz: u32,
    /// Physics steps per control step (default 3, the benchmark baselines': 83.3 Hz).
    pub skip_frame: u32,
    /// What the policy's actions command (default: the benchmark's joint positions).
    pub action: ActionMode,
    /// `action_rate` as written (a delta mode's largest change per second).
    pub action_rate: Option<Num>,
    /// Where the `scene` block was written; `None` when the defaults apply.
    pub loc: Option<Loc>,
}

impl Default for Scene {
    fn default() -> Scene {
        Scene {
            physics_hz: 250,
            skip_frame: 3,
            action: ActionMode::JointPositions,
            action_rate: None,
            loc: None,
        }
    }
}

impl Scene {
    /// The delta mode's rate, written or its default; `None` for the absolute modes.
    pub fn action_rate(&self) -> Option<Num> {
        let default = self.action.default_rate()?;
        Some(self.action_rate.clone().unwrap_or_else(|| Num {
            value: default,
            text: default.to_string(),
        }))
    }

    /// Seconds per control step.
    pub fn control_dt(&self) -> f64 {
        self.skip_frame as f64 / self.physics_hz as f64
    }
}

/// The type of a checked expression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Type {
    Scalar,
    Bool,
    Vec3,
    /// The 3×3 fingertip matrix.
    Tips,
    /// A 9-vector of joint angles or velocities.
    Joints,
}

impl Type {
    pub fn name(self) -> &'static str {
        match self {
            Type::Scalar => "Scalar",
            Type::Bool => "Bool",
            Type::Vec3 => "Vec3",
            Type::Tips => "Tips",
            Type::Joints => "Joints",
        }
    }
}

/// `component name = expr`. Components are always Scalar.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub name: String,
    pub doc: Option<String>,
    pub ty: Type,
    /// Lowered; references to other components are inlined.
    pub expr: reward::Expr,
    pub loc: Loc,
}

/// A task with `extends` applied: every field is its effective value.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub name: String,
    pub doc: Option<String>,
    /// The parent task, if declared with `extends`.
    pub extends: Option<String>,
    /// Effective placements: the parent's, with an entity's entry replaced in place by the
    /// child's placement of the same entity, then the child's new ones in written order.
    pub placements: Vec<Placement>,
    /// The reward (the child's if it writes one, else the parent's). Negated gates are
    /// lowered by negating the weights inside them.
    pub reward: Vec<reward::RewardItem>,
    pub reward_loc: Loc,
    pub success: Success,
    pub episode: Episode,
    /// The task's name in its declaration.
    pub loc: Loc,
}

impl Task {
    /// Names of the components the reward uses with a non-zero weight in any branch, in
    /// first-use order.
    pub fn used_components(&self) -> Vec<&str> {
        fn walk<'a>(items: &'a [reward::RewardItem], out: &mut Vec<&'a str>) {
            for item in items {
                match item {
                    reward::RewardItem::Term { weight, component } => {
                        if weight.value != 0.0 && !out.contains(&component.as_str()) {
                            out.push(component);
                        }
                    }
                    reward::RewardItem::Gate {
                        then, otherwise, ..
                    } => {
                        walk(then, out);
                        walk(otherwise, out);
                    }
                }
            }
        }
        let mut out = Vec::new();
        walk(&self.reward, &mut out);
        out
    }
}

/// `block_2 = [0.01, 0.08, 0.0325] jitter 0.02`.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    pub entity: Entity,
    /// A Vec3 expression (see `plan::Placement` for how it is evaluated).
    pub position: reward::Expr,
    /// Radius (m) of the x-y disk of the per-episode random offset.
    pub jitter: Option<Num>,
    /// Largest per-episode random turn about z (degrees; uniform in [-yaw, yaw]).
    pub yaw: Option<Num>,
    pub loc: Loc,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Success {
    /// Scalar; a component named here is inlined.
    pub expr: reward::Expr,
    pub reduce: Reduce,
    /// Default 0.9 (the benchmark's).
    pub solved_above: Num,
    pub loc: Loc,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EpisodeUnit {
    Seconds,
    Steps,
}

/// `episode 20 s` (the default, the benchmark's) or `episode 1666 steps`.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    pub length: Num,
    pub unit: EpisodeUnit,
    /// `None` when the default applies.
    pub loc: Option<Loc>,
}

impl Episode {
    /// Control steps per episode under `scene`: seconds become `int(seconds / dt)` as the
    /// benchmark computes it (20 s at dt 0.012 → 1666), except that a product that is an
    /// integer up to rounding noise counts as that integer (12 s → 1000, not 999).
    pub fn control_steps(&self, scene: &Scene) -> u64 {
        match self.unit {
            EpisodeUnit::Steps => self.length.value as u64,
            EpisodeUnit::Seconds => seconds_to_steps(self.length.value, scene),
        }
    }
}

/// See [`Episode::control_steps`].
fn seconds_to_steps(seconds: f64, scene: &Scene) -> u64 {
    let exact = seconds * f64::from(scene.physics_hz) / f64::from(scene.skip_frame);
    let nearest = exact.round();
    if (exact - nearest).abs() <= 1e-9 * nearest.max(1.0) {
        nearest as u64
    } else {
        exact.floor() as u64
    }
}

/// `params name { ... }`: only the keys written are set; [`ParamSet::resolve`] fills the
/// rest from [`builtin_default`] (the defaults of the key table, `vocab::keys`). `ent_coef auto` without a start value is stored as
/// Stable-Baselines' start, 1.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParamSet {
    pub name: String,
    pub doc: Option<String>,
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
    pub critic_layer_norm: Option<bool>,
    pub script: Option<Script>,
    pub demos: Option<u32>,
    pub demo_ratio: Option<Num>,
    pub demo_bc: Option<Num>,
    pub scripted_starts: Option<Num>,
    /// Each written key with where it was written, in source order.
    pub keys: Vec<(String, Loc)>,
    pub loc: Loc,
}

impl ParamSet {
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
            critic_layer_norm: self.critic_layer_norm.unwrap_or(false),
            script: self.script,
            demos: self.demos.unwrap_or(0),
            // RLPD's symmetric sampling unless written; recorded only where there are demos.
            demo_ratio: match (self.demos.unwrap_or(0), &self.demo_ratio) {
                (0, _) => None,
                (_, Some(r)) => Some(r.clone()),
                (_, None) => Some(crate::vocab::keys::demo_ratio_default()),
            },
            demo_bc: self.demo_bc.clone().filter(|b| b.value > 0.0),
            scripted_starts: self.scripted_starts.clone().filter(|s| s.value > 0.0),
        };
        (params, filled)
    }
}

/// One end of a rule arm's similarity interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    pub value: Num,
    pub inclusive: bool,
}

/// Similarities this close to a bound count as equal to it, so that a weighted cosine that
/// comes out at 0.6499999999999999 still fires the `>= 0.65` arm. Binary cosine needs no
/// help (see `analysis::similarity::TaskVectors::sim`); this only absorbs summation noise.
pub const BOUND_TOLERANCE: f64 = 1e-9;

/// `rules name { ... }`: the paper's M as arms over similarity in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct Rules {
    pub name: String,
    pub doc: Option<String>,
    /// The similarity measure the arms are written against (cosine unless stated).
    pub metric: SimilarityMetric,
    /// Arms in written order; together they cover [0, 1] exactly once.
    pub arms: Vec<RuleArm>,
    pub loc: Loc,
}

impl Rules {
    /// The index of the first arm whose interval holds `similarity`.
    pub fn arm_for(&self, similarity: f64) -> Option<usize> {
        self.arms.iter().position(|a| a.contains(similarity))
    }

    /// The shortest stage any arm gives (a lower bound on any derived pre-training stage).
    pub fn min_after(&self) -> Option<u32> {
        self.arms.iter().filter_map(|a| a.after_episodes).min()
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct RuleArm {
    /// Lower end; `similarity < x` has `lo = 0` inclusive.
    pub lo: Bound,
    /// Upper end; `similarity >= x` has `hi = 1` inclusive.
    pub hi: Bound,
    /// `after N episodes`: the length of the stage the arm fires for.
    pub after_episodes: Option<u32>,
    /// `next P`: the params set of the following stage.
    pub next: Option<String>,
    /// The arm as written, on one line (`similarity < 0.45 => after 60 episodes, next lr_1e4`).
    pub text: String,
    /// The arm's `///` comment (e.g. the evidence of `kcacc rules fit`).
    pub doc: Option<String>,
    pub loc: Loc,
}

impl RuleArm {
    /// Whether `s` lies in the arm's interval ([`BOUND_TOLERANCE`] at the ends).
    pub fn contains(&self, s: f64) -> bool {
        let side = |b: &Bound, inside: bool| {
            if (s - b.value.value).abs() <= BOUND_TOLERANCE {
                b.inclusive
            } else {
                inside
            }
        };
        side(&self.lo, s > self.lo.value.value) && side(&self.hi, s < self.hi.value.value)
    }
}

/// A stage's own length, when written.
#[derive(Debug, Clone, PartialEq)]
pub enum Length {
    /// `for N episodes`.
    Episodes { episodes: u32, loc: Loc },
    /// `until M >= x over K episodes[, at most N episodes]`: the mean of the last K
    /// episodes, checked at episode ends, never before K episodes.
    Until {
        metric: Metric,
        cmp: Cmp,
        threshold: Num,
        window: u32,
        at_most: Option<u32>,
        loc: Loc,
    },
}

impl Length {
    pub fn loc(&self) -> Loc {
        match self {
            Length::Episodes { loc, .. } | Length::Until { loc, .. } => *loc,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    pub task: String,
    /// `None`: derived from the curriculum's rules (which the curriculum names; whether the
    /// arm that fires gives a length is the schedule's to say, `analysis::schedule`).
    pub length: Option<Length>,
    /// `with P`.
    pub with: Option<Named>,
    /// A `transfer` on the stage's own line; overrides the curriculum's.
    pub transfer: Option<Transfer>,
    pub loc: Loc,
}

/// Evaluate every 50 training episodes, 5 episodes each, when a curriculum does not say.
pub const DEFAULT_EVALUATION: Evaluation = Evaluation {
    every_episodes: 50,
    episodes: 5,
};

/// Seeds when a curriculum does not say: one run, seed 0.
pub const DEFAULT_SEEDS: [u64; 1] = [0];

#[derive(Debug, Clone, PartialEq)]
pub struct Curriculum {
    pub name: String,
    pub doc: Option<String>,
    pub rules: Option<Named>,
    /// `default P`: the params of the first stage and of stages nothing else sets.
    pub default: Option<Named>,
    /// At least one; every stage but the last has a length or the curriculum names `rules`
    /// (the schedule finds whether they give one); the last has `for N` or `until ... at most N`.
    pub stages: Vec<Stage>,
    /// `seeds 5` (0..5) or `seeds [0, 3, 7]`; [`DEFAULT_SEEDS`] when not written.
    pub seeds: Vec<u64>,
    /// Curriculum-wide transfer (a `transfer` line of its own).
    pub transfer: Option<Transfer>,
    /// `evaluate every N episodes for K episodes` (`every_episodes = 0`: `evaluate never`);
    /// [`DEFAULT_EVALUATION`] when not written.
    pub evaluation: Evaluation,
    pub loc: Loc,
}

/// `generate name { target T  from A, B  rules R  at most N stages }`, or the same request
/// made on the command line (`kcacc generate`).
#[derive(Debug, Clone, PartialEq)]
pub struct Generate {
    pub name: String,
    pub doc: Option<String>,
    pub target: String,
    /// Candidate sub-tasks; empty = every other task of the compilation.
    pub from: Vec<String>,
    /// Always set in a checked file; a command-line request may leave it to the only rules.
    pub rules: Option<String>,
    /// Stages including the target; `None`: no limit given.
    pub max_stages: Option<u32>,
    pub loc: Loc,
}

// ---------------------------------------------------------------------------------------
// Sweeps (docs/sweeps.md).

/// `sweep NAME { ... }`: a base curriculum and the axes to vary. Names are resolved and
/// every stage an axis names is a stage of the base curriculum (by position).
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub name: String,
    pub doc: Option<String>,
    /// The base curriculum every job starts from.
    pub curriculum: String,
    /// In the order written; the grid is their cartesian product, the first axis slowest.
    pub axes: Vec<SweepAxis>,
    /// `None`: the base curriculum's seeds.
    pub seeds: Option<Vec<u64>>,
    pub loc: Loc,
}

/// One axis; overridden values point their provenance at its line.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    pub kind: SweepAxisKind,
    /// The axis line.
    pub loc: Loc,
}

/// Each axis has at least one value and no value twice.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepAxisKind {
    /// `stage T for [..] episodes`: `stage` is the 0-based position in the base curriculum.
    /// Values are whole numbers; 0 passes here and is refused when the job is compiled.
    StageEpisodes {
        stage: usize,
        task: String,
        values: Vec<u32>,
    },
    /// `stage T with [..]`: params sets.
    StageParams {
        stage: usize,
        task: String,
        values: Vec<String>,
    },
    /// `rules [..]`.
    Rules { values: Vec<String> },
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(physics_hz: u32, skip_frame: u32) -> Scene {
        Scene {
            physics_hz,
            skip_frame,
            ..Scene::default()
        }
    }

    #[test]
    fn seconds_become_whole_control_steps() {
        let s = Scene::default();
        assert_eq!(seconds_to_steps(20.0, &s), 1666);
        assert_eq!(
            seconds_to_steps(12.0, &s),
            1000,
            "an integer up to rounding noise"
        );
        assert_eq!(seconds_to_steps(2.0, &s), 166);
        assert_eq!(seconds_to_steps(6.0, &scene(250, 10)), 150);
        assert_eq!(seconds_to_steps(20.0, &scene(250, 10)), 500);
        assert_eq!(seconds_to_steps(0.001, &s), 0);
    }

    fn arm(lo: (&str, bool), hi: (&str, bool)) -> RuleArm {
        let b = |(v, inclusive): (&str, bool)| Bound {
            value: Num::parse(v).unwrap(),
            inclusive,
        };
        RuleArm {
            lo: b(lo),
            hi: b(hi),
            after_episodes: None,
            next: None,
            text: String::new(),
            doc: None,
            loc: Loc::line(1),
        }
    }

    #[test]
    fn arms_are_exact_at_bounds_up_to_summation_noise() {
        let low = arm(("0", true), ("0.45", false));
        let mid = arm(("0.45", true), ("0.65", false));
        let high = arm(("0.65", true), ("1", true));
        assert!(low.contains(0.0) && low.contains(0.4499) && !low.contains(0.45));
        assert!(mid.contains(0.45) && mid.contains(0.6499) && !mid.contains(0.65));
        assert!(high.contains(0.65) && high.contains(1.0));
        // Summation noise right under a bound belongs to the bound.
        assert!(high.contains(0.65 - 1e-12) && !mid.contains(0.65 - 1e-12));
    }

    #[test]
    fn params_are_filled_from_the_builtin_default() {
        let set = ParamSet {
            name: "lr_1e5".into(),
            learning_rate: Some(Num::parse("1e-5").unwrap()),
            batch_size: Some(1024),
            ..Default::default()
        };
        let (p, filled) = set.resolve();
        assert_eq!(p.name, "lr_1e5");
        assert_eq!(p.learning_rate.text, "1e-5");
        assert_eq!(p.batch_size, 1024);
        assert_eq!(p.tau.text, "1e-3");
        assert_eq!(p.hidden, vec![256, 256]);
        assert!(!filled.contains(&"learning_rate".to_string()));
        assert_eq!(filled.len(), 9);
    }
}
