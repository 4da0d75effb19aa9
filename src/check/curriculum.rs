//! Curricula (stages, lengths, params, seeds, transfer, evaluation) and generate blocks.

use super::checker::{did_you_mean, Checker, Kind};
use super::model::{self, Cmp, Length, Metric};
use crate::syntax::ast::{self, CmpOp, CurriculumItem, GenerateItem, NumLit, StageMod};
use crate::syntax::Span;

const TRANSFER_ITEMS: [&str; 5] = ["weights", "alpha", "optimizer", "buffer", "none"];

impl Checker<'_> {
    fn whole_count(&mut self, file: usize, n: &NumLit, lo: f64, what: &str) -> Option<u32> {
        let v = n.num.value;
        if v.fract() == 0.0 && v >= lo && v <= u32::MAX as f64 {
            Some(v as u32)
        } else {
            let limit = if v > u32::MAX as f64 {
                format!(" and at most {}", u32::MAX)
            } else {
                String::new()
            };
            self.range(
                file,
                n.span,
                &format!("{what}{limit}, found {}", n.num.text),
            );
            None
        }
    }

    /// Report a setting written twice in one block; true when `seen` already had one.
    fn twice(
        &mut self,
        code: &'static str,
        file: usize,
        seen: &mut Option<Span>,
        at: Span,
        what: &str,
    ) -> bool {
        if let Some(first) = *seen {
            self.again(code, file, first, at, format!("`{what}` is written twice"));
            return true;
        }
        *seen = Some(at);
        false
    }

    fn uses(&mut self, kind: Kind, file: usize, id: &ast::Ident) -> Option<String> {
        if self.lookup(kind, &id.name).is_some() {
            self.used.insert((kind, id.name.clone()));
            Some(id.name.clone())
        } else {
            self.unknown(kind, file, id);
            None
        }
    }

    fn transfer(&mut self, file: usize, t: &ast::TransferSpec) -> Option<model::Transfer> {
        let mut x = model::Transfer {
            weights: false,
            alpha: false,
            optimizer: false,
            buffer: false,
        };
        let mut ok = true;
        let mut seen: Vec<&str> = Vec::new();
        for item in &t.items {
            let name = item.name.as_str();
            if !TRANSFER_ITEMS.contains(&name) {
                let help = match did_you_mean(name, &TRANSFER_ITEMS) {
                    Some(s) => format!("did you mean `{s}`? What can transfer: weights, alpha, optimizer, buffer (or none)"),
                    None => "what can transfer: weights, alpha, optimizer, buffer (or none)".into(),
                };
                self.error(
                    "kcac::curriculum::transfer",
                    file,
                    item.span,
                    format!("`{name}` cannot be transferred"),
                    "unknown",
                )
                .help = Some(help);
                ok = false;
                continue;
            }
            if seen.contains(&name) {
                self.error(
                    "kcac::curriculum::transfer",
                    file,
                    item.span,
                    format!("`{name}` is listed twice"),
                    "again here",
                );
                ok = false;
                continue;
            }
            seen.push(name);
            match name {
                "weights" => x.weights = true,
                "alpha" => x.alpha = true,
                "optimizer" => x.optimizer = true,
                "buffer" => x.buffer = true,
                _ => {}
            }
        }
        if seen.contains(&"none") && seen.len() > 1 {
            self.error(
                "kcac::curriculum::transfer",
                file,
                t.span,
                "`none` cannot be combined with other items",
                "contradictory",
            )
            .help = Some("write `transfer none` alone, or list what crosses".into());
            ok = false;
        }
        ok.then_some(x)
    }

    pub(crate) fn curricula_pass(&mut self) -> Vec<model::Curriculum> {
        let mut out = Vec::new();
        for i in 0..self.curricula.len() {
            let d = self.curricula[i];
            let file = d.file;
            let mut c = model::Curriculum {
                name: d.node.name.name.clone(),
                doc: d.item.doc.clone(),
                rules: None,
                default: None,
                stages: Vec::new(),
                seeds: model::DEFAULT_SEEDS.to_vec(),
                transfer: None,
                evaluation: model::DEFAULT_EVALUATION,
                loc: self.loc(file, d.node.name.span),
            };
            let (mut s_rules, mut s_default, mut s_seeds, mut s_transfer, mut s_eval) =
                (None, None, None, None, None);
            let mut stages: Vec<&ast::Stage> = Vec::new();
            const DUP: &str = "kcac::curriculum::duplicate";
            for item in &d.node.items {
                match item {
                    CurriculumItem::Rules { name, span } => {
                        if !self.twice(DUP, file, &mut s_rules, *span, "rules") {
                            c.rules = self.uses(Kind::Rules, file, name).map(|name| model::Named {
                                name,
                                loc: self.loc(file, *span),
                            });
                        }
                    }
                    CurriculumItem::Default { name, span } => {
                        if !self.twice(DUP, file, &mut s_default, *span, "default") {
                            c.default =
                                self.uses(Kind::Params, file, name)
                                    .map(|name| model::Named {
                                        name,
                                        loc: self.loc(file, *span),
                                    });
                        }
                    }
                    CurriculumItem::Stage(s) => stages.push(s),
                    CurriculumItem::Seeds(s) => {
                        if !self.twice(DUP, file, &mut s_seeds, s.span(), "seeds") {
                            if let Some(seeds) = self.seeds(file, s) {
                                c.seeds = seeds;
                            }
                        }
                    }
                    CurriculumItem::Transfer(t) => {
                        if !self.twice(DUP, file, &mut s_transfer, t.span, "transfer") {
                            c.transfer = self.transfer(file, t);
                        }
                    }
                    CurriculumItem::Evaluate(e) => {
                        if !self.twice(DUP, file, &mut s_eval, e.span(), "evaluate") {
                            let evaluation = match e {
                                ast::Evaluate::Never { .. } => Some(model::Evaluation {
                                    every_episodes: 0,
                                    episodes: 0,
                                }),
                                ast::Evaluate::Every {
                                    every, episodes, ..
                                } => {
                                    let a = self.whole_count(
                                        file,
                                        every,
                                        1.0,
                                        "evaluation runs every N ≥ 1 episodes",
                                    );
                                    let b = self.whole_count(
                                        file,
                                        episodes,
                                        1.0,
                                        "an evaluation lasts N ≥ 1 episodes",
                                    );
                                    match (a, b) {
                                        (Some(a), Some(b)) => Some(model::Evaluation {
                                            every_episodes: a,
                                            episodes: b,
                                        }),
                                        _ => None,
                                    }
                                }
                            };
                            if let Some(evaluation) = evaluation {
                                c.evaluation = evaluation;
                            }
                        }
                    }
                }
            }
            if stages.is_empty() {
                self.error(
                    "kcac::curriculum::no_stages",
                    file,
                    d.node.name.span,
                    format!("the curriculum `{}` has no stages", d.node.name.name),
                    "no `stage` lines",
                )
                .help = Some("add stages, e.g. `stage grasp for 60 episodes` then `stage stack for 2500 episodes`".into());
            }
            // Whether the rules can derive a length depends on the arm each transition fires:
            // the schedule decides that (`plan::check_and_schedule` runs it after the checker).
            let has_rules = s_rules.is_some();
            let n = stages.len();
            for (k, s) in stages.into_iter().enumerate() {
                if let Some(stage) = self.stage(file, s, k + 1 == n, has_rules) {
                    c.stages.push(stage);
                }
            }
            out.push(c);
        }
        out
    }

    /// The seeds written, or `None` (after a diagnostic) when they are not valid.
    pub(crate) fn seeds(&mut self, file: usize, s: &ast::Seeds) -> Option<Vec<u64>> {
        match s {
            ast::Seeds::Count { count, .. } => {
                let v = count.num.value;
                if !(v.fract() == 0.0 && (1.0..=100_000.0).contains(&v)) {
                    self.range(
                        file,
                        count.span,
                        &format!("`seeds N` runs 1 to 100000 seeds, found {}", count.num.text),
                    );
                    return None;
                }
                let n = v as u32;
                Some((0..n as u64).collect())
            }
            ast::Seeds::List { items, span } => {
                if items.is_empty() {
                    self.error(
                        "kcac::curriculum::seeds",
                        file,
                        *span,
                        "the seed list is empty",
                        "no seeds",
                    );
                    return None;
                }
                let mut values = Vec::new();
                let mut ok = true;
                for it in items {
                    let v = it.num.value;
                    if !(v.fract() == 0.0 && (0.0..=9.007_199_254_740_992e15).contains(&v)) {
                        self.range(
                            file,
                            it.span,
                            &format!("a seed is a whole number ≥ 0, found {}", it.num.text),
                        );
                        ok = false;
                        continue;
                    }
                    if values.contains(&(v as u64)) {
                        self.error(
                            "kcac::curriculum::seeds",
                            file,
                            it.span,
                            format!("the seed {} is listed twice", it.num.text),
                            "again here",
                        );
                        ok = false;
                        continue;
                    }
                    values.push(v as u64);
                }
                ok.then_some(values)
            }
        }
    }

    fn stage(
        &mut self,
        file: usize,
        s: &ast::Stage,
        last: bool,
        has_rules: bool,
    ) -> Option<model::Stage> {
        let task = self.uses(Kind::Task, file, &s.task);
        let mut ok = task.is_some();
        let (mut s_len, mut s_with, mut s_transfer) = (None, None, None);
        let mut length = None;
        let mut with = None;
        let mut transfer = None;
        const DUP: &str = "kcac::curriculum::duplicate";
        for m in &s.mods {
            match m {
                StageMod::For { episodes, span } => {
                    if self.twice(DUP, file, &mut s_len, *span, "a stage length") {
                        ok = false;
                        continue;
                    }
                    match self.whole_count(file, episodes, 1.0, "a stage lasts N ≥ 1 episodes") {
                        Some(n) => {
                            length = Some(Length::Episodes {
                                episodes: n,
                                loc: self.loc(file, *span),
                            })
                        }
                        None => ok = false,
                    }
                }
                StageMod::Until(u) => {
                    if self.twice(DUP, file, &mut s_len, u.span, "a stage length") {
                        ok = false;
                        continue;
                    }
                    match self.until(file, u) {
                        Some(l) => length = Some(l),
                        None => ok = false,
                    }
                }
                StageMod::With { params, span } => {
                    if self.twice(DUP, file, &mut s_with, *span, "with") {
                        ok = false;
                        continue;
                    }
                    with = self
                        .uses(Kind::Params, file, params)
                        .map(|name| model::Named {
                            name,
                            loc: self.loc(file, *span),
                        });
                    ok &= with.is_some();
                }
                StageMod::Transfer(t) => {
                    if self.twice(DUP, file, &mut s_transfer, t.span, "transfer") {
                        ok = false;
                        continue;
                    }
                    transfer = self.transfer(file, t);
                    ok &= transfer.is_some();
                }
            }
        }
        let capped = matches!(
            length,
            Some(Length::Episodes { .. })
                | Some(Length::Until {
                    at_most: Some(_),
                    ..
                })
        );
        // (A length that failed its own checks was reported already.)
        let judged = s_len.is_none() || length.is_some();
        if last && !capped && judged {
            let d = self.error(
                "kcac::curriculum::last_length",
                file,
                s.task.span,
                "the last stage needs a length",
                if s_len.is_some() {
                    "`until` without `at most`"
                } else {
                    "no `for` or `until`"
                },
            );
            d.help = Some(
                "rules derive a stage's length from the next stage; the last has none: write `for N episodes` or `until success >= 0.9 over 50 episodes, at most N episodes`"
                    .into(),
            );
            ok = false;
        } else if !last && !capped && judged && !has_rules {
            let label = if s_len.is_some() {
                "`until` without `at most`"
            } else {
                "no length"
            };
            let help =
                "write `for N episodes` (or `until ..., at most N episodes`), or add `rules` to derive it";
            self.error(
                "kcac::curriculum::length",
                file,
                s.task.span,
                format!("the length of stage `{}` cannot be derived", s.task.name),
                label,
            )
            .help = Some(help.into());
            ok = false;
        }
        ok.then(|| model::Stage {
            task: task.expect("ok"),
            length,
            with,
            transfer,
            loc: self.loc(file, s.span),
        })
    }

    fn until(&mut self, file: usize, u: &ast::Until) -> Option<Length> {
        let metric = match u.metric.name.as_str() {
            "success" => Some(Metric::Success),
            "return" => Some(Metric::Return),
            other => {
                let help = match did_you_mean(other, &["success", "return"]) {
                    Some(s) => format!("did you mean `{s}`? A stage can wait on `success` or `return`"),
                    None => "a stage can wait on `success` (the task's metric) or `return` (the episode return)".into(),
                };
                self.error(
                    "kcac::name::unknown",
                    file,
                    u.metric.span,
                    format!("unknown metric `{other}`"),
                    "not a metric",
                )
                .help = Some(help);
                None
            }
        };
        let window = self.whole_count(file, &u.window, 1.0, "the window is N ≥ 1 episodes");
        let at_most = match &u.at_most {
            Some(n) => Some(self.whole_count(file, n, 1.0, "`at most` is N ≥ 1 episodes")?),
            None => None,
        };
        let (metric, window) = (metric?, window?);
        if let (Some(cap), Some(n)) = (at_most, &u.at_most) {
            if cap < window {
                self.range(
                    file,
                    n.span,
                    &format!("`at most {cap}` is shorter than the {window}-episode window, so the condition could never fire"),
                );
                return None;
            }
        }
        let cmp = match u.op {
            CmpOp::Lt => Cmp::Lt,
            CmpOp::Le => Cmp::Le,
            CmpOp::Gt => Cmp::Gt,
            CmpOp::Ge => Cmp::Ge,
        };
        Some(Length::Until {
            metric,
            cmp,
            threshold: u.threshold.num.clone(),
            window,
            at_most,
            loc: self.loc(file, u.span),
        })
    }

    pub(crate) fn generates_pass(&mut self) -> Vec<model::Generate> {
        let mut out = Vec::new();
        for i in 0..self.generates.len() {
            let d = self.generates[i];
            let file = d.file;
            let (mut s_target, mut s_from, mut s_rules, mut s_max) = (None, None, None, None);
            let (mut target, mut from, mut rules, mut max_stages) = (None, None, None, None);
            let mut ok = true;
            const DUP: &str = "kcac::generate::duplicate";
            for item in &d.node.items {
                match item {
                    GenerateItem::Target { task, span } => {
                        if !self.twice(DUP, file, &mut s_target, *span, "target") {
                            target = self.uses(Kind::Task, file, task);
                            ok &= target.is_some();
                        }
                    }
                    GenerateItem::From { tasks, span } => {
                        if self.twice(DUP, file, &mut s_from, *span, "from") {
                            continue;
                        }
                        let mut names: Vec<String> = Vec::new();
                        for t in tasks {
                            if names.contains(&t.name) {
                                self.error(
                                    DUP,
                                    file,
                                    t.span,
                                    format!("`{}` is listed twice", t.name),
                                    "again here",
                                );
                                ok = false;
                                continue;
                            }
                            match self.uses(Kind::Task, file, t) {
                                Some(n) => names.push(n),
                                None => ok = false,
                            }
                        }
                        from = Some((names, tasks.clone()));
                    }
                    GenerateItem::Rules { name, span } => {
                        if !self.twice(DUP, file, &mut s_rules, *span, "rules") {
                            rules = self.uses(Kind::Rules, file, name);
                            ok &= rules.is_some();
                        }
                    }
                    GenerateItem::MaxStages { count, span } => {
                        if !self.twice(DUP, file, &mut s_max, *span, "at most") {
                            max_stages = self.whole_count(
                                file,
                                count,
                                2.0,
                                "a generated curriculum has at most N ≥ 2 stages",
                            );
                            ok &= max_stages.is_some();
                        }
                    }
                }
            }
            let name = &d.node.name;
            for (missing, what, example) in [
                (s_target.is_none(), "target", "target stack"),
                (s_from.is_none(), "from", "from grasp, pick"),
                (s_rules.is_none(), "rules", "rules paper"),
            ] {
                if missing {
                    self.error(
                        "kcac::generate::missing",
                        file,
                        name.span,
                        format!("the generate block `{}` has no `{what}`", name.name),
                        format!("needs `{what}`"),
                    )
                    .help = Some(format!("add `{example}`"));
                    ok = false;
                }
            }
            if let (Some(t), Some((names, idents))) = (&target, &from) {
                if let Some(k) = names.iter().position(|n| n == t) {
                    let span = idents
                        .iter()
                        .find(|x| x.name == names[k])
                        .map_or(name.span, |x| x.span);
                    self.error(
                        DUP,
                        file,
                        span,
                        format!("the target `{t}` is also a candidate sub-task"),
                        "the target",
                    )
                    .help = Some(
                        "the target is always the last stage; list only the sub-tasks after `from`"
                            .into(),
                    );
                    ok = false;
                }
            }
            if ok {
                out.push(model::Generate {
                    name: name.name.clone(),
                    doc: d.item.doc.clone(),
                    target: target.expect("ok"),
                    from: from.expect("ok").0,
                    rules: Some(rules.expect("ok")),
                    max_stages,
                    loc: self.loc(file, name.span),
                });
            }
        }
        out
    }
}
