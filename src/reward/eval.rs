//! Tree-walking evaluation of [`Expr`] and reward programs, allocation-free.

use super::{
    overlap_fraction, Axis, BinaryOp, Builtin, Entity, Expr, Observables, RewardItem, UnaryOp,
};
use std::fmt;

/// A runtime value. Entities evaluate to their position (blocks, goals), the 3×3 tip matrix,
/// or a 9-vector (joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Scalar(f64),
    Bool(bool),
    Vec3([f64; 3]),
    Tips([[f64; 3]; 3]),
    Joints([f64; 9]),
}

/// A type mismatch or malformed node met at run time (only reachable with a hand-edited
/// plan; the checker rules these out for compiled ones).
#[derive(Debug, Clone, PartialEq)]
pub struct EvalError(pub String);

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "reward evaluation: {}", self.0)
    }
}

impl std::error::Error for EvalError {}

fn err<T>(msg: impl Into<String>) -> Result<T, EvalError> {
    Err(EvalError(msg.into()))
}

/// The three snapshots an expression can see: now, the previous control step (`None` at the
/// first step of an episode, where `delta` is 0) and the state at reset.
#[derive(Debug, Clone, Copy)]
pub struct Frames<'a> {
    pub now: &'a Observables,
    pub prev: Option<&'a Observables>,
    pub init: &'a Observables,
}

impl<'a> Frames<'a> {
    fn at(self, now: &'a Observables) -> Frames<'a> {
        Frames { now, ..self }
    }
}

fn entity_value(o: &Observables, e: Entity) -> Value {
    match e {
        Entity::Block1 => Value::Vec3(o.blocks[0].position),
        Entity::Block2 => Value::Vec3(o.blocks[1].position),
        Entity::Goal1 => Value::Vec3(o.goals[0].position),
        Entity::Goal2 => Value::Vec3(o.goals[1].position),
        Entity::Tips => Value::Tips(o.tips),
        Entity::JointPos => Value::Joints(o.joint_positions),
        Entity::JointVel => Value::Joints(o.joint_velocities),
        Entity::Time => Value::Scalar(o.time),
    }
}

fn scalar(v: Value, what: &str) -> Result<f64, EvalError> {
    match v {
        Value::Scalar(x) => Ok(x),
        other => err(format!("{what} expects a scalar, got {other:?}")),
    }
}

fn boolean(v: Value, what: &str) -> Result<bool, EvalError> {
    match v {
        Value::Bool(b) => Ok(b),
        other => err(format!("{what} expects a bool, got {other:?}")),
    }
}

/// Elementwise combination of two values of the same shape (scalars broadcast over vectors
/// for `*` and `/`, handled by the caller).
fn zip(a: Value, b: Value, f: impl Fn(f64, f64) -> f64) -> Result<Value, EvalError> {
    Ok(match (a, b) {
        (Value::Scalar(x), Value::Scalar(y)) => Value::Scalar(f(x, y)),
        (Value::Vec3(x), Value::Vec3(y)) => {
            Value::Vec3([f(x[0], y[0]), f(x[1], y[1]), f(x[2], y[2])])
        }
        (Value::Joints(x), Value::Joints(y)) => {
            let mut out = [0.0; 9];
            for i in 0..9 {
                out[i] = f(x[i], y[i]);
            }
            Value::Joints(out)
        }
        (Value::Tips(x), Value::Tips(y)) => {
            let mut out = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    out[i][j] = f(x[i][j], y[i][j]);
                }
            }
            Value::Tips(out)
        }
        (a, b) => return err(format!("shapes differ: {a:?} and {b:?}")),
    })
}

fn map(v: Value, f: impl Fn(f64) -> f64) -> Value {
    match v {
        Value::Scalar(x) => Value::Scalar(f(x)),
        Value::Vec3(x) => Value::Vec3(x.map(&f)),
        Value::Joints(x) => Value::Joints(x.map(&f)),
        Value::Tips(x) => Value::Tips(x.map(|row| row.map(&f))),
        Value::Bool(b) => Value::Bool(b),
    }
}

fn sum_sq(v: Value) -> Result<f64, EvalError> {
    Ok(match v {
        Value::Scalar(x) => x * x,
        Value::Vec3(x) => x.iter().map(|a| a * a).sum(),
        Value::Joints(x) => x.iter().map(|a| a * a).sum(),
        Value::Tips(x) => x.iter().flatten().map(|a| a * a).sum(),
        Value::Bool(_) => return err("norm of a bool"),
    })
}

