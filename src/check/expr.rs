//! Expressions: name resolution (entities, components, built-in functions), types, and
//! lowering to [`reward::Expr`]. A component named in an expression is inlined; reference
//! cycles and over-deep inlining are errors.

use super::checker::{Checker, Kind};
use super::model::Type;
use crate::num::Num;
use crate::reward::{self, Axis, BinaryOp, Builtin, Entity, UnaryOp};
use crate::syntax::ast::{BinOp, Expr, ExprKind, Ident, UnOp};
use crate::syntax::MAX_EXPR_DEPTH;

/// A checked, lowered expression.
#[derive(Debug, Clone)]
pub(crate) struct Lowered {
    pub ty: Type,
    pub expr: reward::Expr,
    /// Tree depth of `expr` (inlined components included).
    pub depth: usize,
}

pub(crate) const BUILTINS: [&str; 13] = [
    "dist", "dist_xy", "delta", "init", "overlap", "abs", "min", "max", "clamp", "norm", "force",
    "grasped", "contact",
];

fn builtin(name: &str) -> Option<Builtin> {
    Some(match name {
        "dist" => Builtin::Dist,
        "dist_xy" => Builtin::DistXy,
        "delta" => Builtin::Delta,
        "init" => Builtin::Init,
        "overlap" => Builtin::Overlap,
        "abs" => Builtin::Abs,
        "min" => Builtin::Min,
        "max" => Builtin::Max,
        "clamp" => Builtin::Clamp,
        "norm" => Builtin::Norm,
        "force" => Builtin::Force,
        "grasped" => Builtin::Grasped,
        "contact" => Builtin::Contact,
        _ => return None,
    })
}

fn signature(b: Builtin) -> &'static str {
    match b {
        Builtin::Dist => "dist(a, b): the distance of two points (Vec3 or tips)",
        Builtin::DistXy => "dist_xy(a, b): the x-y distance of two points (Vec3 or tips)",
        Builtin::Delta => "delta(x): x now minus x at the previous step",
        Builtin::Init => "init(x): x at reset",
        Builtin::Overlap => "overlap(block, goal): e.g. overlap(block_2, goal_2)",
        Builtin::Abs => "abs(x)",
        Builtin::Min => "min(a, b)",
        Builtin::Max => "max(a, b)",
        Builtin::Clamp => "clamp(x, lo, hi)",
        Builtin::Norm => "norm(v): the Euclidean norm",
        Builtin::Force => {
            "force(block): each fingertip's contact force on the block (N), a Vec3, e.g. force(block_2)"
        }
        Builtin::Grasped => {
            "grasped(block, newtons): two fingertips press on the block from opposite sides with at least that force, e.g. grasped(block_2, 0.5)"
        }
        Builtin::Contact => {
            "contact(a, b): the contact force block a exerts on block b (N), a Vec3 into b, e.g. contact(block_2, block_1)"
        }
    }
}

pub(crate) fn entity_type(e: Entity) -> Type {
    match e {
        Entity::Block1 | Entity::Block2 | Entity::Goal1 | Entity::Goal2 => Type::Vec3,
        Entity::Tips => Type::Tips,
        Entity::JointPos | Entity::JointVel => Type::Joints,
        Entity::Time => Type::Scalar,
    }
}

fn is_point(t: Type) -> bool {
    matches!(t, Type::Vec3 | Type::Tips)
}

fn lowered(ty: Type, expr: reward::Expr, depth: usize) -> Option<Lowered> {
    Some(Lowered { ty, expr, depth })
}

