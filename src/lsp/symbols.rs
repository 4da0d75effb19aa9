//! Declarations and uses of names, from the syntax trees of a file and its imports (the
//! AST layer only: no checking needed, so navigation keeps working while other parts of the
//! file have errors of other kinds).

use super::text::LineIndex;
use crate::syntax::ast::{
    self, CurriculumItem, Expr, ExprKind, GenerateItem, Ident, ItemKind, RewardItem, RewardSum,
    RuleAction, Span, StageMod, SweepItem, TaskItem,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What a name names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SymKind {
    Component,
    Task,
    Params,
    Rules,
    Curriculum,
    Generate,
    Sweep,
}

impl SymKind {
    pub fn word(self) -> &'static str {
        match self {
            SymKind::Component => "component",
            SymKind::Task => "task",
            SymKind::Params => "params",
            SymKind::Rules => "rules",
            SymKind::Curriculum => "curriculum",
            SymKind::Generate => "generate",
            SymKind::Sweep => "sweep",
        }
    }
}

/// One file of the closure: the root (index 0) or an import.
#[derive(Debug)]
pub struct SymFile {
    pub path: PathBuf,
    pub text: String,
    pub lines: LineIndex,
    pub ast: Option<ast::File>,
}

/// A declaration.
#[derive(Debug, Clone)]
pub struct Def {
    pub kind: SymKind,
    pub name: String,
    pub file: usize,
    pub name_span: Span,
    /// The whole declaration (keyword to closing brace).
    pub item_span: Span,
    pub doc: Option<String>,
}

/// A use of a name (a component use may also be an entity such as `block_2`; only uses of
/// declared names resolve).
#[derive(Debug, Clone)]
pub struct Use {
    pub kind: SymKind,
    pub name: String,
    pub file: usize,
    pub span: Span,
}

/// A `stage` line of a curriculum: which curriculum, its position among the stages.
#[derive(Debug, Clone)]
pub struct StageSite {
    pub curriculum: String,
    pub index: usize,
    pub task: String,
    pub file: usize,
    pub span: Span,
}

#[derive(Debug, Default)]
pub struct Symbols {
    pub files: Vec<SymFile>,
    pub defs: Vec<Def>,
    pub uses: Vec<Use>,
    pub stages: Vec<StageSite>,
}

/// Most files followed through imports (a bound on pathological import graphs).
const MAX_FILES: usize = 256;

impl Symbols {
    /// The root's symbols and those of every file it imports, transitively. `read` gives
    /// the text of an imported path (an open editor buffer or the disk).
    pub fn build(
        root: PathBuf,
        text: String,
        ast: Option<ast::File>,
        read: &dyn Fn(&Path) -> Option<String>,
    ) -> Symbols {
        let mut s = Symbols::default();
        let mut seen: HashMap<PathBuf, usize> = HashMap::new();
        seen.insert(normalize(&root), 0);
        s.push_file(root, text, ast);
        let mut next = 0;
        while next < s.files.len() && s.files.len() < MAX_FILES {
            let imports: Vec<PathBuf> = match &s.files[next].ast {
                Some(a) => a
                    .items
                    .iter()
                    .filter_map(|i| match &i.kind {
                        ItemKind::Import(imp) => Some(
                            s.files[next]
                                .path
                                .parent()
                                .unwrap_or(Path::new(""))
                                .join(&imp.path),
                        ),
                        _ => None,
                    })
                    .collect(),
                None => Vec::new(),
            };
            for path in imports {
                let key = normalize(&path);
                if seen.contains_key(&key) || s.files.len() >= MAX_FILES {
                    continue;
                }
                let Some(text) = read(&path) else { continue };
                let ast = crate::syntax::parse(&text).ok();
                seen.insert(key, s.files.len());
                s.push_file(path, text, ast);
            }
            next += 1;
        }
        for f in 0..s.files.len() {
            s.collect(f);
        }
        s
    }

    fn push_file(&mut self, path: PathBuf, text: String, ast: Option<ast::File>) {
        let lines = LineIndex::new(&text);
        self.files.push(SymFile {
            path,
            text,
            lines,
            ast,
        });
    }

