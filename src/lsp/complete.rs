//! Completion: what may come at the cursor, judged from the tokens before it (so it works
//! on a half-written file) — declared names of the kind the keyword before wants, params
//! keys inside a `params` block, scene settings inside `scene` (both from the key table,
//! `vocab::keys`), and in expressions the
//! components, entities and built-in functions with their signatures.

use super::symbols::{NameKind, Symbols};
use crate::syntax::lex::{self, Kind, Tok};
use crate::vocab::keys::{PARAMS, SCENE};
use lsp_types::{CompletionItem, CompletionItemKind, Documentation, InsertTextFormat};

/// The built-in functions: name, signature, what it computes. (Kept equal to the
/// checker's list by a test that calls each with this arity.)
pub const BUILTINS: &[(&str, &str, &str)] = &[
    (
        "dist",
        "dist(a, b)",
        "the distance of two points (Vec3 or tips)",
    ),
    (
        "dist_xy",
        "dist_xy(a, b)",
        "the x-y distance of two points (Vec3 or tips)",
    ),
    ("delta", "delta(x)", "x now minus x at the previous step"),
    ("init", "init(x)", "x at reset"),
    (
        "overlap",
        "overlap(block, goal)",
        "the fractional overlap of a block with a goal, e.g. overlap(block_2, goal_2)",
    ),
    ("abs", "abs(x)", "the absolute value"),
    ("min", "min(a, b)", "the smaller of two numbers"),
    ("max", "max(a, b)", "the larger of two numbers"),
    ("clamp", "clamp(x, lo, hi)", "x limited to [lo, hi]"),
    ("norm", "norm(v)", "the Euclidean norm"),
    (
        "force",
        "force(block)",
        "each fingertip's contact force on the block (N), a Vec3: x, y, z for fingers 0, 1, 2",
    ),
    (
        "grasped",
        "grasped(block, newtons)",
        "two fingertips press on the block from opposite sides with at least that force",
    ),
    (
        "contact",
        "contact(a, b)",
        "the contact force block a exerts on block b (N), a Vec3 into b",
    ),
];

/// The entities a reward or placement reads.
pub const ENTITIES: &[(&str, &str)] = &[
    ("block_1", "the first block's centre (Vec3)"),
    ("block_2", "the second block's centre (Vec3)"),
    ("goal_1", "the first goal's centre (Vec3)"),
    ("goal_2", "the second goal's centre (Vec3)"),
    ("tips", "the three fingertip positions"),
    ("joint_pos", "the nine joint positions"),
    ("joint_vel", "the nine joint velocities"),
    ("time", "seconds since the episode began"),
];

const TOP_KEYWORDS: &[&str] = &[
    "import",
    "scene",
    "component",
    "task",
    "params",
    "rules",
    "curriculum",
    "generate",
    "sweep",
];
const TASK_KEYWORDS: &[&str] = &[
    "reward", "success", "episode", "jitter", "yaw", "when", "else",
];
const CURRICULUM_KEYWORDS: &[&str] = &[
    "stage", "for", "until", "with", "transfer", "seeds", "evaluate", "rules", "default",
];
const RULES_KEYWORDS: &[&str] = &["metric", "similarity", "after", "next", "in"];

