//! The name index: every declaration and every use of a name in a root file and the files
//! it imports, as the checker loaded them (the same import resolution, the same files, the
//! same open-buffer overlay). Built from the syntax trees alone, so it exists while the
//! program has errors of other kinds; a name resolves to its first declaration in the
//! checker's merge order (imports before the importer), the declaration the checker keeps.
//! The language server reads this index for navigation, hover and completion.

use super::diagnostic::SourceFile;
use crate::syntax::ast::{
    self, CurriculumItem, Expr, ExprKind, GenerateItem, Ident, ItemKind, RewardItem, RewardSum,
    RuleAction, Span, StageMod, SweepItem, TaskItem,
};
use std::sync::Arc;

/// What a name names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NameKind {
    Component,
    Task,
    Params,
    Rules,
    Curriculum,
    Generate,
    Sweep,
}

impl NameKind {
    /// The noun the checker's messages use ("the params set `x` is never used").
    pub fn noun(self) -> &'static str {
        match self {
            NameKind::Component => "component",
            NameKind::Task => "task",
            NameKind::Params => "params set",
            NameKind::Rules => "rules",
            NameKind::Curriculum => "curriculum",
            NameKind::Generate => "generate block",
            NameKind::Sweep => "sweep",
        }
    }

    /// The noun with its article ("a params set").
    pub fn article(self) -> &'static str {
        match self {
            NameKind::Component => "a component",
            NameKind::Task => "a task",
            NameKind::Params => "a params set",
            NameKind::Rules => "a rules block",
            NameKind::Curriculum => "a curriculum",
            NameKind::Generate => "a generate block",
            NameKind::Sweep => "a sweep",
        }
    }

    /// The keyword that declares it (hover headings, the editor's outline).
    pub fn word(self) -> &'static str {
        match self {
            NameKind::Component => "component",
            NameKind::Task => "task",
            NameKind::Params => "params",
            NameKind::Rules => "rules",
            NameKind::Curriculum => "curriculum",
            NameKind::Generate => "generate",
            NameKind::Sweep => "sweep",
        }
    }
}

/// One file of the program: the root (index 0), then its imports depth-first.
#[derive(Debug)]
pub struct IndexedFile {
    pub source: Arc<SourceFile>,
    /// `None` when the file did not parse (its errors are among the diagnostics).
    pub ast: Option<ast::File>,
}