    fn collect(&mut self, f: usize) {
        let Some(file) = self.files[f].ast.take() else {
            return;
        };
        let mut c = Collector {
            file: f,
            defs: Vec::new(),
            uses: Vec::new(),
            stages: Vec::new(),
        };
        for item in &file.items {
            c.item(item);
        }
        self.files[f].ast = Some(file);
        self.defs.extend(c.defs);
        self.uses.extend(c.uses);
        self.stages.extend(c.stages);
    }

    /// The declaration of `name` as a `kind` (the first, if declared twice).
    pub fn def(&self, kind: SymKind, name: &str) -> Option<&Def> {
        self.defs.iter().find(|d| d.kind == kind && d.name == name)
    }

    /// The name under a byte offset of file `f`: a declaration's name or a use that
    /// resolves to a declaration.
    pub fn at(&self, f: usize, offset: usize) -> Option<(SymKind, &str, Span)> {
        let hit = |s: Span| s.start <= offset && offset <= s.end;
        if let Some(d) = self.defs.iter().find(|d| d.file == f && hit(d.name_span)) {
            return Some((d.kind, &d.name, d.name_span));
        }
        self.uses
            .iter()
            .filter(|u| u.file == f && hit(u.span))
            .find(|u| self.def(u.kind, &u.name).is_some())
            .map(|u| (u.kind, u.name.as_str(), u.span))
    }

    /// Every use of `name` as a `kind`.
    pub fn uses_of<'s>(
        &'s self,
        kind: SymKind,
        name: &'s str,
    ) -> impl Iterator<Item = &'s Use> + 's {
        self.uses
            .iter()
            .filter(move |u| u.kind == kind && u.name == name)
    }

    /// The stage line under an offset of the root file.
    pub fn stage_at(&self, offset: usize) -> Option<&StageSite> {
        self.stages
            .iter()
            .find(|s| s.file == 0 && s.span.start <= offset && offset <= s.span.end)
    }

    /// Names declared as `kind` anywhere in the closure, in declaration order.
    pub fn names(&self, kind: SymKind) -> impl Iterator<Item = &Def> {
        self.defs.iter().filter(move |d| d.kind == kind)
    }

    pub fn slice(&self, f: usize, span: Span) -> &str {
        self.files[f].text.get(span.start..span.end).unwrap_or("")
    }
}

