//! The syntax tree of one `.kcac` file, as written: nothing is resolved yet. Every node
//! keeps its byte span in the file's text so that the checker can point at it.

use crate::num::Num;

/// A byte range `start..end` in a file's text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    pub fn len(self) -> usize {
        self.end - self.start
    }

    pub fn is_empty(self) -> bool {
        self.end == self.start
    }
}

/// A name as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A number literal; `num.text` is the text as written (always valid: the builder rejects
/// numbers that are not finite or not in JSON number syntax).
#[derive(Debug, Clone, PartialEq)]
pub struct NumLit {
    pub num: Num,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct File {
    pub items: Vec<Item>,
}

/// A top-level declaration with its `///` documentation (lines joined with `\n`).
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    pub doc: Option<String>,
    pub kind: ItemKind,
    /// From the declaration's keyword to its end.
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ItemKind {
    Import(Import),
    Scene(Scene),
    Component(Component),
    Task(Task),
    Params(Params),
    Rules(Rules),
    Curriculum(Curriculum),
    Generate(Generate),
    Sweep(Sweep),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Import {
    /// The path with escapes resolved.
    pub path: String,
    /// The string literal, quotes included.
    pub path_span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub keyword: Span,
    pub settings: Vec<Setting>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    pub key: Ident,
    pub value: SettingValue,
    pub span: Span,
}

/// A scene setting's value: a number (`skip_frame 10`) or a word (`action tip_deltas`).
#[derive(Debug, Clone, PartialEq)]
pub enum SettingValue {
    Number(NumLit),
    Word(Ident),
}

impl SettingValue {
    pub fn span(&self) -> Span {
        match self {
            SettingValue::Number(n) => n.span,
            SettingValue::Word(w) => w.span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub name: Ident,
    pub expr: Expr,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub name: Ident,
    pub extends: Option<Ident>,
    pub items: Vec<TaskItem>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum TaskItem {
    Placement(Placement),
    Reward(Reward),
    Success(SuccessDef),
    Episode(EpisodeDef),
}

/// `goal_2 = init(block_2) + [0, 0, 0.065]`, `block_2 = [0.01, 0.08, 0.0325] jitter 0.02`,
/// `block_2 = init(block_2) jitter 0.02 yaw 45`.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    pub target: Ident,
    pub expr: Expr,
    pub jitter: Option<NumLit>,
    /// Degrees: the yaw is drawn uniformly from [-yaw, yaw].
    pub yaw: Option<NumLit>,
    pub span: Span,
}

/// `reward = ...`: the signed items of the sum.
#[derive(Debug, Clone, PartialEq)]
pub struct Reward {
    pub keyword: Span,
    pub sum: RewardSum,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RewardSum {
    pub items: Vec<SignedItem>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SignedItem {
    /// A `-` before the item.
    pub negative: bool,
    pub item: RewardItem,
    /// The item with its sign.
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum RewardItem {
    Term(Term),
    Gate(Gate),
}

/// `w name`, `w * name` or `name` — or anything else at product level, which the checker
/// rejects (a reward is constants times components).
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    pub weight: Option<NumLit>,
    pub body: Expr,
    pub span: Span,
}

/// `when cond { ... } else { ... }`; `else when` chains nest in `otherwise`.
#[derive(Debug, Clone, PartialEq)]
pub struct Gate {
    pub keyword: Span,
    pub cond: Expr,
    pub then: RewardSum,
    pub otherwise: Option<RewardSum>,
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduce {
    Last,
    Mean,
    Max,
}

/// `success = goal2 [last|mean|max] [solved above 0.9]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SuccessDef {
    pub keyword: Span,
    pub expr: Expr,
    pub reduce: Option<(Reduce, Span)>,
    pub solved_above: Option<NumLit>,
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    Seconds,
    Steps,
}

/// `episode 20 s`, `episode 1666 steps`.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeDef {
    pub keyword: Span,
    pub length: NumLit,
    pub unit: Unit,
    pub unit_span: Span,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub name: Ident,
    pub entries: Vec<ParamEntry>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ParamEntry {
    pub key: Ident,
    pub value: ParamValue,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    Number(NumLit),
    /// `auto` or `auto 0.1`.
    Auto {
        init: Option<NumLit>,
        span: Span,
    },
    List {
        items: Vec<NumLit>,
        span: Span,
    },
    /// A word: `script lift`, `critic_layer_norm true`.
    Word(Ident),
}

impl ParamValue {
    pub fn span(&self) -> Span {
        match self {
            ParamValue::Number(n) => n.span,
            ParamValue::Word(w) => w.span,
            ParamValue::Auto { span, .. } | ParamValue::List { span, .. } => *span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Rules {
    pub name: Ident,
    /// `metric cosine` lines (at most one is valid).
    pub metrics: Vec<Ident>,
    pub arms: Vec<RuleArm>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
}

impl CmpOp {
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }
}

/// `similarity < 0.45 => after 60 episodes, next lr_1e4`.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleArm {
    pub cond: RuleCond,
    pub actions: Vec<RuleAction>,
    pub span: Span,
    /// The `///` lines directly above the arm (lines joined with `\n`).
    pub doc: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum RuleCond {
    /// `similarity < x`, `<= x`, `> x`, `>= x`.
    Cmp {
        op: CmpOp,
        bound: NumLit,
        span: Span,
    },
    /// `similarity in a..b` (half-open), `a..=b`, or `[a, b)` / `(a, b]` / `[a, b]` / `(a, b)`.
    Range {
        lo: NumLit,
        lo_inclusive: bool,
        hi: NumLit,
        hi_inclusive: bool,
        span: Span,
    },
}

impl RuleCond {
    pub fn span(&self) -> Span {
        match self {
            RuleCond::Cmp { span, .. } | RuleCond::Range { span, .. } => *span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum RuleAction {
    After { episodes: NumLit, span: Span },
    Next { params: Ident, span: Span },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Curriculum {
    pub name: Ident,
    pub items: Vec<CurriculumItem>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum CurriculumItem {
    Rules {
        name: Ident,
        span: Span,
    },
    Default {
        name: Ident,
        span: Span,
    },
    Stage(Stage),
    Seeds(Seeds),
    /// Curriculum-wide: a `transfer` line of its own.
    Transfer(TransferSpec),
    Evaluate(Evaluate),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    pub task: Ident,
    pub mods: Vec<StageMod>,
    pub span: Span,
    pub keyword: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum StageMod {
    For {
        episodes: NumLit,
        span: Span,
    },
    Until(Until),
    With {
        params: Ident,
        span: Span,
    },
    /// A `transfer` written on the stage's own line.
    Transfer(TransferSpec),
}

impl StageMod {
    pub fn span(&self) -> Span {
        match self {
            StageMod::For { span, .. } | StageMod::With { span, .. } => *span,
            StageMod::Until(u) => u.span,
            StageMod::Transfer(t) => t.span,
        }
    }
}

/// `until success >= 0.9 over 50 episodes, at most 2500 episodes`.
#[derive(Debug, Clone, PartialEq)]
pub struct Until {
    pub metric: Ident,
    pub op: CmpOp,
    pub threshold: NumLit,
    pub window: NumLit,
    pub at_most: Option<NumLit>,
    pub span: Span,
}

/// `transfer weights, alpha, optimizer, buffer` (or `transfer none`).
#[derive(Debug, Clone, PartialEq)]
pub struct TransferSpec {
    pub items: Vec<Ident>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Seeds {
    /// `seeds 5`: seeds 0..5.
    Count { count: NumLit, span: Span },
    /// `seeds [0, 3, 7]`.
    List { items: Vec<NumLit>, span: Span },
}

impl Seeds {
    pub fn span(&self) -> Span {
        match self {
            Seeds::Count { span, .. } | Seeds::List { span, .. } => *span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Evaluate {
    Never {
        span: Span,
    },
    Every {
        every: NumLit,
        episodes: NumLit,
        span: Span,
    },
}

impl Evaluate {
    pub fn span(&self) -> Span {
        match self {
            Evaluate::Never { span } | Evaluate::Every { span, .. } => *span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Generate {
    pub name: Ident,
    pub items: Vec<GenerateItem>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum GenerateItem {
    Target { task: Ident, span: Span },
    From { tasks: Vec<Ident>, span: Span },
    Rules { name: Ident, span: Span },
    MaxStages { count: NumLit, span: Span },
}

// ---------------------------------------------------------------------------------------
// Expressions

#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    /// Parentheses included when the expression was written in them.
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnOp {
    Neg,
    Not,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOp {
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

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::And => "and",
            BinOp::Or => "or",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum ExprKind {
    Num(NumLit),
    /// An entity (`block_2`) or a component.
    Name(Ident),
    Call {
        func: Ident,
        args: Vec<Expr>,
    },
    /// `[a, b, c]`.
    Vector(Vec<Expr>),
    /// `e.x`.
    Field {
        of: Box<Expr>,
        field: Ident,
    },
    Unary {
        op: UnOp,
        op_span: Span,
        arg: Box<Expr>,
    },
    Binary {
        op: BinOp,
        op_span: Span,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
}

// ---------------------------------------------------------------------------------------
// Sweeps (docs/sweeps.md).

/// `sweep NAME { curriculum C  stage T for [..] episodes  stage T with [..]  rules [..]  seeds .. }`
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub name: Ident,
    pub items: Vec<SweepItem>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SweepItem {
    /// `curriculum C`: the base curriculum.
    Curriculum {
        name: Ident,
        span: Span,
    },
    /// `stage T for [a, b] episodes`; `list` is the bracketed list.
    StageLength {
        task: Ident,
        values: Vec<NumLit>,
        list: Span,
        span: Span,
    },
    /// `stage T with [P, Q]`.
    StageParams {
        task: Ident,
        values: Vec<Ident>,
        list: Span,
        span: Span,
    },
    /// `rules [R, S]`.
    Rules {
        values: Vec<Ident>,
        list: Span,
        span: Span,
    },
    Seeds(Seeds),
}

impl SweepItem {
    pub fn span(&self) -> Span {
        match self {
            SweepItem::Curriculum { span, .. }
            | SweepItem::StageLength { span, .. }
            | SweepItem::StageParams { span, .. }
            | SweepItem::Rules { span, .. } => *span,
            SweepItem::Seeds(s) => s.span(),
        }
    }
}