impl Checker<'_> {
    /// Check and lower component `i` (memoized).
    pub(crate) fn component(&mut self, i: usize) -> Option<Lowered> {
        match self.component_state[i] {
            2 => return self.component_results[i].clone(),
            1 => return None, // the caller reports the cycle
            _ => {}
        }
        let d = self.components[i];
        let name = &d.node.name;
        if Entity::from_name(&name.name).is_some() {
            self.error(
                "kcac::name::reserved",
                d.file,
                name.span,
                format!(
                    "`{}` is a built-in entity and cannot name a component",
                    name.name
                ),
                "reserved name",
            )
            .help = Some("pick another name, e.g. one that says what is measured".into());
        }
        self.component_state[i] = 1;
        self.component_stack.push(i);
        let result = self.expr(d.file, &d.node.expr).and_then(|l| {
            if l.ty != Type::Scalar {
                let label = format!("this is {}", l.ty.name());
                self.error(
                    "kcac::type::mismatch",
                    d.file,
                    d.node.expr.span,
                    format!(
                        "a component must be a Scalar, but `{}` is {}",
                        name.name,
                        l.ty.name()
                    ),
                    label,
                )
                .help = Some(match l.ty {
                    Type::Vec3 => {
                        "reduce it to a number, e.g. with `.z`, `norm(...)` or `dist(...)`".into()
                    }
                    Type::Bool => {
                        "a condition belongs in a reward gate: `when cond { w component }`".into()
                    }
                    _ => "reduce it to a number, e.g. with `norm(...)` or `dist(...)`".into(),
                });
                return None;
            }
            Some(l)
        });
        self.component_stack.pop();
        self.component_results[i] = result.clone();
        self.component_state[i] = 2;
        result
    }

    /// Check and lower an expression written in program file `file`.
    pub(crate) fn expr(&mut self, file: usize, e: &Expr) -> Option<Lowered> {
        let l = self.expr_inner(file, e)?;
        if l.depth > MAX_EXPR_DEPTH {
            self.error(
                "kcac::limit::too_deep",
                file,
                e.span,
                format!("with its components inlined, this expression nests more than {MAX_EXPR_DEPTH} deep"),
                "too deep",
            )
            .help = Some("components are inlined where they are named; use fewer layers".into());
            return None;
        }
        Some(l)
    }

    fn name(&mut self, file: usize, id: &Ident) -> Option<Lowered> {
        if let Some(entity) = Entity::from_name(&id.name) {
            return lowered(entity_type(entity), reward::Expr::Entity { entity }, 1);
        }
        if let Some(i) = self.lookup(Kind::Component, &id.name) {
            self.used.insert((Kind::Component, id.name.clone()));
            if self.component_state[i] == 1 {
                self.error(
                    "kcac::component::cycle",
                    file,
                    id.span,
                    cycle_message(self, i, &id.name),
                    "this reference closes a cycle",
                )
                .help = Some("a component may name other components, but not itself, directly or through others".into());
                return None;
            }
            if self.component_state[i] == 0 && self.component_stack.len() >= MAX_EXPR_DEPTH {
                self.error(
                    "kcac::limit::too_deep",
                    file,
                    id.span,
                    format!("components refer to components more than {MAX_EXPR_DEPTH} deep"),
                    "too deep",
                );
                return None;
            }
            return self.component(i);
        }
        let mut candidates: Vec<&str> = Entity::ALL.iter().map(|e| e.name()).collect();
        candidates.extend(self.names_of(Kind::Component));
        let help = self.suggest(&id.name, &candidates, Kind::Component);
        let d = self.error(
            "kcac::name::unknown",
            file,
            id.span,
            format!("unknown name `{}`", id.name),
            "not an entity or a component",
        );
        d.help = Some(help.unwrap_or_else(|| {
            "entities are block_1, block_2, goal_1, goal_2, tips, joint_pos, joint_vel and time"
                .into()
        }));
        None
    }

    fn mismatch(
        &mut self,
        file: usize,
        span: crate::syntax::Span,
        message: String,
        label: String,
        help: Option<String>,
    ) {
        let d = self.error("kcac::type::mismatch", file, span, message, label);
        d.help = help;
    }

    fn expr_inner(&mut self, file: usize, e: &Expr) -> Option<Lowered> {
        match &e.kind {
            ExprKind::Num(n) => lowered(
                Type::Scalar,
                reward::Expr::Num {
                    value: n.num.clone(),
                },
                1,
            ),
            ExprKind::Name(id) => self.name(file, id),
            ExprKind::Vector(items) => {
                let mut out = Vec::new();
                let mut depth = 0;
                let mut ok = true;
                for item in items {
                    match self.expr_inner(file, item) {
                        Some(l) if l.ty == Type::Scalar => {
                            depth = depth.max(l.depth);
                            out.push(l.expr);
                        }
                        Some(l) => {
                            self.mismatch(
                                file,
                                item.span,
                                format!("a vector's items must be Scalars, found {}", l.ty.name()),
                                format!("this is {}", l.ty.name()),
                                None,
                            );
                            ok = false;
                        }
                        None => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                if items.len() != 3 {
                    self.error(
                        "kcac::type::arity",
                        file,
                        e.span,
                        format!("a vector has three items (x, y, z), found {}", items.len()),
                        format!("{} items", items.len()),
                    );
                    return None;
                }
                lowered(Type::Vec3, reward::Expr::Vec3 { items: out }, depth + 1)
            }
            ExprKind::Field { of, field } => {
                let l = self.expr_inner(file, of)?;
                let axis = match field.name.as_str() {
                    "x" => Axis::X,
                    "y" => Axis::Y,
                    "z" => Axis::Z,
                    other => {
                        let d = self.error(
                            "kcac::type::field",
                            file,
                            field.span,
                            format!("unknown field `.{other}`"),
                            "not a field",
                        );
                        d.help = Some("a Vec3 has the fields `.x`, `.y` and `.z`".into());
                        return None;
                    }
                };
                if l.ty != Type::Vec3 {
                    self.mismatch(
                        file,
                        of.span,
                        format!("`.{}` needs a Vec3, found {}", field.name, l.ty.name()),
                        format!("this is {}", l.ty.name()),
                        (l.ty == Type::Tips).then(|| {
                            "the tips are three points; use `dist(tips, x)` or `norm(tips)`".into()
                        }),
                    );
                    return None;
                }
                lowered(
                    Type::Scalar,
                    reward::Expr::Field {
                        of: Box::new(l.expr),
                        axis,
                    },
                    l.depth + 1,
                )
            }
            ExprKind::Unary { op, op_span, arg } => {
                let l = self.expr_inner(file, arg)?;
                match op {
                    UnOp::Neg => {
                        if l.ty == Type::Bool {
                            self.mismatch(
                                file,
                                *op_span,
                                "unary `-` needs a number or a vector, found Bool".into(),
                                "negates a Bool".into(),
                                Some("use `not` to negate a condition".into()),
                            );
                            return None;
                        }
                        // `-0.5` is a number as written, not an operation.
                        if let reward::Expr::Num { value } = &l.expr {
                            return lowered(
                                Type::Scalar,
                                reward::Expr::Num {
                                    value: value.negated(),
                                },
                                1,
                            );
                        }
                        lowered(
                            l.ty,
                            reward::Expr::Unary {
                                unary: UnaryOp::Neg,
                                arg: Box::new(l.expr),
                            },
                            l.depth + 1,
                        )
                    }
                    UnOp::Not => {
                        if l.ty != Type::Bool {
                            self.mismatch(
                                file,
                                arg.span,
                                format!("`not` needs a Bool, found {}", l.ty.name()),
                                format!("this is {}", l.ty.name()),
                                Some("compare it first, e.g. `not (x > 0.02)`".into()),
                            );
                            return None;
                        }
                        lowered(
                            Type::Bool,
                            reward::Expr::Unary {
                                unary: UnaryOp::Not,
                                arg: Box::new(l.expr),
                            },
                            l.depth + 1,
                        )
                    }
                }
            }
            ExprKind::Binary {
                op,
                op_span,
                lhs,
                rhs,
            } => {
                let a = self.expr_inner(file, lhs);
                let b = self.expr_inner(file, rhs);
                let (a, b) = (a?, b?);
                let ty = self.binary_type(file, *op, *op_span, (lhs, &a), (rhs, &b))?;
                let binary = match op {
                    BinOp::Add => BinaryOp::Add,
                    BinOp::Sub => BinaryOp::Sub,
                    BinOp::Mul => BinaryOp::Mul,
                    BinOp::Div => BinaryOp::Div,
                    BinOp::Lt => BinaryOp::Lt,
                    BinOp::Le => BinaryOp::Le,
                    BinOp::Gt => BinaryOp::Gt,
                    BinOp::Ge => BinaryOp::Ge,
                    BinOp::Eq => BinaryOp::Eq,
                    BinOp::Ne => BinaryOp::Ne,
                    BinOp::And => BinaryOp::And,
                    BinOp::Or => BinaryOp::Or,
                };
                let depth = a.depth.max(b.depth) + 1;
                lowered(
                    ty,
                    reward::Expr::Binary {
                        binary,
                        lhs: Box::new(a.expr),
                        rhs: Box::new(b.expr),
                    },
                    depth,
                )
            }
            ExprKind::Call { func, args } => self.call(file, e, func, args),
        }
    }

    fn binary_type(
        &mut self,
        file: usize,
        op: BinOp,
        op_span: crate::syntax::Span,
        (le, a): (&Expr, &Lowered),
        (re, b): (&Expr, &Lowered),
    ) -> Option<Type> {
        let sym = op.symbol();
        let both = |c: &mut Checker<'_>, message: String, help: Option<String>| {
            let d = c.error(
                "kcac::type::mismatch",
                file,
                op_span,
                message,
                format!("`{sym}` here"),
            );
            d.secondary.push(crate::check::diagnostic::Label {
                span: le.span,
                text: a.ty.name().to_string(),
            });
            d.secondary.push(crate::check::diagnostic::Label {
                span: re.span,
                text: b.ty.name().to_string(),
            });
            d.help = help;
        };
        match op {
            BinOp::Add | BinOp::Sub => {
                if a.ty == b.ty && a.ty != Type::Bool {
                    return Some(a.ty);
                }
                let help = if a.ty == Type::Bool || b.ty == Type::Bool {
                    Some("combine conditions with `and` / `or`".to_string())
                } else if (a.ty == Type::Tips && b.ty == Type::Vec3)
                    || (a.ty == Type::Vec3 && b.ty == Type::Tips)
                {
                    Some(
                        "use `dist(tips, point)` for the distance of the tips to a point"
                            .to_string(),
                    )
                } else {
                    None
                };
                both(
                    self,
                    format!(
                        "`{sym}` needs two operands of the same shape, found {} and {}",
                        a.ty.name(),
                        b.ty.name()
                    ),
                    help,
                );
                None
            }
            BinOp::Mul => match (a.ty, b.ty) {
                (Type::Scalar, t) | (t, Type::Scalar) if t != Type::Bool => Some(t),
                _ => {
                    both(
                        self,
                        format!(
                            "`*` needs a Scalar on one side, found {} and {}",
                            a.ty.name(),
                            b.ty.name()
                        ),
                        None,
                    );
                    None
                }
            },
            BinOp::Div => {
                if b.ty == Type::Scalar && a.ty != Type::Bool {
                    return Some(a.ty);
                }
                both(
                    self,
                    format!(
                        "`/` divides by a Scalar, found {} / {}",
                        a.ty.name(),
                        b.ty.name()
                    ),
                    None,
                );
                None
            }
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne => {
                if a.ty == Type::Scalar && b.ty == Type::Scalar {
                    return Some(Type::Bool);
                }
                let help = if a.ty == Type::Bool || b.ty == Type::Bool {
                    Some("comparisons do not chain: write `a < b and b < c`".to_string())
                } else {
                    Some(
                        "compare numbers, e.g. `block_2.z > goal_2.z` or `dist(a, b) < 0.02`"
                            .to_string(),
                    )
                };
                both(
                    self,
                    format!(
                        "`{sym}` compares two Scalars, found {} and {}",
                        a.ty.name(),
                        b.ty.name()
                    ),
                    help,
                );
                None
            }
            BinOp::And | BinOp::Or => {
                if a.ty == Type::Bool && b.ty == Type::Bool {
                    return Some(Type::Bool);
                }
                both(
                    self,
                    format!(
                        "`{sym}` combines two Bools, found {} and {}",
                        a.ty.name(),
                        b.ty.name()
                    ),
                    None,
                );
                None
            }
        }
    }

    fn call(&mut self, file: usize, e: &Expr, func: &Ident, args: &[Expr]) -> Option<Lowered> {
        let Some(b) = builtin(&func.name) else {
            let mut help = super::checker::did_you_mean(&func.name, &BUILTINS)
                .map(|s| format!("did you mean `{s}`?"));
            if self.lookup(Kind::Component, &func.name).is_some() {
                help = Some(format!(
                    "`{}` is a component; components take no arguments, write just `{}`",
                    func.name, func.name
                ));
            }
            let d = self.error(
                "kcac::name::unknown",
                file,
                func.span,
                format!("unknown function `{}`", func.name),
                "not a built-in function",
            );
            d.help =
                Some(help.unwrap_or_else(|| {
                    format!("the built-in functions are {}", BUILTINS.join(", "))
                }));
            return None;
        };
        let arity = b.arity();
        if args.len() != arity {
            let d = self.error(
                "kcac::type::arity",
                file,
                e.span,
                format!(
                    "`{}` takes {arity} argument{}, found {}",
                    func.name,
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
                format!(
                    "{} argument{}",
                    args.len(),
                    if args.len() == 1 { "" } else { "s" }
                ),
            );
            d.help = Some(signature(b).into());
            return None;
        }
        if b == Builtin::Overlap {
            return self.overlap(file, func, args);
        }
        if b == Builtin::Contact {
            return self.block_contact(file, func, args);
        }
        if matches!(b, Builtin::Force | Builtin::Grasped) {
            return self.contact(file, b, func, args);
        }
        let mut ls = Vec::new();
        let mut ok = true;
        for a in args {
            match self.expr_inner(file, a) {
                Some(l) => ls.push(l),
                None => ok = false,
            }
        }
        if !ok {
            return None;
        }
        let depth = ls.iter().map(|l| l.depth).max().unwrap_or(0) + 1;
        let tys: Vec<Type> = ls.iter().map(|l| l.ty).collect();
        let bad = |c: &mut Checker<'_>, i: usize, want: &str| {
            let d = c.error(
                "kcac::type::mismatch",
                file,
                args[i].span,
                format!("`{}` expects {want}, found {}", func.name, tys[i].name()),
                format!("this is {}", tys[i].name()),
            );
            d.help = Some(signature(b).into());
        };
        let ty = match b {
            Builtin::Dist | Builtin::DistXy => {
                if !is_point(tys[0]) {
                    bad(self, 0, "a point (Vec3 or tips)");
                    return None;
                }
                if !is_point(tys[1]) {
                    bad(self, 1, "a point (Vec3 or tips)");
                    return None;
                }
                Type::Scalar
            }
            Builtin::Delta | Builtin::Abs => {
                if tys[0] == Type::Bool {
                    bad(self, 0, "a number or a vector");
                    return None;
                }
                tys[0]
            }
            Builtin::Init => tys[0],
            Builtin::Min | Builtin::Max => {
                if tys[0] == Type::Bool {
                    bad(self, 0, "a number or a vector");
                    return None;
                }
                if tys[1] != tys[0] {
                    bad(
                        self,
                        1,
                        &format!("{} (the same as the first argument)", tys[0].name()),
                    );
                    return None;
                }
                tys[0]
            }
            Builtin::Clamp => {
                for i in 0..3 {
                    if tys[i] != Type::Scalar {
                        bad(self, i, "a Scalar");
                        return None;
                    }
                }
                Type::Scalar
            }
            Builtin::Norm => {
                if tys[0] == Type::Bool {
                    bad(self, 0, "a number or a vector");
                    return None;
                }
                Type::Scalar
            }
            Builtin::Overlap | Builtin::Force | Builtin::Grasped | Builtin::Contact => {
                unreachable!("handled above")
            }
        };
        lowered(
            ty,
            reward::Expr::Call {
                call: b,
                args: ls.into_iter().map(|l| l.expr).collect(),
            },
            depth,
        )
    }

    /// `force(block)` and `grasped(block, newtons)`: the first argument names a block (an
    /// entity, not an expression); `grasped`'s force is a Scalar.
    fn contact(&mut self, file: usize, b: Builtin, func: &Ident, args: &[Expr]) -> Option<Lowered> {
        let Some(block) = named_entity(&args[0]).filter(|e| e.is_block()) else {
            let d = self.error(
                "kcac::type::mismatch",
                file,
                args[0].span,
                format!(
                    "`{}` expects a block (`block_1` or `block_2`) as argument 1",
                    func.name
                ),
                "not a block",
            );
            d.help = Some(signature(b).into());
            return None;
        };
        let mut lowered_args = vec![reward::Expr::Entity { entity: block }];
        let mut depth = 2;
        if b == Builtin::Grasped {
            let force = self.expr_inner(file, &args[1])?;
            if force.ty != Type::Scalar {
                let d = self.error(
                    "kcac::type::mismatch",
                    file,
                    args[1].span,
                    format!(
                        "`{}` expects a Scalar force in newtons as argument 2, found {}",
                        func.name,
                        force.ty.name()
                    ),
                    format!("this is {}", force.ty.name()),
                );
                d.help = Some(signature(b).into());
                return None;
            }
            depth = depth.max(force.depth + 1);
            lowered_args.push(force.expr);
        }
        let ty = if b == Builtin::Grasped {
            Type::Bool
        } else {
            Type::Vec3
        };
        lowered(
            ty,
            reward::Expr::Call {
                call: b,
                args: lowered_args,
            },
            depth,
        )
    }

    /// `contact(a, b)`: two different blocks, by name.
    fn block_contact(&mut self, file: usize, func: &Ident, args: &[Expr]) -> Option<Lowered> {
        let block = |e: &Expr| named_entity(e).filter(|e| e.is_block());
        let (a, b) = (block(&args[0]), block(&args[1]));
        for (i, found) in [(0, a), (1, b)] {
            if found.is_none() {
                let d = self.error(
                    "kcac::type::mismatch",
                    file,
                    args[i].span,
                    format!(
                        "`{}` expects a block (`block_1` or `block_2`) as argument {}",
                        func.name,
                        i + 1
                    ),
                    "not a block",
                );
                d.help = Some(signature(Builtin::Contact).into());
                return None;
            }
        }
        let (a, b) = (a.expect("checked"), b.expect("checked"));
        if a == b {
            let d = self.error(
                "kcac::type::mismatch",
                file,
                args[1].span,
                format!("`{}` needs two different blocks", func.name),
                "the same block as argument 1",
            );
            d.help = Some(signature(Builtin::Contact).into());
            return None;
        }
        lowered(
            Type::Vec3,
            reward::Expr::Call {
                call: Builtin::Contact,
                args: vec![
                    reward::Expr::Entity { entity: a },
                    reward::Expr::Entity { entity: b },
                ],
            },
            2,
        )
    }

    /// `overlap(block, goal)`: the arguments are entity names, not expressions.
    fn overlap(&mut self, file: usize, func: &Ident, args: &[Expr]) -> Option<Lowered> {
        let block = named_entity(&args[0]).filter(|e| e.is_block());
        let goal = named_entity(&args[1]).filter(|e| e.is_goal());
        for (i, ok, want) in [
            (0, block.is_some(), "a block (`block_1` or `block_2`)"),
            (1, goal.is_some(), "a goal (`goal_1` or `goal_2`)"),
        ] {
            if !ok {
                let d = self.error(
                    "kcac::type::mismatch",
                    file,
                    args[i].span,
                    format!("`{}` expects {want} as argument {}", func.name, i + 1),
                    "not what overlap measures",
                );
                d.help = Some(signature(Builtin::Overlap).into());
                return None;
            }
        }
        let args = vec![
            reward::Expr::Entity {
                entity: block.expect("checked"),
            },
            reward::Expr::Entity {
                entity: goal.expect("checked"),
            },
        ];
        lowered(
            Type::Scalar,
            reward::Expr::Call {
                call: Builtin::Overlap,
                args,
            },
            2,
        )
    }
}

/// The entity an argument names (`overlap`, `force`, `grasped` and `contact` take entities
/// by name, not as expressions).
fn named_entity(e: &Expr) -> Option<Entity> {
    match &e.kind {
        ExprKind::Name(id) => Entity::from_name(&id.name),
        _ => None,
    }
}

/// `a → b → a` for a reference to `i`, which is being checked.
fn cycle_message(c: &Checker<'_>, i: usize, name: &str) -> String {
    let from = c.component_stack.iter().position(|&k| k == i).unwrap_or(0);
    let mut chain: Vec<&str> = c.component_stack[from..]
        .iter()
        .map(|&k| c.components[k].node.name.name.as_str())
        .collect();
    if chain.len() <= 1 {
        return format!("the component `{name}` refers to itself");
    }
    chain.push(name);
    format!(
        "components refer to each other in a cycle: {}",
        chain.join(" → ")
    )
}

/// The weight `1` written implicitly (`+ goal1`).
pub(crate) fn one() -> Num {
    Num {
        value: 1.0,
        text: "1".into(),
    }
}
