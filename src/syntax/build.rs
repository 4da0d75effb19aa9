//! pest pairs → [`ast`](super::ast). Expressions are folded with a Pratt parser; numbers are
//! validated here (kept as written, see [`crate::num::Num`]); depth limits are enforced
//! before anything deep is built.

use super::ast::*;
use super::{Rule, SyntaxError, MAX_EXPR_DEPTH, MAX_GATE_DEPTH};
use crate::num::Num;
use pest::iterators::{Pair, Pairs};
use pest::pratt_parser::{Assoc, Op, PrattParser};
use std::sync::LazyLock;

/// Operator precedence, lowest first. `not` binds looser than comparisons (`not a < b` is
/// `not (a < b)`); unary minus binds tighter than `*`; `.x` tightest.
static PRATT: LazyLock<PrattParser<Rule>> = LazyLock::new(|| {
    PrattParser::new()
        .op(Op::infix(Rule::or, Assoc::Left))
        .op(Op::infix(Rule::and, Assoc::Left))
        .op(Op::prefix(Rule::not))
        .op(Op::infix(Rule::lt, Assoc::Left)
            | Op::infix(Rule::le, Assoc::Left)
            | Op::infix(Rule::gt, Assoc::Left)
            | Op::infix(Rule::ge, Assoc::Left)
            | Op::infix(Rule::eq, Assoc::Left)
            | Op::infix(Rule::ne, Assoc::Left))
        .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
        .op(Op::infix(Rule::mul, Assoc::Left) | Op::infix(Rule::div, Assoc::Left))
        .op(Op::prefix(Rule::neg))
        .op(Op::postfix(Rule::field))
});

fn span_of(p: &Pair<'_, Rule>) -> Span {
    let s = p.as_span();
    Span::new(s.start(), s.end())
}

fn ident(p: Pair<'_, Rule>) -> Ident {
    debug_assert_eq!(p.as_rule(), Rule::ident);
    Ident {
        name: p.as_str().to_string(),
        span: span_of(&p),
    }
}

fn number(p: &Pair<'_, Rule>) -> Result<NumLit, SyntaxError> {
    let text = p.as_str();
    let span = span_of(p);
    match Num::parse(text) {
        Some(num) => Ok(NumLit { num, span }),
        None => {
            let digits = text.trim_start_matches('-');
            let (message, help) = if digits.len() > 1
                && digits.starts_with('0')
                && digits.as_bytes()[1].is_ascii_digit()
            {
                (
                    format!("the number `{text}` has a leading zero"),
                    "write it without leading zeros".to_string(),
                )
            } else {
                (
                    format!("the number `{text}` is out of range"),
                    "numbers must fit a 64-bit float (about ±1.8e308)".to_string(),
                )
            };
            Err(SyntaxError {
                code: "kcac::parse::number",
                message,
                span,
                label: "this number".into(),
                help: Some(help),
            })
        }
    }
}

fn too_deep(span: Span, what: &str, limit: usize) -> SyntaxError {
    SyntaxError {
        code: "kcac::limit::too_deep",
        message: format!("{what} nests more than {limit} deep"),
        span,
        label: "too deep".into(),
        help: Some(if what.contains("gate") || what.contains("else when") {
            "flatten it: combine conditions with `and` / `or` instead of nesting gates".into()
        } else {
            "split it into smaller components".into()
        }),
    }
}

type Built = Result<(Expr, usize), SyntaxError>;

fn checked(expr: Expr, depth: usize) -> Built {
    if depth > MAX_EXPR_DEPTH {
        Err(too_deep(expr.span, "this expression", MAX_EXPR_DEPTH))
    } else {
        Ok((expr, depth))
    }
}

/// An `expr` or `term_expr` pair.
fn expr(p: Pair<'_, Rule>) -> Result<Expr, SyntaxError> {
    expr_depth(p).map(|(e, _)| e)
}

