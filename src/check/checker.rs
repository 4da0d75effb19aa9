//! The checker's state and its passes over one program (a root file and its imports):
//! declarations are collected per kind (duplicates reported), then each kind is checked
//! and lowered, then usage is counted for the unused warnings. The passes themselves live
//! in the sibling modules (`expr`, `task`, `params`, `rules`, `curriculum`).

use super::diagnostic::{Diagnostic, Label, SourceFile};
use super::model::{self, Loc, Program};
use crate::syntax::{ast, Span};
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::Arc;

/// The kinds of named declarations, each its own namespace: the name index's, so that the
/// checker and the editor cannot disagree on what a name can name.
pub(crate) use super::names::NameKind as Kind;

/// One declaration: which file (program-local index), its item and its node.
pub(crate) struct Decl<'a, T> {
    pub file: usize,
    pub item: &'a ast::Item,
    pub node: &'a T,
}

impl<T> Clone for Decl<'_, T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Decl<'_, T> {}

pub(crate) struct Checker<'a> {
    pub files: Vec<Arc<SourceFile>>,
    pub diags: Vec<Diagnostic>,
    pub components: Vec<Decl<'a, ast::Component>>,
    pub tasks: Vec<Decl<'a, ast::Task>>,
    pub params: Vec<Decl<'a, ast::Params>>,
    pub rules: Vec<Decl<'a, ast::Rules>>,
    pub curricula: Vec<Decl<'a, ast::Curriculum>>,
    pub generates: Vec<Decl<'a, ast::Generate>>,
    /// `sweep` blocks (checked in `sweep.rs`).
    pub sweeps: Vec<Decl<'a, ast::Sweep>>,
    pub scenes: Vec<Decl<'a, ast::Scene>>,
    /// (kind, name) → index into the kind's Vec (the first declaration of the name).
    pub index: HashMap<(Kind, &'a str), usize>,
    /// Declarations referenced from somewhere, for the unused warnings.
    pub used: HashSet<(Kind, String)>,
    // Results of the passes, filled in order.
    pub component_results: Vec<Option<super::expr::Lowered>>,
    /// 0 = not started, 1 = in progress (cycle detection), 2 = done.
    pub component_state: Vec<u8>,
    /// The components being checked, outermost first (references nest them).
    pub component_stack: Vec<usize>,
}