/// A declaration.
#[derive(Debug, Clone)]
pub struct Def {
    pub kind: NameKind,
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
    pub kind: NameKind,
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

/// Declarations (in the checker's merge order), uses and stage lines of one program.
#[derive(Debug, Default)]
pub struct NameIndex {
    pub files: Vec<IndexedFile>,
    pub defs: Vec<Def>,
    pub uses: Vec<Use>,
    pub stages: Vec<StageSite>,
}

impl NameIndex {
    /// The index of `files` (root first), collecting declarations in `merge_order` (file
    /// indices, every file after the files it imports: the order the checker declares in).
    pub(crate) fn build(files: Vec<IndexedFile>, merge_order: &[usize]) -> NameIndex {
        let mut index = NameIndex {
            files,
            ..NameIndex::default()
        };
        for &f in merge_order {
            let Some(file) = &index.files[f].ast else {
                continue;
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
            index.defs.extend(c.defs);
            index.uses.extend(c.uses);
            index.stages.extend(c.stages);
        }
        index
    }

    /// The declaration of `name` as a `kind`: the first in merge order, as the checker
    /// keeps it (a later one is its duplicate).
    pub fn def(&self, kind: NameKind, name: &str) -> Option<&Def> {
        self.defs.iter().find(|d| d.kind == kind && d.name == name)
    }

    /// The name under a byte offset of file `f`: a declaration's name or a use that
    /// resolves to a declaration.
    pub fn at(&self, f: usize, offset: usize) -> Option<(NameKind, &str, Span)> {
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
        kind: NameKind,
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

    /// Names declared as `kind` anywhere in the program, in merge order.
    pub fn names(&self, kind: NameKind) -> impl Iterator<Item = &Def> {
        self.defs.iter().filter(move |d| d.kind == kind)
    }

    /// The text of a span of file `f`.
    pub fn slice(&self, f: usize, span: Span) -> &str {
        self.files[f].source.slice(span)
    }
}

struct Collector {
    file: usize,
    defs: Vec<Def>,
    uses: Vec<Use>,
    stages: Vec<StageSite>,
}

impl Collector {
    fn def(&mut self, kind: NameKind, name: &Ident, item: &ast::Item) {
        self.defs.push(Def {
            kind,
            name: name.name.clone(),
            file: self.file,
            name_span: name.span,
            item_span: item.span,
            doc: item.doc.clone(),
        });
    }

    fn use_(&mut self, kind: NameKind, name: &Ident) {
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
                self.def(NameKind::Component, &c.name, item);
                self.expr(&c.expr);
            }
            ItemKind::Task(t) => {
                self.def(NameKind::Task, &t.name, item);
                if let Some(e) = &t.extends {
                    self.use_(NameKind::Task, e);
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
            ItemKind::Params(p) => self.def(NameKind::Params, &p.name, item),
            ItemKind::Rules(r) => {
                self.def(NameKind::Rules, &r.name, item);
                for arm in &r.arms {
                    for a in &arm.actions {
                        if let RuleAction::Next { params, .. } = a {
                            self.use_(NameKind::Params, params);
                        }
                    }
                }
            }
            ItemKind::Curriculum(c) => {
                self.def(NameKind::Curriculum, &c.name, item);
                let mut index = 0;
                for ci in &c.items {
                    match ci {
                        CurriculumItem::Rules { name, .. } => self.use_(NameKind::Rules, name),
                        CurriculumItem::Default { name, .. } => self.use_(NameKind::Params, name),
                        CurriculumItem::Stage(s) => {
                            self.use_(NameKind::Task, &s.task);
                            for m in &s.mods {
                                if let StageMod::With { params, .. } = m {
                                    self.use_(NameKind::Params, params);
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
                self.def(NameKind::Generate, &g.name, item);
                for gi in &g.items {
                    match gi {
                        GenerateItem::Target { task, .. } => self.use_(NameKind::Task, task),
                        GenerateItem::From { tasks, .. } => {
                            for t in tasks {
                                self.use_(NameKind::Task, t);
                            }
                        }
                        GenerateItem::Rules { name, .. } => self.use_(NameKind::Rules, name),
                        GenerateItem::MaxStages { .. } => {}
                    }
                }
            }
            ItemKind::Sweep(s) => {
                self.def(NameKind::Sweep, &s.name, item);
                for si in &s.items {
                    match si {
                        SweepItem::Curriculum { name, .. } => self.use_(NameKind::Curriculum, name),
                        SweepItem::StageLength { task, .. } => self.use_(NameKind::Task, task),
                        SweepItem::StageParams { task, values, .. } => {
                            self.use_(NameKind::Task, task);
                            for v in values {
                                self.use_(NameKind::Params, v);
                            }
                        }
                        SweepItem::Rules { values, .. } => {
                            for v in values {
                                self.use_(NameKind::Rules, v);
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
            ExprKind::Name(n) => self.use_(NameKind::Component, n),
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
pub fn effective_reward<'s>(names: &'s NameIndex, task: &str) -> Option<(&'s str, String)> {
    let mut name = task.to_string();
    for _ in 0..64 {
        let def = names.def(NameKind::Task, &name)?;
        let ast = names.files[def.file].ast.as_ref()?;
        let t = ast.items.iter().find_map(|i| match &i.kind {
            ItemKind::Task(t) if t.name.span == def.name_span => Some(t),
            _ => None,
        })?;
        if let Some(r) = t.items.iter().find_map(|ti| match ti {
            TaskItem::Reward(r) => Some(r),
            _ => None,
        }) {
            return Some((names.slice(def.file, r.span), def.name.clone()));
        }
        name = t.extends.as_ref()?.name.clone();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::NameKind;
    use crate::check::check_buffer;
    use std::path::Path;

    const LIB: &str =
        "component a = dist(tips, block_2)\ntask t { reward = 1 a  success = a < 0.1 }\n";

    fn lib(p: &Path) -> Option<String> {
        (p == Path::new("v/lib.kcac")).then(|| LIB.to_string())
    }

    /// A name declared in an import and again in the importer resolves where the checker
    /// keeps it (the import's), and the duplicate is reported at the importer's.
    #[test]
    fn a_name_resolves_to_the_declaration_the_checker_keeps() {
        let root = "import \"lib.kcac\"\ntask t { reward = 2 a  success = a < 0.1 }\n";
        let b = check_buffer(Path::new("v/main.kcac"), root, &lib);
        let dup = (b.diagnostics.iter())
            .find(|d| d.code == "kcac::name::duplicate")
            .expect("the duplicate is reported");
        assert_eq!(dup.file.as_ref().unwrap().path, Path::new("v/main.kcac"));
        let def = b.names.def(NameKind::Task, "t").unwrap();
        assert_eq!(b.names.files[def.file].source.path, Path::new("v/lib.kcac"));
        // The use in the root resolves, errors or not.
        let at = root
            .find("1 a")
            .map_or(root.find("2 a").unwrap() + 2, |i| i + 2);
        assert_eq!(
            b.names.at(0, at).map(|(k, n, _)| (k, n)),
            Some((NameKind::Component, "a"))
        );
    }

    /// The index exists when the program has errors, and covers every file that parsed.
    #[test]
    fn the_index_outlives_errors_and_cycles() {
        let cyc = |p: &Path| match p.to_str() {
            Some("v/a.kcac") => Some("import \"main.kcac\"\ncomponent x = 1\n".to_string()),
            _ => None,
        };
        let root = "import \"a.kcac\"\ntask t { reward = 1 x  success = x < oops }\n";
        let b = check_buffer(Path::new("v/main.kcac"), root, &cyc);
        assert!(b.program.is_none());
        assert!(b
            .diagnostics
            .iter()
            .any(|d| d.code == "kcac::import::cycle"));
        let def = b.names.def(NameKind::Component, "x").unwrap();
        assert_eq!(b.names.files[def.file].source.path, Path::new("v/a.kcac"));
        assert!(b.names.def(NameKind::Task, "t").is_some());
    }
}
