//! The compiled expression IR of components, gates and success metrics, and its evaluator.
//!
//! The compiler lowers checked `.kcac` expressions into [`Expr`]; the plan carries them; the
//! runner evaluates them every control step on an [`Observables`] snapshot produced by the
//! simulator. Evaluation allocates nothing: values are small `Copy` enums on the stack.

mod eval;
mod observables;

pub use eval::{EvalError, Frames, RewardProgram, Value};
pub use observables::{aabb_half_extents, overlap_fraction, BlockState, GoalState, Observables};

use crate::num::Num;
use serde::{Deserialize, Serialize};

/// Things in the scene an expression can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Entity {
    // Named as the language names them (snake_case alone would give `block1`).
    #[serde(rename = "block_1")]
    Block1,
    #[serde(rename = "block_2")]
    Block2,
    #[serde(rename = "goal_1")]
    Goal1,
    #[serde(rename = "goal_2")]
    Goal2,
    /// The three fingertip positions, a 3×3 matrix (one row per tip).
    Tips,
    /// The nine joint angles (rad).
    JointPos,
    /// The nine joint velocities (rad/s).
    JointVel,
    /// Seconds since the episode started.
    Time,
}

impl Entity {
    pub const ALL: [Entity; 8] = [
        Entity::Block1,
        Entity::Block2,
        Entity::Goal1,
        Entity::Goal2,
        Entity::Tips,
        Entity::JointPos,
        Entity::JointVel,
        Entity::Time,
    ];

    /// The name a `.kcac` file uses.
    pub fn name(self) -> &'static str {
        match self {
            Entity::Block1 => "block_1",
            Entity::Block2 => "block_2",
            Entity::Goal1 => "goal_1",
            Entity::Goal2 => "goal_2",
            Entity::Tips => "tips",
            Entity::JointPos => "joint_pos",
            Entity::JointVel => "joint_vel",
            Entity::Time => "time",
        }
    }

    pub fn from_name(name: &str) -> Option<Entity> {
        Entity::ALL.into_iter().find(|e| e.name() == name)
    }

    pub fn is_block(self) -> bool {
        matches!(self, Entity::Block1 | Entity::Block2)
    }

    pub fn is_goal(self) -> bool {
        matches!(self, Entity::Goal1 | Entity::Goal2)
    }
}

/// `.x`, `.y`, `.z` of a Vec3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    X,
    Y,
    Z,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnaryOp {
    Neg,
    Not,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

/// The typed built-in functions of the language (see `docs/language.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Builtin {
    /// Euclidean distance of two Vec3; Frobenius norm of (tips − point) for `tips`.
    Dist,
    /// Like `dist` on the x and y coordinates only.
    DistXy,
    /// Value now minus value at the previous control step; 0 at the first step.
    Delta,
    /// Value at reset.
    Init,
    /// Overlap volume of the axis-aligned boxes of a block and a goal over the goal's volume.
    Overlap,
    Abs,
    Min,
    Max,
    /// `clamp(x, lo, hi)`.
    Clamp,
    /// Euclidean norm of a vector (Vec3, tips as 9 values, joint vectors).
    Norm,
    /// `force(block)`: the contact force (N) each fingertip presses on the block with, a
    /// Vec3 with one entry per finger (x: finger 0, y: finger 1, z: finger 2).
    Force,
    /// `grasped(block, newtons)`: at least two fingertips press on the block with at least
    /// `newtons` each, from opposite sides (their force directions more than 120° apart).
    Grasped,
    /// `contact(a, b)`: the contact force block `a` exerts on block `b` (N, a Vec3 in the
    /// world frame, pointing into `b`; zero where they do not touch).
    Contact,
}

impl Builtin {
    /// How many arguments the function takes (one definition for the checker, the plan
    /// loader and the evaluator).
    pub fn arity(self) -> usize {
        match self {
            Builtin::Clamp => 3,
            Builtin::Dist
            | Builtin::DistXy
            | Builtin::Overlap
            | Builtin::Min
            | Builtin::Max
            | Builtin::Grasped
            | Builtin::Contact => 2,
            Builtin::Delta | Builtin::Init | Builtin::Abs | Builtin::Norm | Builtin::Force => 1,
        }
    }
}

/// A compiled expression. Type-correct by construction (the checker ran before lowering);
/// the evaluator still reports a mismatch as an [`EvalError`] instead of panicking.
///
/// `Deserialize` is written by hand in `plan::tagged` (serde's derive for tagged enums
/// would turn `1e-4` into `0.0001`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Expr {
    Num {
        value: Num,
    },
    Vec3 {
        items: Vec<Expr>,
    },
    Entity {
        entity: Entity,
    },
    Field {
        of: Box<Expr>,
        axis: Axis,
    },
    Unary {
        unary: UnaryOp,
        arg: Box<Expr>,
    },
    Binary {
        binary: BinaryOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    Call {
        call: Builtin,
        args: Vec<Expr>,
    },
}

/// One item of a task's reward: a weighted component, or a gate choosing between two sums.
///
/// A negated gate (`- when c { 125 hori }`) is lowered by negating the weights inside it.
///
/// `Deserialize`: see [`Expr`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RewardItem {
    Term {
        weight: Num,
        component: String,
    },
    Gate {
        when: Expr,
        then: Vec<RewardItem>,
        otherwise: Vec<RewardItem>,
    },
}