/// `dist` and `dist_xy`: Euclidean for points, Frobenius for the tip matrix against a point.
fn distance(a: Value, b: Value, xy_only: bool) -> Result<f64, EvalError> {
    let dims = if xy_only { 2 } else { 3 };
    let point_dist =
        |p: [f64; 3], q: [f64; 3]| (0..dims).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>();
    Ok(match (a, b) {
        (Value::Vec3(p), Value::Vec3(q)) => point_dist(p, q).sqrt(),
        (Value::Tips(t), Value::Vec3(q)) | (Value::Vec3(q), Value::Tips(t)) => {
            t.iter().map(|row| point_dist(*row, q)).sum::<f64>().sqrt()
        }
        (Value::Tips(t), Value::Tips(u)) => {
            (0..3).map(|i| point_dist(t[i], u[i])).sum::<f64>().sqrt()
        }
        (a, b) => return err(format!("dist of {a:?} and {b:?}")),
    })
}

fn entity_arg(e: &Expr) -> Result<Entity, EvalError> {
    match e {
        Expr::Entity { entity } => Ok(*entity),
        other => err(format!("expected an entity, got {other:?}")),
    }
}

impl Expr {
    /// Evaluate this expression on `frames`.
    pub fn eval(&self, frames: Frames<'_>) -> Result<Value, EvalError> {
        match self {
            Expr::Num { value } => Ok(Value::Scalar(value.value)),
            Expr::Vec3 { items } => {
                if items.len() != 3 {
                    return err("vector literal needs three items");
                }
                let mut out = [0.0; 3];
                for (slot, item) in out.iter_mut().zip(items) {
                    *slot = scalar(item.eval(frames)?, "vector item")?;
                }
                Ok(Value::Vec3(out))
            }
            Expr::Entity { entity } => Ok(entity_value(frames.now, *entity)),
            Expr::Field { of, axis } => match of.eval(frames)? {
                Value::Vec3(v) => Ok(Value::Scalar(match axis {
                    Axis::X => v[0],
                    Axis::Y => v[1],
                    Axis::Z => v[2],
                })),
                other => err(format!("field access on {other:?}")),
            },
            Expr::Unary { unary, arg } => {
                let v = arg.eval(frames)?;
                match unary {
                    UnaryOp::Neg => match v {
                        Value::Bool(_) => err("negation of a bool"),
                        v => Ok(map(v, |x| -x)),
                    },
                    UnaryOp::Not => Ok(Value::Bool(!boolean(v, "not")?)),
                }
            }
            Expr::Binary { binary, lhs, rhs } => {
                // `and`/`or` short-circuit so a gate's untaken side costs nothing.
                if matches!(binary, BinaryOp::And | BinaryOp::Or) {
                    let l = boolean(lhs.eval(frames)?, "and/or")?;
                    return match (binary, l) {
                        (BinaryOp::And, false) => Ok(Value::Bool(false)),
                        (BinaryOp::Or, true) => Ok(Value::Bool(true)),
                        _ => Ok(Value::Bool(boolean(rhs.eval(frames)?, "and/or")?)),
                    };
                }
                let l = lhs.eval(frames)?;
                let r = rhs.eval(frames)?;
                binary_op(*binary, l, r)
            }
            Expr::Call { call, args } => self.call(*call, args, frames),
        }
    }