fn expr_depth(p: Pair<'_, Rule>) -> Built {
    let inner = p.into_inner();
    // A run of prefix operators recurses inside the Pratt parser: bound it first.
    let mut run = 0usize;
    let mut run_start = 0usize;
    for q in inner.clone() {
        if matches!(q.as_rule(), Rule::neg | Rule::not) {
            if run == 0 {
                run_start = q.as_span().start();
            }
            run += 1;
            if run > MAX_EXPR_DEPTH {
                return Err(too_deep(
                    Span::new(run_start, q.as_span().end()),
                    "this run of unary operators",
                    MAX_EXPR_DEPTH,
                ));
            }
        } else {
            run = 0;
        }
    }
    fold(inner)
}

fn fold(pairs: Pairs<'_, Rule>) -> Built {
    PRATT
        .map_primary(primary)
        .map_prefix(|op, arg| {
            let (arg, depth) = arg?;
            let op_span = span_of(&op);
            let un = if op.as_rule() == Rule::neg {
                UnOp::Neg
            } else {
                UnOp::Not
            };
            let span = op_span.to(arg.span);
            checked(
                Expr {
                    kind: ExprKind::Unary {
                        op: un,
                        op_span,
                        arg: Box::new(arg),
                    },
                    span,
                },
                depth + 1,
            )
        })
        .map_postfix(|of, field| {
            let (of, depth) = of?;
            let name = field
                .into_inner()
                .next()
                .map(ident)
                .expect("field has a name");
            let span = of.span.to(name.span);
            checked(
                Expr {
                    kind: ExprKind::Field {
                        of: Box::new(of),
                        field: name,
                    },
                    span,
                },
                depth + 1,
            )
        })
        .map_infix(|lhs, op, rhs| {
            let (lhs, dl) = lhs?;
            let (rhs, dr) = rhs?;
            let bin = match op.as_rule() {
                Rule::or => BinOp::Or,
                Rule::and => BinOp::And,
                Rule::lt => BinOp::Lt,
                Rule::le => BinOp::Le,
                Rule::gt => BinOp::Gt,
                Rule::ge => BinOp::Ge,
                Rule::eq => BinOp::Eq,
                Rule::ne => BinOp::Ne,
                Rule::add => BinOp::Add,
                Rule::sub => BinOp::Sub,
                Rule::mul => BinOp::Mul,
                _ => BinOp::Div,
            };
            let span = lhs.span.to(rhs.span);
            let kind = ExprKind::Binary {
                op: bin,
                op_span: span_of(&op),
                lhs: Box::new(lhs),
                rhs: Box::new(rhs),
            };
            checked(Expr { kind, span }, dl.max(dr) + 1)
        })
        .parse(pairs)
}

fn primary(p: Pair<'_, Rule>) -> Built {
    let span = span_of(&p);
    match p.as_rule() {
        Rule::number => Ok((
            Expr {
                kind: ExprKind::Num(number(&p)?),
                span,
            },
            1,
        )),
        Rule::name => {
            let id = ident(p.into_inner().next().expect("name has an ident"));
            Ok((
                Expr {
                    kind: ExprKind::Name(id),
                    span,
                },
                1,
            ))
        }
        Rule::paren => {
            let (mut e, depth) = expr_depth(p.into_inner().next().expect("paren has an expr"))?;
            e.span = span;
            Ok((e, depth))
        }
        Rule::call => {
            let mut inner = p.into_inner();
            let func = ident(inner.next().expect("call has a name"));
            let mut args = Vec::new();
            let mut depth = 0;
            for a in inner {
                let (e, d) = expr_depth(a)?;
                depth = depth.max(d);
                args.push(e);
            }
            checked(
                Expr {
                    kind: ExprKind::Call { func, args },
                    span,
                },
                depth + 1,
            )
        }
        Rule::vector => {
            let mut items = Vec::new();
            let mut depth = 0;
            for a in p.into_inner() {
                let (e, d) = expr_depth(a)?;
                depth = depth.max(d);
                items.push(e);
            }
            checked(
                Expr {
                    kind: ExprKind::Vector(items),
                    span,
                },
                depth + 1,
            )
        }
        other => unreachable!("not a primary: {other:?}"),
    }
}

