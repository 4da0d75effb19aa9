//! Tasks: placements, the reward's shape (constants times components, in gates), the
//! success metric, the episode length, and `extends` (cycles, effective values).

use super::checker::{Checker, Kind};
use super::expr::one;
use super::model::{self, EpisodeUnit, Loc, Reduce, Type};
use crate::num::Num;
use crate::reward::{Entity, RewardItem};
use crate::syntax::ast::{self, BinOp, ExprKind, TaskItem};

/// What a task writes itself (before `extends`); each part absent when not written or
/// when it had errors.
#[derive(Default, Clone)]
struct Own {
    placements: Vec<model::Placement>,
    reward: Option<(Vec<RewardItem>, Loc)>,
    success: Option<model::Success>,
    episode: Option<model::Episode>,
    /// False when any part had an error (the task yields no model then).
    ok: bool,
}

impl Checker<'_> {
    pub(crate) fn tasks_pass(&mut self, scene: &model::Scene) -> Vec<Option<model::Task>> {
        let own: Vec<Own> = (0..self.tasks.len())
            .map(|i| self.own_task(i, scene))
            .collect();
        // Parents, with unknown parents reported; cycles found by walking up.
        let mut parent: Vec<Option<usize>> = vec![None; self.tasks.len()];
        let mut parent_ok = vec![true; self.tasks.len()];
        for i in 0..self.tasks.len() {
            let d = self.tasks[i];
            if let Some(ext) = &d.node.extends {
                match self.lookup(Kind::Task, &ext.name) {
                    Some(p) => {
                        self.used.insert((Kind::Task, ext.name.clone()));
                        parent[i] = Some(p);
                    }
                    None => {
                        self.unknown(Kind::Task, d.file, ext);
                        parent_ok[i] = false;
                    }
                }
            }
        }
        let mut in_cycle = vec![false; self.tasks.len()];
        for i in 0..self.tasks.len() {
            let mut seen = vec![i];
            let mut at = i;
            while let Some(p) = parent[at] {
                if p == i {
                    // Report each cycle once, at its last-declared member.
                    if seen.iter().any(|&t| t > i) {
                        in_cycle[i] = true;
                        break;
                    }
                    let names: Vec<String> = seen
                        .iter()
                        .chain(std::iter::once(&i))
                        .map(|&t| self.tasks[t].node.name.name.clone())
                        .collect();
                    let d = self.tasks[i];
                    let ext = d.node.extends.as_ref().expect("has a parent");
                    self.error(
                        "kcac::task::extends_cycle",
                        d.file,
                        ext.span,
                        format!("`{}` extends itself: {}", d.node.name.name, names.join(" extends ")),
                        "this `extends` closes the cycle",
                    )
                    .help = Some("a task may extend another, but the chain must end in a task without `extends`".into());
                    in_cycle[i] = true;
                    break;
                }
                if seen.contains(&p) {
                    break; // a cycle above us, reported at its own members
                }
                seen.push(p);
                at = p;
            }
        }
        (0..self.tasks.len())
            .map(|i| self.effective(i, &own, &parent, &parent_ok, &in_cycle))
            .collect()
    }

    fn effective(
        &mut self,
        i: usize,
        own: &[Own],
        parent: &[Option<usize>],
        parent_ok: &[bool],
        in_cycle: &[bool],
    ) -> Option<model::Task> {
        // The chain from the root ancestor down to i.
        let mut chain = vec![i];
        let mut at = i;
        while let Some(p) = parent[at] {
            if chain.contains(&p) || in_cycle[p] {
                return None;
            }
            chain.push(p);
            at = p;
        }
        if chain.iter().any(|&t| !own[t].ok || !parent_ok[t]) || in_cycle[i] {
            return None;
        }
        chain.reverse();
        let mut placements: Vec<model::Placement> = Vec::new();
        let mut reward = None;
        let mut success = None;
        let mut episode = None;
        for &t in &chain {
            for p in &own[t].placements {
                match placements.iter_mut().find(|q| q.entity == p.entity) {
                    Some(q) => *q = p.clone(),
                    None => placements.push(p.clone()),
                }
            }
            if own[t].reward.is_some() {
                reward = own[t].reward.clone();
            }
            if own[t].success.is_some() {
                success = own[t].success.clone();
            }
            if own[t].episode.is_some() {
                episode = own[t].episode.clone();
            }
        }
        let d = self.tasks[i];
        let name = &d.node.name;
        let inherited = if chain.len() > 1 {
            " (nor does any task it extends)"
        } else {
            ""
        };
        let Some((reward, reward_loc)) = reward else {
            self.error(
                "kcac::task::missing",
                d.file,
                name.span,
                format!("the task `{}` has no reward", name.name),
                format!("no `reward = ...` here{inherited}"),
            )
            .help =
                Some("add `reward = w component + ...`, e.g. `reward = -750 end + 1 goal2`".into());
            return None;
        };
        let Some(success) = success else {
            self.error(
                "kcac::task::missing",
                d.file,
                name.span,
                format!("the task `{}` has no success metric", name.name),
                format!("no `success = ...` here{inherited}"),
            )
            .help = Some(
                "add `success = <component or Scalar expression>`, e.g. `success = goal2`".into(),
            );
            return None;
        };
        let episode = episode.unwrap_or(model::Episode {
            length: Num {
                value: 20.0,
                text: "20".into(),
            },
            unit: EpisodeUnit::Seconds,
            loc: None,
        });
        Some(model::Task {
            name: name.name.clone(),
            doc: d.item.doc.clone(),
            extends: d.node.extends.as_ref().map(|e| e.name.clone()),
            placements,
            reward,
            reward_loc,
            success,
            episode,
            loc: self.loc(d.file, name.span),
        })
    }

    fn own_task(&mut self, i: usize, scene: &model::Scene) -> Own {
        let d = self.tasks[i];
        let file = d.file;
        let mut own = Own {
            ok: true,
            ..Own::default()
        };
        let mut seen_reward: Option<crate::syntax::Span> = None;
        let mut seen_success: Option<crate::syntax::Span> = None;
        let mut seen_episode: Option<crate::syntax::Span> = None;
        let mut seen_place: Vec<(Entity, crate::syntax::Span)> = Vec::new();
        for item in &d.node.items {
            match item {
                TaskItem::Placement(p) => {
                    let entity = Entity::from_name(&p.target.name);
                    let Some(entity) = entity.filter(|e| e.is_block() || e.is_goal()) else {
                        let help =
                            "placements set `block_1`, `block_2`, `goal_1` or `goal_2`".to_string();
                        let (code, message) = match entity {
                            Some(_) => (
                                "kcac::task::placement",
                                format!("`{}` cannot be placed", p.target.name),
                            ),
                            None => (
                                "kcac::name::unknown",
                                format!("unknown entity `{}`", p.target.name),
                            ),
                        };
                        let suggestion = super::checker::did_you_mean(
                            &p.target.name,
                            &["block_1", "block_2", "goal_1", "goal_2"],
                        );
                        self.error(code, file, p.target.span, message, "not a block or a goal")
                            .help = Some(match suggestion {
                            Some(s) => format!("did you mean `{s}`? {help}"),
                            None => help,
                        });
                        own.ok = false;
                        continue;
                    };
                    if let Some((_, first)) = seen_place.iter().find(|(e, _)| *e == entity) {
                        let first = *first;
                        self.error(
                            "kcac::task::duplicate",
                            file,
                            p.target.span,
                            format!("`{}` is placed twice in this task", p.target.name),
                            "placed again here",
                        )
                        .secondary
                        .push(super::diagnostic::Label {
                            span: first,
                            text: "first placed here".into(),
                        });
                        own.ok = false;
                        continue;
                    }
                    seen_place.push((entity, p.target.span));
                    let position = match self.expr(file, &p.expr) {
                        Some(l) if l.ty == Type::Vec3 => Some(l.expr),
                        Some(l) => {
                            self.error(
                                "kcac::type::mismatch",
                                file,
                                p.expr.span,
                                format!("a placement is a position (Vec3), found {}", l.ty.name()),
                                format!("this is {}", l.ty.name()),
                            )
                            .help = Some("e.g. `goal_2 = goal_1 + [0, 0, 0.065]`".into());
                            None
                        }
                        None => None,
                    };
                    if let Some(j) = &p.jitter {
                        if j.num.value < 0.0 {
                            self.range(
                                file,
                                j.span,
                                "`jitter` is a radius in metres and cannot be negative",
                            );
                            own.ok = false;
                        }
                    }
                    if let Some(y) = &p.yaw {
                        if !(0.0..=crate::vocab::MAX_YAW_DEG).contains(&y.num.value) {
                            self.range(
                                file,
                                y.span,
                                "`yaw` is the largest turn about z in degrees, from 0 to 180",
                            );
                            own.ok = false;
                        }
                    }
                    match position {
                        Some(position) => own.placements.push(model::Placement {
                            entity,
                            position,
                            jitter: p.jitter.as_ref().map(|j| j.num.clone()),
                            yaw: p.yaw.as_ref().map(|y| y.num.clone()),
                            loc: self.loc(file, p.span),
                        }),
                        None => own.ok = false,
                    }
                }
                TaskItem::Reward(r) => {
                    if self.once(file, &mut seen_reward, r.keyword, "reward") {
                        own.ok = false;
                        continue;
                    }
                    match self.reward_sum(file, &r.sum, false) {
                        Some(items) => own.reward = Some((items, self.loc(file, r.span))),
                        None => own.ok = false,
                    }
                }
                TaskItem::Success(s) => {
                    if self.once(file, &mut seen_success, s.keyword, "success") {
                        own.ok = false;
                        continue;
                    }
                    let expr = match self.expr(file, &s.expr) {
                        // A condition counts as 1 when it holds and 0 otherwise.
                        Some(l) if matches!(l.ty, Type::Scalar | Type::Bool) => Some(l.expr),
                        Some(l) => {
                            self.error(
                                "kcac::type::mismatch",
                                file,
                                s.expr.span,
                                format!(
                                    "a success metric is a Scalar or a condition, found {}",
                                    l.ty.name()
                                ),
                                format!("this is {}", l.ty.name()),
                            )
                            .help = Some(
                                "e.g. `success = goal2` or `success = dist(tips, block_2) < 0.09`"
                                    .into(),
                            );
                            None
                        }
                        None => None,
                    };
                    let Some(expr) = expr else {
                        own.ok = false;
                        continue;
                    };
                    let reduce = match s.reduce.map(|(r, _)| r) {
                        None | Some(ast::Reduce::Last) => Reduce::Last,
                        Some(ast::Reduce::Mean) => Reduce::Mean,
                        Some(ast::Reduce::Max) => Reduce::Max,
                    };
                    let solved_above =
                        s.solved_above
                            .as_ref()
                            .map(|n| n.num.clone())
                            .unwrap_or(Num {
                                value: 0.9,
                                text: "0.9".into(),
                            });
                    own.success = Some(model::Success {
                        expr,
                        reduce,
                        solved_above,
                        loc: self.loc(file, s.span),
                    });
                }
                TaskItem::Episode(e) => {
                    if self.once(file, &mut seen_episode, e.keyword, "episode") {
                        own.ok = false;
                        continue;
                    }
                    let v = e.length.num.value;
                    let unit = match e.unit {
                        ast::Unit::Seconds => EpisodeUnit::Seconds,
                        ast::Unit::Steps => EpisodeUnit::Steps,
                    };
                    let bad = match unit {
                        EpisodeUnit::Steps => {
                            !(v >= 1.0 && v.fract() == 0.0 && v <= u32::MAX as f64)
                        }
                        EpisodeUnit::Seconds => {
                            !(v >= scene.control_dt() && v / scene.control_dt() <= u32::MAX as f64)
                        }
                    };
                    if bad {
                        let what = match unit {
                            EpisodeUnit::Steps => "an episode's length in steps is a positive whole number".to_string(),
                            EpisodeUnit::Seconds => format!(
                                "an episode lasts at least one control step ({} s at this scene's rate)",
                                scene.control_dt()
                            ),
                        };
                        self.range(file, e.length.span, &what);
                        own.ok = false;
                        continue;
                    }
                    own.episode = Some(model::Episode {
                        length: e.length.num.clone(),
                        unit,
                        loc: Some(self.loc(file, e.span)),
                    });
                }
            }
        }
        own
    }

    /// Report a second `reward`/`success`/`episode` in one task; true if it was one.
    fn once(
        &mut self,
        file: usize,
        seen: &mut Option<crate::syntax::Span>,
        at: crate::syntax::Span,
        what: &str,
    ) -> bool {
        if let Some(first) = *seen {
            self.error(
                "kcac::task::duplicate",
                file,
                at,
                format!("this task has two `{what}` lines"),
                "written again here",
            )
            .secondary
            .push(super::diagnostic::Label {
                span: first,
                text: "first written here".into(),
            });
            return true;
        }
        *seen = Some(at);
        false
    }

    pub(crate) fn range(&mut self, file: usize, span: crate::syntax::Span, what: &str) {
        self.error(
            "kcac::value::range",
            file,
            span,
            what.to_string(),
            "out of range",
        );
    }

    /// Lower a reward sum; `negate` flips every weight (a `-` before a gate).
    fn reward_sum(
        &mut self,
        file: usize,
        sum: &ast::RewardSum,
        negate: bool,
    ) -> Option<Vec<RewardItem>> {
        let mut out = Vec::new();
        let mut ok = true;
        for item in &sum.items {
            let neg = item.negative != negate;
            match &item.item {
                ast::RewardItem::Term(t) => match self.term(file, t, neg) {
                    Some(x) => out.push(x),
                    None => ok = false,
                },
                ast::RewardItem::Gate(g) => {
                    let when = match self.expr(file, &g.cond) {
                        Some(l) if l.ty == Type::Bool => Some(l.expr),
                        Some(l) => {
                            self.error(
                                "kcac::type::mismatch",
                                file,
                                g.cond.span,
                                format!("a gate's condition is a Bool, found {}", l.ty.name()),
                                format!("this is {}", l.ty.name()),
                            )
                            .help = Some(
                                "compare it, e.g. `when dist(block_1, goal_1) > 0.02 { ... }`"
                                    .into(),
                            );
                            None
                        }
                        None => None,
                    };
                    let then = self.reward_sum(file, &g.then, neg);
                    let otherwise = match &g.otherwise {
                        Some(o) => self.reward_sum(file, o, neg),
                        None => Some(Vec::new()),
                    };
                    match (when, then, otherwise) {
                        (Some(when), Some(then), Some(otherwise)) => out.push(RewardItem::Gate {
                            when,
                            then,
                            otherwise,
                        }),
                        _ => ok = false,
                    }
                }
            }
        }
        ok.then_some(out)
    }

    fn term(&mut self, file: usize, t: &ast::Term, neg: bool) -> Option<RewardItem> {
        let num_of = |e: &ast::Expr| match &e.kind {
            ExprKind::Num(n) => Some(n.num.clone()),
            _ => None,
        };
        let name_of = |e: &ast::Expr| match &e.kind {
            ExprKind::Name(id) => Some(id.clone()),
            _ => None,
        };
        let shape = match (&t.weight, &t.body.kind) {
            (w, ExprKind::Name(id)) => Some((
                w.as_ref().map(|w| w.num.clone()).unwrap_or_else(one),
                id.clone(),
            )),
            (
                None,
                ExprKind::Binary {
                    op: BinOp::Mul,
                    lhs,
                    rhs,
                    ..
                },
            ) => match (num_of(lhs), name_of(rhs), name_of(lhs), num_of(rhs)) {
                (Some(w), Some(id), _, _) | (_, _, Some(id), Some(w)) => Some((w, id)),
                _ => None,
            },
            _ => None,
        };
        let Some((weight, id)) = shape else {
            let text = self.files[file].slice(t.body.span).to_string();
            let example = if text.len() <= 60 && !text.contains('\n') {
                text
            } else {
                "...".to_string()
            };
            self.error(
                "kcac::reward::term",
                file,
                t.span,
                "a reward term must be a constant times a component",
                "not `weight component`",
            )
            .help = Some(format!(
                "declare it as a component: `component name = {example}`, then write `w name` here (components are what similarity compares)"
            ));
            return None;
        };
        if self.lookup(Kind::Component, &id.name).is_none() {
            if Entity::from_name(&id.name).is_some() {
                self.error(
                    "kcac::reward::term",
                    file,
                    id.span,
                    format!(
                        "`{}` is an entity; a reward term names a component",
                        id.name
                    ),
                    "an entity, not a component",
                )
                .help = Some(format!(
                    "declare it as a component, e.g. `component c = {}.z`, then write `w c`",
                    id.name
                ));
            } else {
                self.unknown(Kind::Component, file, &id);
            }
            return None;
        }
        self.used.insert((Kind::Component, id.name.clone()));
        let weight = if neg { weight.negated() } else { weight };
        Some(RewardItem::Term {
            weight,
            component: id.name,
        })
    }
}