    fn call(&self, call: Builtin, args: &[Expr], frames: Frames<'_>) -> Result<Value, EvalError> {
        let arity = call.arity();
        if args.len() != arity {
            return err(format!(
                "{call:?} takes {arity} arguments, got {}",
                args.len()
            ));
        }
        match call {
            Builtin::Dist | Builtin::DistXy => {
                let a = args[0].eval(frames)?;
                let b = args[1].eval(frames)?;
                Ok(Value::Scalar(distance(a, b, call == Builtin::DistXy)?))
            }
            Builtin::Delta => {
                let now = args[0].eval(frames)?;
                match frames.prev {
                    Some(prev) => zip(now, args[0].eval(frames.at(prev))?, |a, b| a - b),
                    None => Ok(map(now, |_| 0.0)),
                }
            }
            Builtin::Init => args[0].eval(frames.at(frames.init)),
            Builtin::Overlap => {
                let block = entity_arg(&args[0])?;
                let goal = entity_arg(&args[1])?;
                let b = match block {
                    Entity::Block1 => &frames.now.blocks[0],
                    Entity::Block2 => &frames.now.blocks[1],
                    other => return err(format!("overlap needs a block first, got {other:?}")),
                };
                let g = match goal {
                    Entity::Goal1 => &frames.now.goals[0],
                    Entity::Goal2 => &frames.now.goals[1],
                    other => return err(format!("overlap needs a goal second, got {other:?}")),
                };
                Ok(Value::Scalar(overlap_fraction(b, g)))
            }
            Builtin::Abs => Ok(map(args[0].eval(frames)?, f64::abs)),
            Builtin::Min => zip(args[0].eval(frames)?, args[1].eval(frames)?, f64::min),
            Builtin::Max => zip(args[0].eval(frames)?, args[1].eval(frames)?, f64::max),
            Builtin::Clamp => {
                let x = scalar(args[0].eval(frames)?, "clamp")?;
                let lo = scalar(args[1].eval(frames)?, "clamp")?;
                let hi = scalar(args[2].eval(frames)?, "clamp")?;
                Ok(Value::Scalar(x.max(lo).min(hi)))
            }
            Builtin::Norm => Ok(Value::Scalar(sum_sq(args[0].eval(frames)?)?.sqrt())),
            Builtin::Force => {
                let b = block_index(entity_arg(&args[0])?)?;
                let f = &frames.now.tip_forces;
                Ok(Value::Vec3(std::array::from_fn(|i| norm3(f[i][b]))))
            }
            Builtin::Grasped => {
                let b = block_index(entity_arg(&args[0])?)?;
                let least = scalar(args[1].eval(frames)?, "grasped")?;
                Ok(Value::Bool(grasped(&frames.now.tip_forces, b, least)))
            }
            Builtin::Contact => {
                let from = block_index(entity_arg(&args[0])?)?;
                let on = block_index(entity_arg(&args[1])?)?;
                // The world measures block_2 on block_1; the other way is its reaction.
                let f = frames.now.block_contact;
                match (from, on) {
                    (1, 0) => Ok(Value::Vec3(f)),
                    (0, 1) => Ok(Value::Vec3(f.map(|c| -c))),
                    _ => err("contact needs two different blocks".to_string()),
                }
            }
        }
    }

    /// Evaluate to a scalar (components, success metrics).
    pub fn eval_scalar(&self, frames: Frames<'_>) -> Result<f64, EvalError> {
        scalar(self.eval(frames)?, "a component")
    }

    /// A success metric's value: a Scalar as it is, a condition as 1 (holds) or 0.
    pub fn eval_success(&self, frames: Frames<'_>) -> Result<f64, EvalError> {
        match self.eval(frames)? {
            Value::Bool(b) => Ok(if b { 1.0 } else { 0.0 }),
            v => scalar(v, "a success metric"),
        }
    }
}