/// `///` lines directly above `start` (no blank line between), joined with `\n`.
fn doc_before(text: &str, start: usize) -> Option<String> {
    let before = &text[..start];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    if !before[line_start..].trim().is_empty() {
        return None;
    }
    let mut lines = Vec::new();
    let mut rest = &before[..line_start];
    while !rest.is_empty() {
        let body = rest.strip_suffix('\n').unwrap_or(rest);
        let from = body.rfind('\n').map_or(0, |i| i + 1);
        let line = body[from..].trim_end_matches('\r').trim_start();
        match line.strip_prefix("///") {
            Some(doc) if !doc.starts_with('/') => {
                lines.push(doc.strip_prefix(' ').unwrap_or(doc).trim_end())
            }
            _ => break,
        }
        rest = &body[..from];
    }
    if lines.is_empty() {
        return None;
    }
    lines.reverse();
    Some(lines.join("\n"))
}

struct Builder<'t> {
    text: &'t str,
    errors: Vec<SyntaxError>,
}

impl<'t> Builder<'t> {
    fn num(&mut self, p: &Pair<'_, Rule>) -> NumLit {
        number(p).unwrap_or_else(|e| {
            self.errors.push(e);
            NumLit {
                num: Num {
                    value: 0.0,
                    text: "0".into(),
                },
                span: span_of(p),
            }
        })
    }

    fn expr(&mut self, p: Pair<'_, Rule>) -> Expr {
        let span = span_of(&p);
        expr(p).unwrap_or_else(|e| {
            self.errors.push(e);
            Expr {
                kind: ExprKind::Num(NumLit {
                    num: Num {
                        value: 0.0,
                        text: "0".into(),
                    },
                    span,
                }),
                span,
            }
        })
    }

    fn item(&mut self, p: Pair<'_, Rule>) -> Item {
        let span = span_of(&p);
        let doc = doc_before(self.text, span.start);
        let kind = match p.as_rule() {
            Rule::import => ItemKind::Import(self.import(p)),
            Rule::scene => ItemKind::Scene(self.scene(p)),
            Rule::component => {
                let mut inner = p.into_inner().skip(1);
                let name = ident(inner.next().expect("component name"));
                let expr = self.expr(inner.next().expect("component expr"));
                ItemKind::Component(Component { name, expr })
            }
            Rule::task => ItemKind::Task(self.task(p)),
            Rule::params => ItemKind::Params(self.params(p)),
            Rule::rules => ItemKind::Rules(self.rules(p)),
            Rule::curriculum => ItemKind::Curriculum(self.curriculum(p)),
            Rule::generate => ItemKind::Generate(self.generate(p)),
            Rule::sweep => ItemKind::Sweep(self.sweep(p)),
            other => unreachable!("not an item: {other:?}"),
        };
        Item { doc, kind, span }
    }

    fn import(&mut self, p: Pair<'_, Rule>) -> Import {
        let string = p.into_inner().nth(1).expect("import has a string");
        let path_span = span_of(&string);
        let body = string.into_inner().next().expect("string body");
        let mut path = String::new();
        let mut chars = body.as_str().char_indices();
        while let Some((i, c)) = chars.next() {
            if c != '\\' {
                path.push(c);
                continue;
            }
            match chars.next() {
                Some((_, '"')) => path.push('"'),
                Some((_, '\\')) => path.push('\\'),
                other => {
                    let at = body.as_span().start() + i;
                    let len = 1 + other.map_or(0, |(_, c)| c.len_utf8());
                    self.errors.push(SyntaxError {
                        code: "kcac::parse::escape",
                        message: "unknown escape in a string".into(),
                        span: Span::new(at, at + len),
                        label: "this escape".into(),
                        help: Some("only `\\\"` and `\\\\` are escapes; write `/` in paths".into()),
                    });
                }
            }
        }
        Import { path, path_span }
    }