/// What the cursor is in.
#[derive(Debug, PartialEq)]
enum Context {
    /// A name of this kind is wanted (after `extends`, `with`, ...).
    Name(NameKind),
    /// At the start of an entry of a `params` block.
    ParamKey,
    SceneKey,
    /// Inside an expression (after `=`, an operator, `(`...).
    Expr,
    /// Between declarations, or inside a block of this keyword.
    Block(Option<&'static str>),
}

fn context(toks: &[Tok<'_>]) -> Context {
    // The declaration the cursor is in and whether inside its braces.
    let mut decl: Option<&'static str> = None;
    let mut open: Vec<&str> = Vec::new();
    for t in toks {
        if open.is_empty() && t.kind == Kind::Word {
            if let Some(k) = TOP_KEYWORDS.iter().find(|k| **k == t.text) {
                decl = Some(k);
            }
        }
        if t.is("{") || t.is("(") || t.is("[") {
            open.push(t.text);
        } else if t.is("}") || t.is(")") || t.is("]") {
            open.pop();
        }
    }
    let depth = open.len();
    let in_brackets = matches!(open.last(), Some(&"(") | Some(&"["));
    let code: Vec<&Tok<'_>> = toks.iter().filter(|t| !t.is_comment()).collect();
    let last = code.last().copied();
    if let Some(l) = last {
        if l.kind == Kind::Word {
            let wanted = match (decl, l.text) {
                (_, "extends" | "stage" | "target" | "from") => Some(NameKind::Task),
                (_, "with" | "default" | "next") => Some(NameKind::Params),
                (Some("curriculum" | "generate" | "sweep"), "rules") => Some(NameKind::Rules),
                (Some("sweep"), "curriculum") => Some(NameKind::Curriculum),
                _ => None,
            };
            if let Some(k) = wanted {
                return Context::Name(k);
            }
        }
        // `from a, b, `: a `,` in a generate block continues its task list.
        if l.is(",") && decl == Some("generate") {
            return Context::Name(NameKind::Task);
        }
    }
    if depth > 0 && decl == Some("params") && starts_entry(last) {
        return Context::ParamKey;
    }
    if depth > 0 && decl == Some("scene") && starts_entry(last) {
        return Context::SceneKey;
    }
    let in_expr = last.is_some_and(|l| {
        (l.kind == Kind::Punct && !l.is("{") && !l.is("}") && !l.is(","))
            || matches!(l.text, "when" | "not" | "and" | "or" | "else")
            || (l.is(",") && in_brackets)
    });
    if in_expr && matches!(decl, Some("component" | "task")) {
        return Context::Expr;
    }
    Context::Block(if depth == 0 { None } else { decl })
}

/// After `{` or `,` (or a value) in a `params`/`scene` block: a key comes next.
fn starts_entry(last: Option<&Tok<'_>>) -> bool {
    match last {
        None => true,
        Some(l) => {
            l.is("{") || l.is(",") || matches!(l.kind, Kind::Number | Kind::Punct | Kind::Word)
        }
    }
}

fn item(label: &str, kind: CompletionItemKind, detail: &str) -> CompletionItem {
    CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail: (!detail.is_empty()).then(|| detail.to_string()),
        ..Default::default()
    }
}

fn kind_of(k: NameKind) -> CompletionItemKind {
    match k {
        NameKind::Component => CompletionItemKind::FUNCTION,
        NameKind::Task => CompletionItemKind::CLASS,
        NameKind::Params => CompletionItemKind::STRUCT,
        NameKind::Rules => CompletionItemKind::ENUM,
        NameKind::Curriculum | NameKind::Generate | NameKind::Sweep => CompletionItemKind::MODULE,
    }
}

fn names(syms: &Symbols, kind: NameKind, out: &mut Vec<CompletionItem>) {
    for d in syms.names(kind) {
        let mut it = item(&d.name, kind_of(kind), kind.word());
        if let Some(doc) = &d.doc {
            it.documentation = Some(Documentation::String(doc.clone()));
        }
        out.push(it);
    }
}

fn keywords(words: &[&str], out: &mut Vec<CompletionItem>) {
    for w in words {
        out.push(item(w, CompletionItemKind::KEYWORD, "keyword"));
    }
}

/// Completions at byte `offset` of `text` (the root file of `syms`).
pub fn complete(text: &str, offset: usize, syms: &Symbols) -> Vec<CompletionItem> {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    // The word being typed is not context.
    let head = &text[..offset];
    // After the last character that is not part of a name (which may be several bytes).
    let word_start = head
        .char_indices()
        .rev()
        .find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '_'))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let ctx = match lex::scan(&text[..word_start]) {
        Ok(toks) => context(&toks),
        Err(_) => Context::Block(None),
    };
    let mut out = Vec::new();
    match ctx {
        Context::Name(kind) => names(syms, kind, &mut out),
        Context::ParamKey => {
            for spec in &PARAMS {
                out.push(item(spec.key, CompletionItemKind::PROPERTY, spec.meaning));
            }
            keywords(&["auto"], &mut out);
        }
        Context::SceneKey => {
            for spec in &SCENE {
                out.push(item(spec.key, CompletionItemKind::PROPERTY, spec.meaning));
            }
        }
        Context::Expr => {
            names(syms, NameKind::Component, &mut out);
            for (name, d) in ENTITIES {
                out.push(item(name, CompletionItemKind::VARIABLE, d));
            }
            for (name, sig, d) in BUILTINS {
                let mut it = item(name, CompletionItemKind::FUNCTION, sig);
                it.documentation = Some(Documentation::String(format!("{sig}: {d}")));
                it.insert_text = Some(format!("{name}($0)"));
                it.insert_text_format = Some(InsertTextFormat::SNIPPET);
                out.push(it);
            }
            keywords(&["when", "else", "not", "and", "or"], &mut out);
        }
        Context::Block(decl) => match decl {
            None => keywords(TOP_KEYWORDS, &mut out),
            Some("task") => {
                keywords(TASK_KEYWORDS, &mut out);
                for (name, d) in ENTITIES.iter().filter(|(n, _)| n.starts_with(['b', 'g'])) {
                    out.push(item(name, CompletionItemKind::VARIABLE, d));
                }
                names(syms, NameKind::Component, &mut out);
            }
            Some("curriculum") => keywords(CURRICULUM_KEYWORDS, &mut out),
            Some("rules") => keywords(RULES_KEYWORDS, &mut out),
            Some("generate") => keywords(
                &["target", "from", "rules", "at", "most", "stages"],
                &mut out,
            ),
            Some("sweep") => keywords(
                &["curriculum", "stage", "for", "with", "rules", "seeds"],
                &mut out,
            ),
            Some(_) => {}
        },
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx(s: &str) -> Context {
        context(&lex::scan(s).unwrap())
    }

    fn help_list(text: &str, after: &str) -> Vec<String> {
        let (_, diags) = crate::check::check_source(std::path::Path::new("t.kcac"), text);
        let help = diags
            .iter()
            .find_map(|d| d.help.clone().filter(|h| h.contains(after)))
            .unwrap_or_else(|| panic!("no help with {after:?} for {text}"));
        let list = help.split(after).nth(1).unwrap();
        list.split(", ")
            .map(|s| s.trim_end_matches('.').to_string())
            .collect()
    }

    #[test]
    fn the_tables_are_the_checkers() {
        let builtins = help_list(
            "component c = nosuchthing(1)\n",
            "the built-in functions are ",
        );
        let mine: Vec<String> = BUILTINS.iter().map(|b| b.0.to_string()).collect();
        assert_eq!(mine, builtins);
        let keys = help_list("params p { zzzzzz 1 }\n", "the keys are ");
        let mine: Vec<String> = PARAMS.iter().map(|k| k.key.to_string()).collect();
        assert_eq!(mine, keys);
        // Each signature has the arity the checker wants.
        for (name, sig, _) in BUILTINS {
            let n = sig.matches(',').count() + 1;
            let args = vec!["1"; n].join(", ");
            let (_, diags) = crate::check::check_source(
                std::path::Path::new("t.kcac"),
                &format!("component c = {name}({args})\n"),
            );
            assert!(
                diags.iter().all(|d| d.code != "kcac::type::arity"),
                "{sig}: {:?}",
                diags.iter().map(|d| d.to_string()).collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn contexts() {
        assert_eq!(ctx("task a extends "), Context::Name(NameKind::Task));
        assert_eq!(
            ctx("curriculum c {\n  stage a with "),
            Context::Name(NameKind::Params)
        );
        assert_eq!(
            ctx("curriculum c {\n  rules "),
            Context::Name(NameKind::Rules)
        );
        assert_eq!(
            ctx("rules r { similarity < 0.5 => next "),
            Context::Name(NameKind::Params)
        );
        assert_eq!(ctx("params p {\n  gamma 0.9,\n  "), Context::ParamKey);
        assert_eq!(ctx("params p {\n  gamma 0.9\n  "), Context::ParamKey);
        assert_eq!(ctx("scene { "), Context::SceneKey);
        assert_eq!(ctx("component a = "), Context::Expr);
        assert_eq!(ctx("task t { reward = 1 x + "), Context::Expr);
        assert_eq!(ctx("component a = dist(tips, "), Context::Expr);
        assert_eq!(ctx("task t {\n  "), Context::Block(Some("task")));
        assert_eq!(ctx("component a = x\n"), Context::Block(None));
        assert_eq!(ctx(""), Context::Block(None));
    }
}
