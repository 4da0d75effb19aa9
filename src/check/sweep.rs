//! Checking `sweep` blocks (docs/sweeps.md): the base curriculum exists, every axis names a
//! stage of it (by task, exactly once), a params set or rules that exist, and has values,
//! none twice. Values that are well-formed but make an invalid curriculum (a stage of 0
//! episodes, a rules set that cannot derive a length) are found when the jobs are
//! compiled, and reported with the jobs they came from.

use super::checker::{did_you_mean, Checker, Kind};
use super::diagnostic::Label;
use super::model::{self, SweepAxis, SweepAxisKind};
use crate::syntax::{ast, Span};
use std::collections::HashMap;

const DUPLICATE: &str = "kcac::sweep::duplicate";

/// The base curriculum of a sweep and its stages as written: (task, span, position).
type BaseStages = (String, Vec<(String, Span, usize)>);

impl Checker<'_> {
    pub(crate) fn sweeps_pass(&mut self) -> Vec<model::Sweep> {
        let mut out = Vec::new();
        let mut names: HashMap<String, (usize, Span)> = HashMap::new();
        for i in 0..self.sweeps.len() {
            let d = self.sweeps[i];
            let file = d.file;
            let name = &d.node.name;
            if let Some(&(first_file, first)) = names.get(&name.name) {
                let e = self.error(
                    "kcac::name::duplicate",
                    file,
                    name.span,
                    format!("the sweep `{}` is declared twice", name.name),
                    "declared again here",
                );
                if first_file == file {
                    e.secondary.push(Label {
                        span: first,
                        text: "first declared here".into(),
                    });
                }
                e.help = Some("rename one of them".into());
                continue;
            }
            names.insert(name.name.clone(), (file, name.span));
            if let Some(s) = self.sweep(i) {
                out.push(s);
            }
        }
        out
    }

    fn sweep(&mut self, i: usize) -> Option<model::Sweep> {
        let d = self.sweeps[i];
        let file = d.file;
        let mut ok = true;

        // The base curriculum first: the stage axes are checked against it.
        let mut base: Option<(usize, &ast::Ident)> = None;
        let mut first_base: Option<Span> = None;
        for item in &d.node.items {
            if let ast::SweepItem::Curriculum { name, span } = item {
                if let Some(first) = first_base {
                    self.twice_at(file, first, *span, "curriculum");
                    ok = false;
                    continue;
                }
                first_base = Some(*span);
                match self.lookup(Kind::Curriculum, &name.name) {
                    Some(c) => {
                        self.used.insert((Kind::Curriculum, name.name.clone()));
                        base = Some((c, name));
                    }
                    None => {
                        let candidates = self.names_of(Kind::Curriculum);
                        let help = self.suggest(&name.name, &candidates, Kind::Curriculum);
                        let e = self.error(
                            "kcac::sweep::unknown_curriculum",
                            file,
                            name.span,
                            format!("unknown curriculum `{}`", name.name),
                            "no curriculum has this name",
                        );
                        e.help = Some(help.unwrap_or_else(|| {
                            "a sweep varies a curriculum declared in this file or an imported one".into()
                        }));
                        ok = false;
                    }
                }
            }
        }
        if first_base.is_none() {
            self.error(
                "kcac::sweep::no_curriculum",
                file,
                d.node.name.span,
                format!(
                    "the sweep `{}` names no curriculum to vary",
                    d.node.name.name
                ),
                "no `curriculum` line",
            )
            .help = Some("add the base curriculum, e.g. `curriculum grasp_stack`".into());
            ok = false;
        }
        // The base curriculum's stages as written: (task, span) in order.
        let stages: Option<BaseStages> = base.map(|(c, _)| {
            let cd = self.curricula[c];
            let list = cd
                .node
                .items
                .iter()
                .filter_map(|it| match it {
                    ast::CurriculumItem::Stage(s) => {
                        Some((s.task.name.clone(), s.task.span, cd.file))
                    }
                    _ => None,
                })
                .collect();
            (cd.node.name.name.clone(), list)
        });

        let mut axes = Vec::new();
        let mut seeds = None;
        let mut first_seeds: Option<Span> = None;
        let mut first_rules: Option<Span> = None;
        // (stage index, "for"|"with") → the axis line, for "the same axis twice".
        let mut stage_axes: HashMap<(usize, &'static str), Span> = HashMap::new();
        for item in &d.node.items {
            let loc = self.loc(file, item.span());
            match item {
                ast::SweepItem::Curriculum { .. } => {}
                ast::SweepItem::Seeds(s) => {
                    if let Some(first) = first_seeds {
                        self.twice_at(file, first, s.span(), "seeds");
                        ok = false;
                        continue;
                    }
                    first_seeds = Some(s.span());
                    seeds = self.seeds(file, s);
                    ok &= seeds.is_some();
                }
                ast::SweepItem::Rules { values, list, span } => {
                    if let Some(first) = first_rules {
                        self.twice_at(file, first, *span, "rules");
                        ok = false;
                        continue;
                    }
                    first_rules = Some(*span);
                    match self.names_axis(file, Kind::Rules, values, *list, "rules") {
                        Some(values) => axes.push(SweepAxis {
                            kind: SweepAxisKind::Rules { values },
                            loc,
                        }),
                        None => ok = false,
                    }
                }
                ast::SweepItem::StageLength {
                    task,
                    values,
                    list,
                    span,
                } => {
                    let stage = self.sweep_stage(file, task, stages.as_ref());
                    let counts = self.counts_axis(file, values, *list);
                    let (Some(stage), Some(values)) = (stage, counts) else {
                        ok = false;
                        continue;
                    };
                    if let Some(first) = stage_axes.insert((stage, "for"), *span) {
                        self.twice_at(file, first, *span, &format!("stage {} for", task.name));
                        ok = false;
                        continue;
                    }
                    axes.push(SweepAxis {
                        kind: SweepAxisKind::StageEpisodes {
                            stage,
                            task: task.name.clone(),
                            values,
                        },
                        loc,
                    });
                }
                ast::SweepItem::StageParams {
                    task,
                    values,
                    list,
                    span,
                } => {
                    let stage = self.sweep_stage(file, task, stages.as_ref());
                    let sets = self.names_axis(file, Kind::Params, values, *list, "params sets");
                    let (Some(stage), Some(values)) = (stage, sets) else {
                        ok = false;
                        continue;
                    };
                    if let Some(first) = stage_axes.insert((stage, "with"), *span) {
                        self.twice_at(file, first, *span, &format!("stage {} with", task.name));
                        ok = false;
                        continue;
                    }
                    axes.push(SweepAxis {
                        kind: SweepAxisKind::StageParams {
                            stage,
                            task: task.name.clone(),
                            values,
                        },
                        loc,
                    });
                }
            }
        }
        let (curriculum, _) = base?;
        ok.then(|| model::Sweep {
            name: d.node.name.name.clone(),
            doc: d.item.doc.clone(),
            curriculum: self.curricula[curriculum].node.name.name.clone(),
            axes,
            seeds,
            loc: self.loc(file, d.node.name.span),
        })
    }

    fn twice_at(&mut self, file: usize, first: Span, again: Span, what: &str) {
        self.again(
            DUPLICATE,
            file,
            first,
            again,
            format!("`{what}` is written twice in this sweep"),
        );
    }

    /// The position of the base curriculum's stage on `task`.
    fn sweep_stage(
        &mut self,
        file: usize,
        task: &ast::Ident,
        stages: Option<&BaseStages>,
    ) -> Option<usize> {
        // Without a (known) base curriculum there is nothing to check against; that error
        // is reported once, at the `curriculum` line.
        let (cur, stages) = stages?;
        let at: Vec<usize> = stages
            .iter()
            .enumerate()
            .filter(|(_, s)| s.0 == task.name)
            .map(|(i, _)| i)
            .collect();
        match at.as_slice() {
            [i] => Some(*i),
            [] => {
                let names: Vec<&str> = stages.iter().map(|s| s.0.as_str()).collect();
                let mut help = format!("the stages of `{cur}` are: {}", names.join(", "));
                if let Some(s) = did_you_mean(&task.name, &names) {
                    help = format!("did you mean `{s}`? {help}");
                }
                let e = self.error(
                    "kcac::sweep::unknown_stage",
                    file,
                    task.span,
                    format!("curriculum `{cur}` has no stage on task `{}`", task.name),
                    "not a stage of the base curriculum",
                );
                e.help = Some(help);
                None
            }
            many => {
                let positions: Vec<String> = many.iter().map(|i| (i + 1).to_string()).collect();
                let e = self.error(
                    "kcac::sweep::ambiguous_stage",
                    file,
                    task.span,
                    format!(
                        "curriculum `{cur}` runs task `{}` in stages {}; the sweep cannot tell which",
                        task.name,
                        positions.join(" and ")
                    ),
                    "more than one stage runs this task",
                );
                e.help = Some(format!(
                    "give each stage its own task (e.g. `task {0}_again extends {0} {{}}`) and name that one",
                    task.name
                ));
                None
            }
        }
    }

    fn empty_axis(&mut self, file: usize, list: Span, what: &str) {
        self.error(
            "kcac::sweep::empty_axis",
            file,
            list,
            format!("this axis has no {what}, so the sweep would have no jobs"),
            "empty list",
        )
        .help = Some("list at least one value, or remove the line".into());
    }

    fn duplicate_value(&mut self, file: usize, first: Span, again: Span, text: &str) {
        self.again(
            "kcac::sweep::duplicate_value",
            file,
            first,
            again,
            format!("`{text}` is listed twice on this axis"),
        );
    }

    /// Names of declarations of `kind`, each known and listed once.
    fn names_axis(
        &mut self,
        file: usize,
        kind: Kind,
        values: &[ast::Ident],
        list: Span,
        what: &str,
    ) -> Option<Vec<String>> {
        if values.is_empty() {
            self.empty_axis(file, list, what);
            return None;
        }
        let code = match kind {
            Kind::Params => "kcac::sweep::unknown_params",
            _ => "kcac::sweep::unknown_rules",
        };
        let mut ok = true;
        let mut seen: Vec<(&str, Span)> = Vec::new();
        for v in values {
            if let Some(&(_, first)) = seen.iter().find(|(n, _)| *n == v.name) {
                self.duplicate_value(file, first, v.span, &v.name);
                ok = false;
                continue;
            }
            seen.push((&v.name, v.span));
            if self.lookup(kind, &v.name).is_some() {
                self.used.insert((kind, v.name.clone()));
            } else {
                let candidates = self.names_of(kind);
                let help = self.suggest(&v.name, &candidates, kind);
                let e = self.error(
                    code,
                    file,
                    v.span,
                    format!("unknown {} `{}`", kind.noun(), v.name),
                    format!("no {} has this name", kind.noun()),
                );
                e.help = help;
                ok = false;
            }
        }
        ok.then(|| values.iter().map(|v| v.name.clone()).collect())
    }

    /// Episode counts: whole numbers, each once.
    fn counts_axis(&mut self, file: usize, values: &[ast::NumLit], list: Span) -> Option<Vec<u32>> {
        if values.is_empty() {
            self.empty_axis(file, list, "stage lengths");
            return None;
        }
        let mut ok = true;
        let mut out: Vec<(u32, Span)> = Vec::new();
        for n in values {
            let v = n.num.value;
            if !(v.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&v)) {
                self.error(
                    "kcac::sweep::value",
                    file,
                    n.span,
                    format!(
                        "a stage length is a whole number of episodes, found {}",
                        n.num.text
                    ),
                    "not a whole number of episodes",
                );
                ok = false;
                continue;
            }
            let v = v as u32;
            if let Some(&(_, first)) = out.iter().find(|(x, _)| *x == v) {
                self.duplicate_value(file, first, n.span, &n.num.text);
                ok = false;
                continue;
            }
            out.push((v, n.span));
        }
        ok.then(|| out.into_iter().map(|(v, _)| v).collect())
    }
}