    fn scene(&mut self, p: Pair<'_, Rule>) -> Scene {
        let mut inner = p.into_inner();
        let keyword = span_of(&inner.next().expect("scene keyword"));
        let settings = inner
            .map(|s| {
                let span = span_of(&s);
                let mut kv = s.into_inner();
                let key = ident(kv.next().expect("setting key"));
                let v = kv.next().expect("setting value");
                let value = if v.as_rule() == Rule::ident {
                    SettingValue::Word(ident(v))
                } else {
                    SettingValue::Number(self.num(&v))
                };
                Setting { key, value, span }
            })
            .collect();
        Scene { keyword, settings }
    }

    fn task(&mut self, p: Pair<'_, Rule>) -> Task {
        let mut inner = p.into_inner().skip(1).peekable();
        let name = ident(inner.next().expect("task name"));
        let mut extends = None;
        if inner.peek().map(|q| q.as_rule()) == Some(Rule::extends) {
            let e = inner.next().expect("peeked");
            extends = Some(ident(e.into_inner().nth(1).expect("extends name")));
        }
        let mut items = Vec::new();
        for q in inner {
            let span = span_of(&q);
            match q.as_rule() {
                Rule::placement => {
                    let mut parts = q.into_inner();
                    let target = ident(parts.next().expect("placement target"));
                    let expr = self.expr(parts.next().expect("placement expr"));
                    let (mut jitter, mut yaw) = (None, None);
                    for part in parts {
                        let slot = match part.as_rule() {
                            Rule::jitter => &mut jitter,
                            _ => &mut yaw,
                        };
                        let value = part.into_inner().nth(1).expect("jitter or yaw value");
                        *slot = Some(self.num(&value));
                    }
                    items.push(TaskItem::Placement(Placement {
                        target,
                        expr,
                        jitter,
                        yaw,
                        span,
                    }));
                }
                Rule::reward_def => {
                    let mut parts = q.into_inner();
                    let keyword = span_of(&parts.next().expect("reward keyword"));
                    let sum = self.reward_sum(parts.next().expect("reward sum"), 0);
                    items.push(TaskItem::Reward(Reward { keyword, sum, span }));
                }
                Rule::success_def => {
                    let mut parts = q.into_inner();
                    let keyword = span_of(&parts.next().expect("success keyword"));
                    let expr = self.expr(parts.next().expect("success expr"));
                    let mut reduce = None;
                    let mut solved_above = None;
                    for r in parts {
                        match r.as_rule() {
                            Rule::reduce => {
                                let how = match r.as_str() {
                                    "last" => Reduce::Last,
                                    "mean" => Reduce::Mean,
                                    _ => Reduce::Max,
                                };
                                reduce = Some((how, span_of(&r)));
                            }
                            _ => {
                                solved_above =
                                    Some(self.num(&r.into_inner().nth(2).expect("solved value")))
                            }
                        }
                    }
                    items.push(TaskItem::Success(SuccessDef {
                        keyword,
                        expr,
                        reduce,
                        solved_above,
                        span,
                    }));
                }
                Rule::episode_def => {
                    let mut parts = q.into_inner();
                    let keyword = span_of(&parts.next().expect("episode keyword"));
                    let length = self.num(&parts.next().expect("episode length"));
                    let unit_pair = parts.next().expect("episode unit");
                    let unit = if unit_pair.as_str() == "s" {
                        Unit::Seconds
                    } else {
                        Unit::Steps
                    };
                    items.push(TaskItem::Episode(EpisodeDef {
                        keyword,
                        length,
                        unit,
                        unit_span: span_of(&unit_pair),
                        span,
                    }));
                }
                other => unreachable!("not a task item: {other:?}"),
            }
        }
        Task {
            name,
            extends,
            items,
        }
    }

