//! The checked model: one root file and its imports after resolution, types and range
//! checks. Everything here is valid (a [`Program`] exists only when there were no errors),
//! resolved (names refer to declarations that exist, `extends` is applied) and lowered
//! where the plan needs it (expressions are [`reward::Expr`], rewards are
//! [`reward::RewardItem`]). The `plan` module lowers this into `plan::Plan`; `analysis`
//! computes presence vectors and similarity from it.
//!
//! Declaration order is kept everywhere: a file's imports (depth-first, in `import` order)
//! come before its own declarations, and each file's declarations are in source order. Every declaration carries
//! a [`Loc`] (file, span, 1-based line) for provenance and for errors found later.

use super::diagnostic::SourceFile;
use crate::num::Num;
use crate::reward::{self, Entity};
use crate::syntax::Span;
/// The plan's own types where the checked model means exactly the same.
pub use crate::vocab::{Cmp, Metric, TargetEntropy};
use std::path::PathBuf;
use std::sync::Arc;

/// Where a declaration or setting was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Loc {
    /// Index into [`Program::files`].
    pub file: usize,
    pub span: Span,
    /// 1-based line of `span.start`.
    pub line: u32,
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
    pub action: crate::sim::ActionMode,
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
            action: crate::sim::ActionMode::JointPositions,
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
#[derive(Debug, Clone)]
pub struct Component {
    pub name: String,
    pub doc: Option<String>,
    pub ty: Type,
    /// Lowered; references to other components are inlined.
    pub expr: reward::Expr,
    pub loc: Loc,
}

/// A task with `extends` applied: every field is its effective value.
#[derive(Debug, Clone)]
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
#[derive(Debug, Clone)]
pub struct Placement {
    pub entity: Entity,
    /// A Vec3 expression (see `plan::Placement` for how it is evaluated).
    pub position: reward::Expr,
    /// Radius (m) of the x-y disk of the per-episode random offset.
    pub jitter: Option<Num>,
    pub loc: Loc,
}

/// How an episode's success value is reduced from the per-step values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduce {
    /// The last step's value (default; the paper's fractional success).
    Last,
    Mean,
    Max,
}

#[derive(Debug, Clone)]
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
#[derive(Debug, Clone)]
pub struct Episode {
    pub length: Num,
    pub unit: EpisodeUnit,
    /// `None` when the default applies.
    pub loc: Option<Loc>,
}

impl Episode {
    /// Control steps per episode under `scene`: seconds are converted as the benchmark
    /// does, `int(seconds / control_dt)` (20 s at 83.3 Hz = 1666), never below 1.
    pub fn steps(&self, scene: &Scene) -> u32 {
        match self.unit {
            EpisodeUnit::Steps => self.length.value as u32,
            EpisodeUnit::Seconds => {
                let steps = (self.length.value / scene.control_dt() * (1.0 + 1e-12)).floor();
                steps.clamp(1.0, u32::MAX as f64) as u32
            }
        }
    }
}

/// `ent_coef 1e-3`, `ent_coef auto`, `ent_coef auto 0.1`.
#[derive(Debug, Clone, PartialEq)]
pub enum EntCoef {
    Fixed(Num),
    /// Learned; `init` is the written start value (`None`: `auto` alone).
    Auto {
        init: Option<Num>,
    },
}

/// `params name { ... }`: only the keys written are set; the plan fills the rest.
#[derive(Debug, Clone)]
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
    /// Each written key with where it was written, in source order.
    pub keys: Vec<(String, Loc)>,
    pub loc: Loc,
}

/// One end of a rule arm's similarity interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    pub value: Num,
    pub inclusive: bool,
}

/// `rules name { ... }`: the paper's M as arms over similarity in [0, 1].
#[derive(Debug, Clone)]
pub struct Rules {
    pub name: String,
    pub doc: Option<String>,
    /// `cosine` (default), `weighted_cosine` or `jaccard`.
    pub metric: String,
    /// Arms in written order; together they cover [0, 1] exactly once.
    pub arms: Vec<RuleArm>,
    pub loc: Loc,
}

