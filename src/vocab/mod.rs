//! The words every phase after `syntax` shares: how a stage ends and what it reports
//! (`Transition`, `Metric`, `Cmp`, `Reduce`), learning parameters (`Params`, `EntCoef`,
//! `TargetEntropy`) and the one table of params and scene keys with their kinds, ranges
//! and defaults ([`keys`]), the action modes ([`ActionMode`]), what crosses a stage boundary
//! (`Transfer`), evaluation, and a stage with its provenance. A leaf: it imports nothing of the pipeline, so `check`, `analysis`,
//! `plan`, `run` and `report` can all name these without importing one another.
//!
//! Serialisation is the plan's (`docs/plan.md`): these types are written into plans as they
//! are; the hand-written `Deserialize` impls that keep written numbers live in `plan::tagged`.

use crate::num::Num;
use serde::{Deserialize, Serialize};

mod action;
pub mod keys;

pub use action::{ActionMode, JOINT_DELTA_RATE, TIP_SPEED};

/// A placement's `yaw` is a turn about z of at most this many degrees (a cube repeats every
/// 90°, so 45 already gives every orientation); the checker, plan loading and the task
/// environment all hold to `0..=MAX_YAW_DEG`.
pub const MAX_YAW_DEG: f64 = 180.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reduce {
    /// The value at the episode's last step (the paper's fractional success).
    Last,
    Mean,
    Max,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    pub task: String,
    pub transition: Transition,
    /// Upper bound of this stage's episodes (= episodes for a fixed-length stage).
    pub max_episodes: u32,
    /// `max_episodes × episode_steps` of the task.
    pub max_steps: u64,
    pub params: Params,
    /// What crosses into this stage from the previous one (ignored for the first stage).
    pub transfer: Transfer,
    pub provenance: Vec<Provenance>,
}

/// When a stage ends. Checked at episode ends.
/// (`Deserialize`: by hand in `plan::tagged`, keeping written numbers.)
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Transition {
    /// After exactly this many episodes.
    Episodes { episodes: u32 },
    /// When the mean of `metric` over the last `window` episodes satisfies `cmp threshold`
    /// (never before `window` episodes), or after `at_most` episodes.
    Metric {
        metric: Metric,
        cmp: Cmp,
        threshold: Num,
        window: u32,
        at_most: u32,
    },
}

impl Transition {
    /// A stage's length in words, the one wording `explain`, the editor's hover and the
    /// report use: `120 episodes`, or `until success >= 0.8 over 10, at most 500 episodes`.
    pub fn describe(&self) -> String {
        match self {
            Transition::Episodes { episodes } => format!("{episodes} episodes"),
            Transition::Metric {
                metric,
                cmp,
                threshold,
                window,
                at_most,
            } => format!(
                "until {} {} {} over {window}, at most {at_most} episodes",
                metric.as_str(),
                cmp.symbol(),
                threshold.text
            ),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// The task's success metric (reduced per episode).
    Success,
    /// The episode return.
    Return,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cmp {
    Ge,
    Gt,
    Le,
    Lt,
}

impl Metric {
    /// The name as the language writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            Metric::Success => "success",
            Metric::Return => "return",
        }
    }
}

impl Cmp {
    /// The operator as the language writes it.
    pub fn symbol(self) -> &'static str {
        match self {
            Cmp::Ge => ">=",
            Cmp::Gt => ">",
            Cmp::Le => "<=",
            Cmp::Lt => "<",
        }
    }
}

/// Fully resolved SAC parameters of one stage (defaults filled in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The `params` set these came from, or `default` for the built-in defaults.
    pub name: String,
    pub learning_rate: Num,
    pub tau: Num,
    pub gamma: Num,
    pub ent_coef: EntCoef,
    pub target_entropy: TargetEntropy,
    pub batch_size: u32,
    pub buffer_size: u64,
    pub learning_starts: u32,
    pub train_freq: u32,
    pub gradient_steps: u32,
    /// Hidden layer widths of the actor and of each critic.
    pub hidden: Vec<u32>,
    /// Steps summed into each stored transition (n-step returns); absent means 1.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub n_step: u32,
    /// LayerNorm after each hidden layer of the critics (RLPD); absent means off.
    #[serde(default, skip_serializing_if = "is_false")]
    pub critic_layer_norm: bool,
    /// The scripted job that `demos` and `scripted_starts` come from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub script: Option<Script>,
    /// Episodes of the scripted job, in the learner's action space, put into a
    /// demonstration buffer when the stage starts; absent means none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub demos: u32,
    /// The share of every batch drawn from the demonstrations (present with `demos`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demo_ratio: Option<Num>,
    /// The weight of a behaviour-cloning term on the demonstrations in the actor's loss
    /// (Nair et al. 2018); absent means none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demo_bc: Option<Num>,
    /// The share of training episodes that begin at a random step along an episode of the
    /// scripted job instead of at the reset state; absent means none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scripted_starts: Option<Num>,
}