    fn reward_sum(&mut self, p: Pair<'_, Rule>, gate_depth: usize) -> RewardSum {
        let span = span_of(&p);
        let mut items = Vec::new();
        let mut negative = false;
        let mut sign_start = None;
        for q in p.into_inner() {
            let qspan = span_of(&q);
            match q.as_rule() {
                Rule::sign => {
                    negative = q.as_str() == "-";
                    sign_start = Some(qspan.start);
                }
                Rule::gate => {
                    let gate = self.gate(q, gate_depth + 1);
                    let span = Span::new(sign_start.unwrap_or(qspan.start), qspan.end);
                    items.push(SignedItem {
                        negative,
                        item: RewardItem::Gate(gate),
                        span,
                    });
                    negative = false;
                    sign_start = None;
                }
                Rule::reward_term => {
                    let mut weight = None;
                    let mut body = None;
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::number => weight = Some(self.num(&r)),
                            Rule::times => {}
                            _ => body = Some(self.expr(r)),
                        }
                    }
                    let body = body.expect("reward term has a body");
                    let term = Term {
                        weight,
                        body,
                        span: qspan,
                    };
                    let span = Span::new(sign_start.unwrap_or(qspan.start), qspan.end);
                    items.push(SignedItem {
                        negative,
                        item: RewardItem::Term(term),
                        span,
                    });
                    negative = false;
                    sign_start = None;
                }
                other => unreachable!("not a reward item: {other:?}"),
            }
        }
        RewardSum { items, span }
    }

    fn gate(&mut self, p: Pair<'_, Rule>, depth: usize) -> Gate {
        let span = span_of(&p);
        let mut inner = p.into_inner();
        let keyword = span_of(&inner.next().expect("when"));
        if depth == MAX_GATE_DEPTH + 1 {
            self.errors.push(too_deep(
                keyword.to(span),
                "this reward gate",
                MAX_GATE_DEPTH,
            ));
        }
        let cond = self.expr(inner.next().expect("gate condition"));
        let then = self.reward_sum(inner.next().expect("gate body"), depth);
        // `else when` links, then an optional final `else { }`, folded from the end.
        let mut links = Vec::new();
        let mut last_else = None;
        for q in inner {
            match q.as_rule() {
                Rule::else_when => links.push(q),
                _ => last_else = Some(q),
            }
        }
        let mut otherwise = last_else.map(|q| {
            let body = q.into_inner().nth(1).expect("else body");
            self.reward_sum(body, depth + links.len())
        });
        for (i, link) in links.into_iter().enumerate().rev() {
            let link_span = span_of(&link);
            let mut parts = link.into_inner();
            parts.next(); // else
            let when = span_of(&parts.next().expect("when"));
            let link_depth = depth + i + 1;
            if link_depth == MAX_GATE_DEPTH + 1 {
                self.errors
                    .push(too_deep(when, "this chain of `else when`", MAX_GATE_DEPTH));
            }
            let cond = self.expr(parts.next().expect("else-when condition"));
            let then = self.reward_sum(parts.next().expect("else-when body"), link_depth);
            let gate_span = Span::new(
                when.start,
                otherwise
                    .as_ref()
                    .map_or(link_span.end, |o| o.span.end.max(link_span.end)),
            );
            let gate = Gate {
                keyword: when,
                cond,
                then,
                otherwise: otherwise.take(),
                span: gate_span,
            };
            otherwise = Some(RewardSum {
                items: vec![SignedItem {
                    negative: false,
                    item: RewardItem::Gate(gate),
                    span: gate_span,
                }],
                span: gate_span,
            });
        }
        Gate {
            keyword,
            cond,
            then,
            otherwise,
            span,
        }
    }

    fn params(&mut self, p: Pair<'_, Rule>) -> Params {
        let mut inner = p.into_inner().skip(1);
        let name = ident(inner.next().expect("params name"));
        let entries = inner
            .map(|e| {
                let span = span_of(&e);
                let mut kv = e.into_inner();
                let key = ident(kv.next().expect("param key"));
                let v = kv.next().expect("param value");
                let vspan = span_of(&v);
                let value = match v.as_rule() {
                    Rule::auto => {
                        let init = v.into_inner().nth(1).map(|n| self.num(&n));
                        ParamValue::Auto { init, span: vspan }
                    }
                    Rule::number_list => ParamValue::List {
                        items: v.into_inner().map(|n| self.num(&n)).collect(),
                        span: vspan,
                    },
                    Rule::ident => ParamValue::Word(ident(v)),
                    _ => ParamValue::Number(self.num(&v)),
                };
                ParamEntry { key, value, span }
            })
            .collect();
        Params { name, entries }
    }

    fn rules(&mut self, p: Pair<'_, Rule>) -> Rules {
        let mut inner = p.into_inner().skip(1);
        let name = ident(inner.next().expect("rules name"));
        let mut metrics = Vec::new();
        let mut arms = Vec::new();
        for q in inner {
            let span = span_of(&q);
            if q.as_rule() == Rule::rules_metric {
                metrics.push(ident(q.into_inner().nth(1).expect("metric name")));
                continue;
            }
            let mut parts = q.into_inner().skip(1);
            let cond_pair = parts.next().expect("rule condition");
            let cond_span = span_of(&cond_pair);
            let cond = match cond_pair.as_rule() {
                Rule::cmp_cond => {
                    let mut c = cond_pair.into_inner();
                    let op = cmp_op(c.next().expect("cmp op").as_str());
                    let bound = self.num(&c.next().expect("bound"));
                    RuleCond::Cmp {
                        op,
                        bound,
                        span: cond_span,
                    }
                }
                _ => {
                    let range = cond_pair.into_inner().nth(1).expect("range");
                    let mut c = range.clone().into_inner();
                    if range.as_rule() == Rule::dots_range {
                        let lo = self.num(&c.next().expect("lo"));
                        let closed = c.next().expect("range op").as_str() == "..=";
                        let hi = self.num(&c.next().expect("hi"));
                        RuleCond::Range {
                            lo,
                            lo_inclusive: true,
                            hi,
                            hi_inclusive: closed,
                            span: cond_span,
                        }
                    } else {
                        let lo_inclusive = c.next().expect("open").as_str() == "[";
                        let lo = self.num(&c.next().expect("lo"));
                        let hi = self.num(&c.next().expect("hi"));
                        let hi_inclusive = c.next().expect("close").as_str() == "]";
                        RuleCond::Range {
                            lo,
                            lo_inclusive,
                            hi,
                            hi_inclusive,
                            span: cond_span,
                        }
                    }
                }
            };
            let actions = parts
                .map(|a| {
                    let aspan = span_of(&a);
                    let rule = a.as_rule();
                    let mut x = a.into_inner().skip(1);
                    let arg = x.next().expect("action argument");
                    if rule == Rule::after_action {
                        RuleAction::After {
                            episodes: self.num(&arg),
                            span: aspan,
                        }
                    } else {
                        RuleAction::Next {
                            params: ident(arg),
                            span: aspan,
                        }
                    }
                })
                .collect();
            arms.push(RuleArm {
                cond,
                actions,
                span,
                doc: doc_before(self.text, span.start),
            });
        }
        Rules {
            name,
            metrics,
            arms,
        }
    }

    fn curriculum(&mut self, p: Pair<'_, Rule>) -> Curriculum {
        let mut inner = p.into_inner().skip(1);
        let name = ident(inner.next().expect("curriculum name"));
        let mut items = Vec::new();
        for q in inner {
            let span = span_of(&q);
            match q.as_rule() {
                Rule::uses_rules => items.push(CurriculumItem::Rules {
                    name: ident(q.into_inner().nth(1).expect("name")),
                    span,
                }),
                Rule::uses_default => items.push(CurriculumItem::Default {
                    name: ident(q.into_inner().nth(1).expect("name")),
                    span,
                }),
                Rule::stage => {
                    let (stage, wide) = self.stage(q);
                    items.push(CurriculumItem::Stage(stage));
                    items.extend(wide.into_iter().map(CurriculumItem::Transfer));
                }
                Rule::seeds => {
                    let v = q.into_inner().nth(1).expect("seeds value");
                    let vspan = span_of(&v);
                    let seeds = if v.as_rule() == Rule::number_list {
                        Seeds::List {
                            items: v.into_inner().map(|n| self.num(&n)).collect(),
                            span: vspan,
                        }
                    } else {
                        Seeds::Count {
                            count: self.num(&v),
                            span: vspan,
                        }
                    };
                    items.push(CurriculumItem::Seeds(seeds));
                }
                Rule::transfer => items.push(CurriculumItem::Transfer(transfer(q))),
                Rule::evaluate => {
                    let v = q.into_inner().nth(1).expect("evaluate body");
                    let eval = if v.as_rule() == Rule::k_never {
                        Evaluate::Never { span }
                    } else {
                        let nums: Vec<Pair<'_, Rule>> = v
                            .into_inner()
                            .filter(|n| n.as_rule() == Rule::number)
                            .collect();
                        Evaluate::Every {
                            every: self.num(&nums[0]),
                            episodes: self.num(&nums[1]),
                            span,
                        }
                    };
                    items.push(CurriculumItem::Evaluate(eval));
                }
                other => unreachable!("not a curriculum item: {other:?}"),
            }
        }
        Curriculum { name, items }
    }

    /// A stage, and any `transfer` that followed it on a line of its own (those are
    /// curriculum-wide: the grammar cannot see line breaks, so the builder routes them).
    fn stage(&mut self, p: Pair<'_, Rule>) -> (Stage, Vec<TransferSpec>) {
        let mut inner = p.into_inner();
        let keyword = span_of(&inner.next().expect("stage keyword"));
        let task = ident(inner.next().expect("stage task"));
        let mut mods = Vec::new();
        let mut wide = Vec::new();
        let mut prev_end = task.span.end;
        let mut end = task.span.end;
        for m in inner {
            let mspan = span_of(&m);
            match m.as_rule() {
                Rule::for_length => {
                    let n = m.into_inner().nth(1).expect("for count");
                    mods.push(StageMod::For {
                        episodes: self.num(&n),
                        span: mspan,
                    });
                }
                Rule::until_length => {
                    let mut u = m.into_inner().skip(1);
                    let metric = ident(u.next().expect("metric"));
                    let op = cmp_op(u.next().expect("cmp").as_str());
                    let threshold = self.num(&u.next().expect("threshold"));
                    let window = self.num(&u.nth(1).expect("window"));
                    let at_most = u
                        .nth(1)
                        .map(|a| self.num(&a.into_inner().nth(2).expect("at most count")));
                    mods.push(StageMod::Until(Until {
                        metric,
                        op,
                        threshold,
                        window,
                        at_most,
                        span: mspan,
                    }));
                }
                Rule::with_params => {
                    let params = ident(m.into_inner().nth(1).expect("with name"));
                    mods.push(StageMod::With {
                        params,
                        span: mspan,
                    });
                }
                _ => {
                    let spec = transfer(m);
                    if self.text[prev_end..mspan.start].contains('\n') {
                        wide.push(spec);
                        prev_end = mspan.end;
                        continue;
                    }
                    mods.push(StageMod::Transfer(spec));
                }
            }
            prev_end = mspan.end;
            end = mspan.end;
        }
        (
            Stage {
                task,
                mods,
                span: Span::new(keyword.start, end),
                keyword,
            },
            wide,
        )
    }

    fn generate(&mut self, p: Pair<'_, Rule>) -> Generate {
        let mut inner = p.into_inner().skip(1);
        let name = ident(inner.next().expect("generate name"));
        let mut items = Vec::new();
        for q in inner {
            let span = span_of(&q);
            let rule = q.as_rule();
            let mut parts = q.into_inner();
            items.push(match rule {
                Rule::gen_target => GenerateItem::Target {
                    task: ident(parts.nth(1).expect("target")),
                    span,
                },
                Rule::gen_from => GenerateItem::From {
                    tasks: parts.skip(1).map(ident).collect(),
                    span,
                },
                Rule::uses_rules => GenerateItem::Rules {
                    name: ident(parts.nth(1).expect("rules")),
                    span,
                },
                _ => GenerateItem::MaxStages {
                    count: self.num(&parts.nth(2).expect("count")),
                    span,
                },
            });
        }
        Generate { name, items }
    }
}

