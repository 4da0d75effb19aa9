//! The plan: the versioned JSON contract between the compiler and the runner.
//!
//! Everything `run` needs is here, resolved: reward programs, scene settings, stage lengths,
//! transitions, learning parameters, transfer policy, seeds. Field order is serialisation
//! order, maps are avoided (Vec of named items) so the JSON is byte-stable, and numbers that
//! came from the source keep their written text ([`Num`]).
//!
//! Adding a field is fine (bump nothing if it has a serde default); renaming or removing one
//! is a schema change: bump [`PLAN_VERSION`].

use crate::num::Num;
use crate::reward::{Entity, Expr, RewardItem};
pub use crate::sim::ActionMode;
use serde::{Deserialize, Serialize};

/// The schema version this build writes and the newest it reads.
pub const PLAN_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Schema version; first key of the file.
    pub kcac_plan: u32,
    pub source: Source,
    /// The curriculum this plan runs; `""` in a plan of every task and no stages (a file
    /// without curricula, for `kcacc sim`).
    pub curriculum: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub doc: Option<String>,
    pub scene: Scene,
    /// Every component used by a task in the compilation, in declaration order.
    pub basis: Vec<String>,
    /// The components' compiled expressions, in basis order.
    pub components: Vec<Component>,
    /// The tasks the stages use (and any others in the compilation), in declaration order.
    pub tasks: Vec<Task>,
    pub similarity: Similarity,
    pub stages: Vec<Stage>,
    pub seeds: Vec<u64>,
    pub evaluation: Evaluation,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Source {
    /// The root file, as given on the command line (relative paths stay relative).
    pub file: String,
    /// SHA-256 (hex) of the root file and every imported file, concatenated in load order.
    pub sha256: String,
}

/// Physics and control timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Physics steps per second (the benchmark: 250).
    pub physics_hz: u32,
    /// Physics steps per control step (the benchmark's baselines: 3, i.e. 83.3 Hz).
    pub skip_frame: u32,
    /// Seconds per control step = skip_frame / physics_hz.
    pub control_dt: f64,
    /// What the policy's actions command; absent means the benchmark's `joint_positions`.
    #[serde(default, skip_serializing_if = "ActionMode::is_default")]
    pub action: ActionMode,
    /// A delta mode's largest change per second (rad/s for `joint_deltas`, m/s for
    /// `tip_deltas`), resolved; absent for the absolute modes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_rate: Option<Num>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub doc: Option<String>,
    pub expr: Expr,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub doc: Option<String>,
    /// One entry per basis component: 1 where the reward gives it a non-zero weight.
    pub presence: Vec<u8>,
    /// Scene set-up at reset, applied in order (see [`Placement`]).
    pub placements: Vec<Placement>,
    pub reward: Vec<RewardItem>,
    /// Multiplies the step reward (the benchmark scales rewards by control_dt).
    pub reward_scale: f64,
    pub success: Success,
    /// Control steps per episode.
    pub episode_steps: u32,
}

/// Where an entity is put at reset. Blocks are placed first, then goals, each in the order
/// listed; `position` is evaluated with `now` and `init` both equal to the layout so far
/// (the benchmark's default stacking layout, updated by earlier placements), so
/// `goal_2 = init(block_2) + [0, 0, 0.065]` sees block_2 where it was just put.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    pub entity: Entity,
    pub position: Expr,
    /// Uniform random offset in a disk of this radius (m) in x-y, drawn from the episode's
    /// seed; absent means exactly `position`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jitter_xy: Option<Num>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Success {
    /// Evaluated every control step.
    pub expr: Expr,
    /// How an episode's success metric is reduced from the per-step values.
    pub reduce: Reduce,
    /// Above this an episode counts as solved (the benchmark: 0.9).
    pub solved_above: Num,
}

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
pub struct Similarity {
    /// `cosine` (binary presence, the paper's Eq. 7), `weighted_cosine` or `jaccard`.
    pub metric: String,
    pub tasks: Vec<String>,
    pub matrix: Vec<Vec<f64>>,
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
}

fn one() -> u32 {
    1
}

fn is_one(n: &u32) -> bool {
    *n == 1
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