fn normalize(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

struct Collector {
    file: usize,
    defs: Vec<Def>,
    uses: Vec<Use>,
    stages: Vec<StageSite>,
}

impl Collector {
    fn def(&mut self, kind: SymKind, name: &Ident, item: &ast::Item) {
        self.defs.push(Def {
            kind,
            name: name.name.clone(),
            file: self.file,
            name_span: name.span,
            item_span: item.span,
            doc: item.doc.clone(),
        });
    }

    fn use_(&mut self, kind: SymKind, name: &Ident) {
        self.uses.push(Use {
            kind,
            name: name.name.clone(),
            file: self.file,
            span: name.span,
        });
    }

    fn item(&mut self, item: &ast::Item) {
        match &item.kind {
            ItemKind::Import(_) | ItemKind::Scene(_) => {}
            ItemKind::Component(c) => {
                self.def(SymKind::Component, &c.name, item);
                self.expr(&c.expr);
            }
            ItemKind::Task(t) => {
                self.def(SymKind::Task, &t.name, item);
                if let Some(e) = &t.extends {
                    self.use_(SymKind::Task, e);
                }
                for ti in &t.items {
                    match ti {
                        TaskItem::Placement(p) => self.expr(&p.expr),
                        TaskItem::Reward(r) => self.sum(&r.sum),
                        TaskItem::Success(s) => self.expr(&s.expr),
                        TaskItem::Episode(_) => {}
                    }
                }
            }
            ItemKind::Params(p) => self.def(SymKind::Params, &p.name, item),
            ItemKind::Rules(r) => {
                self.def(SymKind::Rules, &r.name, item);
                for arm in &r.arms {
                    for a in &arm.actions {
                        if let RuleAction::Next { params, .. } = a {
                            self.use_(SymKind::Params, params);
                        }
                    }
                }
            }
            ItemKind::Curriculum(c) => {
                self.def(SymKind::Curriculum, &c.name, item);
                let mut index = 0;
                for ci in &c.items {
                    match ci {
                        CurriculumItem::Rules { name, .. } => self.use_(SymKind::Rules, name),
                        CurriculumItem::Default { name, .. } => self.use_(SymKind::Params, name),
                        CurriculumItem::Stage(s) => {
                            self.use_(SymKind::Task, &s.task);
                            for m in &s.mods {
                                if let StageMod::With { params, .. } = m {
                                    self.use_(SymKind::Params, params);
                                }
                            }
                            self.stages.push(StageSite {
                                curriculum: c.name.name.clone(),
                                index,
                                task: s.task.name.clone(),
                                file: self.file,
                                span: s.span,
                            });
                            index += 1;
                        }
                        CurriculumItem::Seeds(_)
                        | CurriculumItem::Transfer(_)
                        | CurriculumItem::Evaluate(_) => {}
                    }
                }
            }
            ItemKind::Generate(g) => {
                self.def(SymKind::Generate, &g.name, item);
                for gi in &g.items {
                    match gi {
                        GenerateItem::Target { task, .. } => self.use_(SymKind::Task, task),
                        GenerateItem::From { tasks, .. } => {
                            for t in tasks {
                                self.use_(SymKind::Task, t);
                            }
                        }
                        GenerateItem::Rules { name, .. } => self.use_(SymKind::Rules, name),
                        GenerateItem::MaxStages { .. } => {}
                    }
                }
            }
            ItemKind::Sweep(s) => {
                self.def(SymKind::Sweep, &s.name, item);
                for si in &s.items {
                    match si {
                        SweepItem::Curriculum { name, .. } => self.use_(SymKind::Curriculum, name),
                        SweepItem::StageLength { task, .. } => self.use_(SymKind::Task, task),
                        SweepItem::StageParams { task, values, .. } => {
                            self.use_(SymKind::Task, task);
                            for v in values {
                                self.use_(SymKind::Params, v);
                            }
                        }
                        SweepItem::Rules { values, .. } => {
                            for v in values {
                                self.use_(SymKind::Rules, v);
                            }
                        }
                        SweepItem::Seeds(_) => {}
                    }
                }
            }
        }
    }

    fn sum(&mut self, s: &RewardSum) {
        for item in &s.items {
            match &item.item {
                RewardItem::Term(t) => self.expr(&t.body),
                RewardItem::Gate(g) => {
                    self.expr(&g.cond);
                    self.sum(&g.then);
                    if let Some(o) = &g.otherwise {
                        self.sum(o);
                    }
                }
            }
        }
    }

    fn expr(&mut self, e: &Expr) {
        match &e.kind {
            ExprKind::Num(_) => {}
            ExprKind::Name(n) => self.use_(SymKind::Component, n),
            ExprKind::Call { args, .. } | ExprKind::Vector(args) => {
                for a in args {
                    self.expr(a);
                }
            }
            ExprKind::Field { of, .. } => self.expr(of),
            ExprKind::Unary { arg, .. } => self.expr(arg),
            ExprKind::Binary { lhs, rhs, .. } => {
                self.expr(lhs);
                self.expr(rhs);
            }
        }
    }
}

/// The `reward = ...` text a task ends up with after `extends` (the nearest ancestor that
/// writes one), and the task it comes from.
pub fn effective_reward<'s>(syms: &'s Symbols, task: &str) -> Option<(&'s str, String)> {
    let mut name = task.to_string();
    for _ in 0..64 {
        let def = syms.def(SymKind::Task, &name)?;
        let ast = syms.files[def.file].ast.as_ref()?;
        let t = ast.items.iter().find_map(|i| match &i.kind {
            ItemKind::Task(t) if t.name.span == def.name_span => Some(t),
            _ => None,
        })?;
        if let Some(r) = t.items.iter().find_map(|ti| match ti {
            TaskItem::Reward(r) => Some(r),
            _ => None,
        }) {
            return Some((syms.slice(def.file, r.span), def.name.clone()));
        }
        name = t.extends.as_ref()?.name.clone();
    }
    None
}