fn one() -> u32 {
    1
}

fn is_one(n: &u32) -> bool {
    *n == 1
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// A scripted controller's job (the simulator's `ScriptGoal`, named as the language and the
/// plan write it; kept here so that plans do not carry a simulator type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Script {
    /// Close the pinch around block_2 and hold it where it lies.
    Grasp,
    /// Grasp block_2 and lift it to goal_2.
    Lift,
    /// Grasp block_2, put it on block_1 and let go.
    Stack,
}

impl Script {
    pub const ALL: [Script; 3] = [Script::Grasp, Script::Lift, Script::Stack];

    /// The names of [`Script::ALL`], in order.
    pub const NAMES: [&'static str; 3] = [
        Script::ALL[0].as_str(),
        Script::ALL[1].as_str(),
        Script::ALL[2].as_str(),
    ];

    pub const fn as_str(self) -> &'static str {
        match self {
            Script::Grasp => "grasp",
            Script::Lift => "lift",
            Script::Stack => "stack",
        }
    }

    pub fn from_name(name: &str) -> Option<Script> {
        Script::ALL.into_iter().find(|s| s.as_str() == name)
    }
}

/// (`Deserialize`: by hand in `plan::tagged`, keeping written numbers.)
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum EntCoef {
    Fixed {
        value: Num,
    },
    /// Learned, starting from `init`.
    Auto {
        init: Num,
    },
}

/// (`Deserialize`: by hand in `plan::tagged`, keeping written numbers.)
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum TargetEntropy {
    /// −dim(action).
    Auto,
    Value {
        value: Num,
    },
}

/// What crosses a stage boundary. The default: weights only (fresh optimizer moments, the
/// new parameters, an empty replay buffer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transfer {
    /// Actor, critics and target critics.
    pub weights: bool,
    /// The entropy coefficient (learned α).
    pub alpha: bool,
    /// Adam moments.
    pub optimizer: bool,
    /// The replay buffer's contents.
    pub buffer: bool,
}

impl Default for Transfer {
    fn default() -> Self {
        Transfer {
            weights: true,
            alpha: false,
            optimizer: false,
            buffer: false,
        }
    }
}

/// Why a stage's value is what it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// `length`, `params`, or `at_most` (the cap of an `until` stage written without one,
    /// taken from the rules).
    pub field: String,
    pub origin: Origin,
    /// For `params`: the keys the set did not write, filled from the built-in default (in
    /// [`Params`] field order). Empty (and omitted) otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub filled_from_default: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Origin {
    /// Written in the curriculum at this source line.
    Explicit {
        line: u32,
        /// The file it was written in, when not the plan's root file (an import).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        file: Option<String>,
    },
    /// The curriculum's `default` (its line) or the built-in default (no line).
    Default {
        line: Option<u32>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        file: Option<String>,
    },
    /// Derived by a rule arm from the similarity of two consecutive tasks.
    Derived {
        rules: String,
        /// The arm as written.
        arm: String,
        /// The arm's line.
        line: u32,
        from: String,
        to: String,
        similarity: f64,
        /// The file the rules were written in, when not the plan's root file.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        file: Option<String>,
        /// The arm's `///` comment (for fitted rules: the evidence behind the arm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        doc: Option<String>,
    },
}

/// Periodic deterministic evaluation (the policy mean, no learning).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evaluation {
    /// Evaluate after every this many training episodes (0 = never).
    pub every_episodes: u32,
    /// Episodes per evaluation.
    pub episodes: u32,
}

/// How two tasks are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SimilarityMetric {
    /// Cosine of the binary presence vectors: the paper's Eq. (7). The default.
    #[default]
    Cosine,
    /// Cosine of the vectors of |weight| (the largest |total weight| over the branches).
    WeightedCosine,
    /// |A ∩ B| / |A ∪ B| of the sets of present components.
    Jaccard,
}

impl SimilarityMetric {
    pub const ALL: [SimilarityMetric; 3] = [
        SimilarityMetric::Cosine,
        SimilarityMetric::WeightedCosine,
        SimilarityMetric::Jaccard,
    ];

    /// The name used in `.kcac` files, on the command line and in plans.
    pub const fn name(self) -> &'static str {
        match self {
            SimilarityMetric::Cosine => "cosine",
            SimilarityMetric::WeightedCosine => "weighted_cosine",
            SimilarityMetric::Jaccard => "jaccard",
        }
    }

    pub fn from_name(name: &str) -> Option<SimilarityMetric> {
        SimilarityMetric::ALL.into_iter().find(|m| m.name() == name)
    }
}

impl std::fmt::Display for SimilarityMetric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
