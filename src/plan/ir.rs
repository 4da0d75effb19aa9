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
pub use crate::vocab::ActionMode;
pub use crate::vocab::{
    Cmp, EntCoef, Evaluation, Metric, Origin, Params, Provenance, Reduce, Script, Stage,
    TargetEntropy, Transfer, Transition,
};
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
    /// Uniform random turn about z in [-yaw_deg, yaw_deg] degrees, drawn from the episode's
    /// seed after the offset; absent means no turn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<Num>,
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Similarity {
    /// `cosine` (binary presence, the paper's Eq. 7), `weighted_cosine` or `jaccard`.
    pub metric: String,
    pub tasks: Vec<String>,
    pub matrix: Vec<Vec<f64>>,
}