impl<'a> Checker<'a> {
    pub fn new(files: Vec<Arc<SourceFile>>, asts: &[(usize, &'a ast::File)]) -> Checker<'a> {
        let mut c = Checker {
            files,
            diags: Vec::new(),
            components: Vec::new(),
            tasks: Vec::new(),
            params: Vec::new(),
            rules: Vec::new(),
            curricula: Vec::new(),
            generates: Vec::new(),
            sweeps: Vec::new(),
            scenes: Vec::new(),
            index: HashMap::new(),
            used: HashSet::new(),
            component_results: Vec::new(),
            component_state: Vec::new(),
            component_stack: Vec::new(),
        };
        for &(file, ast) in asts {
            for item in &ast.items {
                // A named declaration goes into its list unless the name is taken.
                macro_rules! declare {
                    ($list:ident, $kind:expr, $node:expr) => {
                        if c.declare($kind, &$node.name, file, c.$list.len()) {
                            c.$list.push(Decl {
                                file,
                                item,
                                node: $node,
                            });
                        }
                    };
                }
                match &item.kind {
                    ast::ItemKind::Import(_) => {}
                    ast::ItemKind::Scene(s) => c.scenes.push(Decl {
                        file,
                        item,
                        node: s,
                    }),
                    ast::ItemKind::Component(x) => declare!(components, Kind::Component, x),
                    ast::ItemKind::Task(x) => declare!(tasks, Kind::Task, x),
                    ast::ItemKind::Params(x) => declare!(params, Kind::Params, x),
                    ast::ItemKind::Rules(x) => declare!(rules, Kind::Rules, x),
                    ast::ItemKind::Curriculum(x) => declare!(curricula, Kind::Curriculum, x),
                    ast::ItemKind::Generate(x) => declare!(generates, Kind::Generate, x),
                    ast::ItemKind::Sweep(x) => c.sweeps.push(Decl {
                        file,
                        item,
                        node: x,
                    }),
                }
            }
        }
        c.component_results = vec![None; c.components.len()];
        c.component_state = vec![0; c.components.len()];
        c
    }

    /// Record a name; false (and a diagnostic) when the kind already has it.
    fn declare(&mut self, kind: Kind, name: &'a ast::Ident, file: usize, next: usize) -> bool {
        if let Some(&first) = self.index.get(&(kind, name.name.as_str())) {
            let (first_file, first_span) = self.decl_site(kind, first);
            let mut d = Diagnostic::error(
                "kcac::name::duplicate",
                format!("the {} `{}` is declared twice", kind.noun(), name.name),
            )
            .at(&self.files[file], name.span, "declared again here");
            if first_file == file {
                d = d.with_label(first_span, "first declared here");
            } else {
                let f = &self.files[first_file];
                let (line, col) = f.line_col(first_span.start);
                d = d.with_help(format!(
                    "first declared at {}:{line}:{col}; rename one of them",
                    f.name()
                ));
            }
            if d.help.is_none() {
                d = d.with_help("rename one of them");
            }
            self.diags.push(d);
            return false;
        }
        self.index.insert((kind, name.name.as_str()), next);
        true
    }

    fn decl_site(&self, kind: Kind, i: usize) -> (usize, Span) {
        match kind {
            Kind::Component => (self.components[i].file, self.components[i].node.name.span),
            Kind::Task => (self.tasks[i].file, self.tasks[i].node.name.span),
            Kind::Params => (self.params[i].file, self.params[i].node.name.span),
            Kind::Rules => (self.rules[i].file, self.rules[i].node.name.span),
            Kind::Curriculum => (self.curricula[i].file, self.curricula[i].node.name.span),
            Kind::Generate => (self.generates[i].file, self.generates[i].node.name.span),
            Kind::Sweep => (self.sweeps[i].file, self.sweeps[i].node.name.span),
        }
    }

    pub fn lookup(&self, kind: Kind, name: &str) -> Option<usize> {
        self.index.get(&(kind, name)).copied()
    }

    pub fn loc(&self, file: usize, span: Span) -> Loc {
        Loc {
            file,
            span,
            line: self.files[file].line(span.start),
        }
    }

    pub fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    pub fn error(
        &mut self,
        code: &'static str,
        file: usize,
        span: Span,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> &mut Diagnostic {
        let d = Diagnostic::error(code, message).at(&self.files[file], span, label);
        self.diags.push(d);
        self.diags.last_mut().expect("just pushed")
    }

    /// An error at `again` for something already written at `first` ("again here" / "first
    /// here"), for the caller to add help to.
    pub fn again(
        &mut self,
        code: &'static str,
        file: usize,
        first: Span,
        again: Span,
        message: impl Into<String>,
    ) -> &mut Diagnostic {
        let d = self.error(code, file, again, message, "again here");
        d.secondary.push(Label {
            span: first,
            text: "first here".into(),
        });
        d
    }

    pub fn names_of(&self, kind: Kind) -> Vec<&'a str> {
        let mut v: Vec<(&'a str, usize)> = self
            .index
            .iter()
            .filter(|((k, _), _)| *k == kind)
            .map(|((_, n), &i)| (*n, i))
            .collect();
        v.sort_by_key(|&(_, i)| i);
        v.into_iter().map(|(n, _)| n).collect()
    }

    /// A "did you mean" help for `name` among `candidates`, plus a note when the name is
    /// declared as another kind.
    pub fn suggest(&self, name: &str, candidates: &[&str], wanted: Kind) -> Option<String> {
        let mut parts = Vec::new();
        if let Some(best) = did_you_mean(name, candidates) {
            parts.push(format!("did you mean `{best}`?"));
        }
        for kind in [
            Kind::Component,
            Kind::Task,
            Kind::Params,
            Kind::Rules,
            Kind::Curriculum,
            Kind::Generate,
        ] {
            if kind != wanted && self.lookup(kind, name).is_some() {
                parts.push(format!(
                    "`{name}` is {}, not {}",
                    kind.article(),
                    wanted.article()
                ));
                break;
            }
        }
        if parts.is_empty() {
            None
        } else {
            Some(parts.join("; "))
        }
    }

    /// Report an unknown name of `kind` at `span` in `file`.
    pub fn unknown(&mut self, kind: Kind, file: usize, ident: &ast::Ident) {
        let candidates = self.names_of(kind);
        let help = self.suggest(&ident.name, &candidates, kind);
        let d = self.error(
            "kcac::name::unknown",
            file,
            ident.span,
            format!("unknown {} `{}`", kind.noun(), ident.name),
            format!("no {} has this name", kind.noun()),
        );
        if let Some(h) = help {
            d.help = Some(h);
        }
    }

    /// Run every pass; the program when no errors were found.
    pub fn run(mut self, root: PathBuf, root_file: usize) -> (Option<Program>, Vec<Diagnostic>) {
        for i in 0..self.components.len() {
            self.component(i);
        }
        let scene = self.scene();
        let tasks = self.tasks_pass(&scene);
        let params = self.params_pass();
        let rules = self.rules_pass();
        let curricula = self.curricula_pass();
        let generates = self.generates_pass();
        let sweeps = self.sweeps_pass();
        self.unused_warnings(root_file);
        if self.diags.iter().any(Diagnostic::is_error) {
            return (None, self.diags);
        }
        let components = self
            .components
            .iter()
            .zip(&self.component_results)
            .map(|(d, r)| {
                let r = r.clone().expect("no errors, so every component lowered");
                model::Component {
                    name: d.node.name.name.clone(),
                    doc: d.item.doc.clone(),
                    ty: r.ty,
                    expr: r.expr,
                    loc: Loc {
                        file: d.file,
                        span: d.node.name.span,
                        line: self.files[d.file].line(d.node.name.span.start),
                    },
                }
            })
            .collect();
        let program = Program {
            root,
            files: self.files.clone(),
            scene,
            components,
            tasks: tasks.into_iter().map(|t| t.expect("no errors")).collect(),
            params,
            rules,
            curricula,
            generates,
            sweeps,
        };
        (Some(program), self.diags)
    }

    fn unused_warnings(&mut self, root_file: usize) {
        // A file without curricula or generate blocks is a library for importers: what it
        // declares is meant to be used elsewhere.
        let has_entry = self.curricula.iter().any(|d| d.file == root_file)
            || self.generates.iter().any(|d| d.file == root_file);
        if !has_entry {
            return;
        }
        let mut found = Vec::new();
        for d in &self.components {
            if d.file == root_file
                && !self
                    .used
                    .contains(&(Kind::Component, d.node.name.name.clone()))
            {
                found.push((
                    "kcac::unused::component",
                    Kind::Component,
                    d.node.name.clone(),
                ));
            }
        }
        for d in &self.tasks {
            if d.file == root_file && !self.used.contains(&(Kind::Task, d.node.name.name.clone())) {
                found.push(("kcac::unused::task", Kind::Task, d.node.name.clone()));
            }
        }
        for d in &self.params {
            if d.file == root_file
                && !self
                    .used
                    .contains(&(Kind::Params, d.node.name.name.clone()))
            {
                found.push(("kcac::unused::params", Kind::Params, d.node.name.clone()));
            }
        }
        for (code, kind, name) in found {
            let (what, help) = match kind {
                Kind::Component => (
                    "no task's reward or other expression uses it",
                    "use it in a reward, or remove it",
                ),
                Kind::Task => (
                    "no curriculum, generate block or task uses it",
                    "use it in a stage, or remove it",
                ),
                _ => (
                    "no curriculum or rule uses it",
                    "use it with `default`, `with` or `next`, or remove it",
                ),
            };
            let d = Diagnostic::warning(
                code,
                format!("the {} `{}` is never used", kind.noun(), name.name),
            )
            .at(&self.files[root_file], name.span, what)
            .with_help(help);
            self.diags.push(d);
        }
    }
}

/// The closest candidate by edit distance, if close enough to be a likely typo.
pub(crate) fn did_you_mean<'c>(name: &str, candidates: &[&'c str]) -> Option<&'c str> {
    let mut best: Option<(f64, &'c str)> = None;
    for &c in candidates {
        if c == name {
            continue;
        }
        let score = strsim::jaro_winkler(name, c);
        let close = strsim::damerau_levenshtein(name, c) <= (name.len().max(c.len()) / 3).max(1);
        if (score >= 0.85 || close) && best.is_none_or(|(s, _)| score > s) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c)
}