fn block_index(e: Entity) -> Result<usize, EvalError> {
    match e {
        Entity::Block1 => Ok(0),
        Entity::Block2 => Ok(1),
        other => err(format!("expected a block, got {other:?}")),
    }
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Force directions this far apart or more count as opposite sides of a block: cos 120°.
/// A pinch with one finger against two (the scripted grasp) has its lone finger's force
/// about 180° from each of the pair's.
pub const OPPOSED_COS: f64 = -0.5;

/// Whether two fingertips press on block `b` with at least `least` newtons each from
/// opposite sides (ManiSkill's `is_grasped` for a three-finger hand: force, then direction).
pub fn grasped(forces: &[[[f64; 3]; 2]; 3], b: usize, least: f64) -> bool {
    let mut dirs = [[0.0; 3]; 3];
    let mut n = 0;
    for finger in forces {
        let f = finger[b];
        let m = norm3(f);
        if m >= least && m > 0.0 {
            dirs[n] = [f[0] / m, f[1] / m, f[2] / m];
            n += 1;
        }
    }
    for i in 0..n {
        for j in i + 1..n {
            let c = dirs[i][0] * dirs[j][0] + dirs[i][1] * dirs[j][1] + dirs[i][2] * dirs[j][2];
            if c <= OPPOSED_COS {
                return true;
            }
        }
    }
    false
}

fn binary_op(op: BinaryOp, l: Value, r: Value) -> Result<Value, EvalError> {
    use BinaryOp::*;
    match op {
        Add => zip(l, r, |a, b| a + b),
        Sub => zip(l, r, |a, b| a - b),
        Mul | Div => {
            let f = |a: f64, b: f64| if op == Mul { a * b } else { a / b };
            match (l, r) {
                (Value::Scalar(s), v) if !matches!(v, Value::Bool(_)) && op == Mul => {
                    Ok(map(v, |x| s * x))
                }
                (v, Value::Scalar(s)) if !matches!(v, Value::Bool(_)) => Ok(map(v, |x| f(x, s))),
                (l, r) => err(format!("{op:?} of {l:?} and {r:?}")),
            }
        }
        Lt | Le | Gt | Ge | Eq | Ne => {
            let a = scalar(l, "comparison")?;
            let b = scalar(r, "comparison")?;
            Ok(Value::Bool(match op {
                Lt => a < b,
                Le => a <= b,
                Gt => a > b,
                Ge => a >= b,
                Eq => a == b,
                _ => a != b,
            }))
        }
        And | Or => unreachable!("handled with short-circuit"),
    }
}

/// One reward item with its component resolved to an index.
#[derive(Debug, Clone)]
enum Item {
    Term {
        weight: f64,
        component: usize,
    },
    Gate {
        when: Expr,
        then: Vec<Item>,
        otherwise: Vec<Item>,
    },
}

/// A task's reward, ready to evaluate every control step: the components it uses, the
/// weighted (and gated) sum over them, and a scale applied to the total (the benchmark
/// multiplies rewards by the control period dt).
#[derive(Debug, Clone)]
pub struct RewardProgram {
    names: Vec<String>,
    exprs: Vec<Expr>,
    items: Vec<Item>,
    scale: f64,
}

impl RewardProgram {
    /// Resolve `items` against `components` (name, expression). Unknown names are an error.
    pub fn new(
        components: &[(String, Expr)],
        items: &[RewardItem],
        scale: f64,
    ) -> Result<Self, EvalError> {
        let mut names = Vec::new();
        let mut exprs = Vec::new();
        fn resolve(
            items: &[RewardItem],
            components: &[(String, Expr)],
            names: &mut Vec<String>,
            exprs: &mut Vec<Expr>,
        ) -> Result<Vec<Item>, EvalError> {
            items
                .iter()
                .map(|item| match item {
                    RewardItem::Term { weight, component } => {
                        let index = match names.iter().position(|n| n == component) {
                            Some(i) => i,
                            None => {
                                let (_, expr) =
                                    components.iter().find(|(n, _)| n == component).ok_or_else(
                                        || EvalError(format!("unknown component `{component}`")),
                                    )?;
                                names.push(component.clone());
                                exprs.push(expr.clone());
                                names.len() - 1
                            }
                        };
                        Ok(Item::Term {
                            weight: weight.value,
                            component: index,
                        })
                    }
                    RewardItem::Gate {
                        when,
                        then,
                        otherwise,
                    } => Ok(Item::Gate {
                        when: when.clone(),
                        then: resolve(then, components, names, exprs)?,
                        otherwise: resolve(otherwise, components, names, exprs)?,
                    }),
                })
                .collect()
        }
        let items = resolve(items, components, &mut names, &mut exprs)?;
        Ok(RewardProgram {
            names,
            exprs,
            items,
            scale,
        })
    }

    /// Names of the components this program uses, in first-use order; `contributions` in
    /// [`RewardProgram::eval`] follow this order.
    pub fn component_names(&self) -> &[String] {
        &self.names
    }

    /// Evaluate the step reward. `contributions[i]` receives the scaled, weighted amount
    /// that component i added this step (0 where a gate left it out). Its length must be
    /// `component_names().len()`.
    pub fn eval(&self, frames: Frames<'_>, contributions: &mut [f64]) -> Result<f64, EvalError> {
        if contributions.len() != self.names.len() {
            return err("contributions buffer has the wrong length");
        }
        contributions.iter_mut().for_each(|c| *c = 0.0);
        self.eval_items(&self.items, frames, contributions)?;
        let total: f64 = contributions.iter().sum();
        if !total.is_finite() {
            return err("the reward is not finite");
        }
        Ok(total)
    }

    fn eval_items(
        &self,
        items: &[Item],
        frames: Frames<'_>,
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        for item in items {
            match item {
                Item::Term { weight, component } => {
                    let v = self.exprs[*component].eval_scalar(frames)?;
                    out[*component] += self.scale * weight * v;
                }
                Item::Gate {
                    when,
                    then,
                    otherwise,
                } => {
                    let branch = if boolean(when.eval(frames)?, "a gate")? {
                        then
                    } else {
                        otherwise
                    };
                    self.eval_items(branch, frames, out)?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::Num;
    use crate::reward::BlockState;

    fn num(x: &str) -> Expr {
        Expr::Num {
            value: Num::parse(x).unwrap(),
        }
    }
    fn ent(e: Entity) -> Expr {
        Expr::Entity { entity: e }
    }
    fn call(c: Builtin, args: Vec<Expr>) -> Expr {
        Expr::Call { call: c, args }
    }

    fn obs_with_tips(z: f64) -> Observables {
        let mut o = Observables {
            tips: [[0.0, 0.0, z]; 3],
            ..Default::default()
        };
        o.blocks[1] = BlockState {
            position: [0.0, 0.0, 0.0],
            size: [0.065; 3],
            ..Default::default()
        };
        o.blocks[1].orientation = [0.0, 0.0, 0.0, 1.0];
        o
    }

    #[test]
    fn frobenius_dist_and_delta() {
        let now = obs_with_tips(1.0);
        let prev = obs_with_tips(2.0);
        let d = call(Builtin::Dist, vec![ent(Entity::Tips), ent(Entity::Block2)]);
        let f = Frames {
            now: &now,
            prev: Some(&prev),
            init: &prev,
        };
        assert!((d.eval_scalar(f).unwrap() - 3f64.sqrt()).abs() < 1e-12);
        let delta = call(Builtin::Delta, vec![d.clone()]);
        assert!((delta.eval_scalar(f).unwrap() - (3f64.sqrt() - 2.0 * 3f64.sqrt())).abs() < 1e-12);
        let first = Frames { prev: None, ..f };
        assert_eq!(delta.eval_scalar(first).unwrap(), 0.0);
        let init = call(Builtin::Init, vec![d]);
        assert!((init.eval_scalar(f).unwrap() - 2.0 * 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn contact_is_block_2_on_block_1_and_its_reaction() {
        let now = Observables {
            block_contact: [0.1, -0.2, -0.5],
            ..obs_with_tips(1.0)
        };
        let f = Frames {
            now: &now,
            prev: None,
            init: &now,
        };
        let on_1 = call(
            Builtin::Contact,
            vec![ent(Entity::Block2), ent(Entity::Block1)],
        );
        assert_eq!(on_1.eval(f).unwrap(), Value::Vec3([0.1, -0.2, -0.5]));
        let on_2 = call(
            Builtin::Contact,
            vec![ent(Entity::Block1), ent(Entity::Block2)],
        );
        assert_eq!(on_2.eval(f).unwrap(), Value::Vec3([-0.1, 0.2, 0.5]));
        let itself = call(
            Builtin::Contact,
            vec![ent(Entity::Block1), ent(Entity::Block1)],
        );
        assert!(itself.eval(f).is_err());
    }

    #[test]
    fn gated_program_contributions() {
        let now = obs_with_tips(1.0);
        let f = Frames {
            now: &now,
            prev: None,
            init: &now,
        };
        let comps = vec![("a".to_string(), num("2")), ("b".to_string(), num("3"))];
        let cond = Expr::Binary {
            binary: BinaryOp::Gt,
            lhs: Box::new(Expr::Field {
                of: Box::new(ent(Entity::Block2)),
                axis: Axis::Z,
            }),
            rhs: Box::new(num("0.5")),
        };
        let items = vec![
            RewardItem::Term {
                weight: Num::parse("10").unwrap(),
                component: "a".into(),
            },
            RewardItem::Gate {
                when: cond,
                then: vec![RewardItem::Term {
                    weight: Num::parse("1").unwrap(),
                    component: "b".into(),
                }],
                otherwise: vec![RewardItem::Term {
                    weight: Num::parse("-1").unwrap(),
                    component: "b".into(),
                }],
            },
        ];
        let p = RewardProgram::new(&comps, &items, 0.5).unwrap();
        let mut c = vec![0.0; 2];
        let total = p.eval(f, &mut c).unwrap();
        assert_eq!(c, vec![10.0, -1.5]);
        assert_eq!(total, 8.5);
        assert!(RewardProgram::new(
            &comps,
            &[RewardItem::Term {
                weight: Num::computed(1.0),
                component: "zz".into()
            }],
            1.0
        )
        .is_err());
    }
}