fn cmp_op(s: &str) -> CmpOp {
    match s {
        "<" => CmpOp::Lt,
        "<=" => CmpOp::Le,
        ">" => CmpOp::Gt,
        _ => CmpOp::Ge,
    }
}

fn transfer(p: Pair<'_, Rule>) -> TransferSpec {
    let span = span_of(&p);
    TransferSpec {
        items: p.into_inner().skip(1).map(ident).collect(),
        span,
    }
}

pub(super) fn build_file(mut pairs: Pairs<'_, Rule>, text: &str) -> Result<File, Vec<SyntaxError>> {
    let file = pairs.next().expect("a file pair");
    let mut b = Builder {
        text,
        errors: Vec::new(),
    };
    let items = file
        .into_inner()
        .filter(|p| p.as_rule() != Rule::EOI)
        .map(|p| b.item(p))
        .collect();
    if b.errors.is_empty() {
        Ok(File { items })
    } else {
        Err(b.errors)
    }
}

// ---------------------------------------------------------------------------------------
// Sweeps (docs/sweeps.md).

impl Builder<'_> {
    fn sweep(&mut self, p: Pair<'_, Rule>) -> Sweep {
        let mut inner = p.into_inner().skip(1);
        let name = ident(inner.next().expect("sweep name"));
        let mut items = Vec::new();
        for q in inner {
            let span = span_of(&q);
            let item = match q.as_rule() {
                Rule::sweep_base => SweepItem::Curriculum {
                    name: ident(q.into_inner().nth(1).expect("curriculum name")),
                    span,
                },
                Rule::sweep_stage => {
                    let mut s = q.into_inner().skip(1);
                    let task = ident(s.next().expect("stage task"));
                    let axis = s.next().expect("for or with");
                    let is_for = axis.as_rule() == Rule::sweep_for;
                    let list = axis.into_inner().nth(1).expect("value list");
                    let list_span = span_of(&list);
                    if is_for {
                        SweepItem::StageLength {
                            task,
                            values: list.into_inner().map(|n| self.num(&n)).collect(),
                            list: list_span,
                            span,
                        }
                    } else {
                        SweepItem::StageParams {
                            task,
                            values: list.into_inner().map(ident).collect(),
                            list: list_span,
                            span,
                        }
                    }
                }
                Rule::sweep_rules => {
                    let list = q.into_inner().nth(1).expect("rules list");
                    SweepItem::Rules {
                        list: span_of(&list),
                        values: list.into_inner().map(ident).collect(),
                        span,
                    }
                }
                Rule::seeds => {
                    let v = q.into_inner().nth(1).expect("seeds value");
                    let vspan = span_of(&v);
                    SweepItem::Seeds(if v.as_rule() == Rule::number_list {
                        Seeds::List {
                            items: v.into_inner().map(|n| self.num(&n)).collect(),
                            span: vspan,
                        }
                    } else {
                        Seeds::Count {
                            count: self.num(&v),
                            span: vspan,
                        }
                    })
                }
                other => unreachable!("not a sweep item: {other:?}"),
            };
            items.push(item);
        }
        Sweep { name, items }
    }
}