impl Rules {
    /// The arm whose interval contains `similarity` (values outside [0, 1] are clamped).
    pub fn arm_for(&self, similarity: f64) -> Option<&RuleArm> {
        let s = similarity.clamp(0.0, 1.0);
        self.arms.iter().find(|a| a.contains(s))
    }
}

#[derive(Debug, Clone)]
pub struct RuleArm {
    /// Lower end; `similarity < x` has `lo = 0` inclusive.
    pub lo: Bound,
    /// Upper end; `similarity >= x` has `hi = 1` inclusive.
    pub hi: Bound,
    /// `after N episodes`: the length of the stage the arm fires for.
    pub after_episodes: Option<u32>,
    /// `next P`: the params set of the following stage.
    pub next: Option<String>,
    /// The arm as written (`similarity < 0.45 => after 60 episodes, next lr_1e4`).
    pub text: String,
    /// The arm's `///` comment (e.g. the evidence of `kcacc rules fit`).
    pub doc: Option<String>,
    pub loc: Loc,
}

impl RuleArm {
    pub fn contains(&self, s: f64) -> bool {
        let above = if self.lo.inclusive {
            s >= self.lo.value.value
        } else {
            s > self.lo.value.value
        };
        let below = if self.hi.inclusive {
            s <= self.hi.value.value
        } else {
            s < self.hi.value.value
        };
        above && below
    }
}

/// A stage's own length, when written.
#[derive(Debug, Clone)]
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

/// What crosses into a stage from the previous one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transfer {
    pub weights: bool,
    pub alpha: bool,
    pub optimizer: bool,
    pub buffer: bool,
    pub loc: Loc,
}

#[derive(Debug, Clone)]
pub struct Stage {
    pub task: String,
    /// `None`: derived from the curriculum's rules (checked to be possible).
    pub length: Option<Length>,
    /// `with P`.
    pub with: Option<String>,
    /// A `transfer` on the stage's own line; overrides the curriculum's.
    pub transfer: Option<Transfer>,
    pub loc: Loc,
}

/// `seeds 5` (0..5) or `seeds [0, 3, 7]`.
#[derive(Debug, Clone)]
pub struct Seeds {
    pub values: Vec<u64>,
    pub loc: Loc,
}

/// `evaluate every N episodes for K episodes` (`every_episodes = 0`: `evaluate never`).
#[derive(Debug, Clone, Copy)]
pub struct Evaluation {
    pub every_episodes: u32,
    pub episodes: u32,
    pub loc: Loc,
}

#[derive(Debug, Clone)]
pub struct Curriculum {
    pub name: String,
    pub doc: Option<String>,
    pub rules: Option<String>,
    /// `default P`: the params of the first stage and of stages nothing else sets.
    pub default: Option<String>,
    /// At least one; every stage but the last has a length or can derive one from `rules`;
    /// the last has `for N` or `until ... at most N`.
    pub stages: Vec<Stage>,
    pub seeds: Option<Seeds>,
    /// Curriculum-wide transfer (a `transfer` line of its own).
    pub transfer: Option<Transfer>,
    pub evaluation: Option<Evaluation>,
    pub loc: Loc,
}

/// `generate name { target T  from A, B  rules R  at most N stages }`.
#[derive(Debug, Clone)]
pub struct Generate {
    pub name: String,
    pub doc: Option<String>,
    pub target: String,
    pub from: Vec<String>,
    pub rules: String,
    /// Stages including the target; `None`: no limit given.
    pub max_stages: Option<u32>,
    pub loc: Loc,
}

// ---------------------------------------------------------------------------------------
// Sweeps (docs/sweeps.md).

/// `sweep NAME { ... }`: a base curriculum and the axes to vary. Names are resolved and
/// every stage an axis names is a stage of the base curriculum (by position).
#[derive(Debug, Clone)]
pub struct Sweep {
    pub name: String,
    pub doc: Option<String>,
    pub curriculum: String,
    /// In the order written.
    pub axes: Vec<SweepAxis>,
    /// `None`: the base curriculum's seeds.
    pub seeds: Option<Seeds>,
    pub loc: Loc,
}

#[derive(Debug, Clone)]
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
