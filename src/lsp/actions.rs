//! Code actions: the mechanical fixes a diagnostic's own text names — a "did you mean
//! `x`?" help (replace the name) and a rules gap "similarity in [a, b) is not covered"
//! (add an arm for that interval, with the actions of the arm next to it).

use super::symbols::Symbols;
use crate::check::Diagnostic;
use crate::syntax::ast::{ItemKind, Span};

/// A fix: a title and text edits (byte spans of the root file, replacement text).
#[derive(Debug, Clone, PartialEq)]
pub struct Fix {
    pub title: String,
    pub edits: Vec<(Span, String)>,
}

fn is_name(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The fixes for one diagnostic of the root file (whose text is `text`).
pub fn fixes(d: &Diagnostic, text: &str, syms: &Symbols) -> Vec<Fix> {
    let mut out = Vec::new();
    let Some(primary) = &d.primary else {
        return out;
    };
    if let Some(help) = &d.help {
        if let Some(rest) = help.split("did you mean `").nth(1) {
            if let Some(name) = rest.split('`').next() {
                let old = text.get(primary.span.start..primary.span.end).unwrap_or("");
                if is_name(name) && is_name(old) && old != name {
                    out.push(Fix {
                        title: format!("Replace `{old}` with `{name}`"),
                        edits: vec![(primary.span, name.to_string())],
                    });
                }
            }
        }
    }
    if d.code == "kcac::rules::gap" {
        if let Some(fix) = missing_arm(d, primary.span, text, syms) {
            out.push(fix);
        }
    }
    out
}

/// `similarity in [0.65, 1] is not covered by any arm of `paper``: a new last arm of that
/// rules block for the interval, acting like the arm the diagnostic points at.
fn missing_arm(d: &Diagnostic, at: Span, text: &str, syms: &Symbols) -> Option<Fix> {
    let interval = d
        .message
        .strip_prefix("similarity in ")?
        .split(" is not covered by any arm of `")
        .collect::<Vec<_>>();
    let [interval, rest] = interval[..] else {
        return None;
    };
    let rules = rest.strip_suffix('`')?;
    // `{x}` (a single point) is written `[x, x]`.
    let interval = match interval.strip_prefix('{').and_then(|s| s.strip_suffix('}')) {
        Some(x) => format!("[{x}, {x}]"),
        None => interval.to_string(),
    };
    let ast = syms.files.first()?.ast.as_ref()?;
    let (block, arms) = ast.items.iter().find_map(|i| match &i.kind {
        ItemKind::Rules(r) if r.name.name == rules => Some((i.span, &r.arms)),
        _ => None,
    })?;
    let near = arms
        .iter()
        .find(|a| a.span.start <= at.start && at.end <= a.span.end)
        .or(arms.last())?;
    let arm_text = text.get(near.span.start..near.span.end)?;
    let actions = arm_text.split_once("=>")?.1.trim();
    // Before the block's closing brace, on a line of its own, indented like the arm.
    let close = block.end.checked_sub(1)?;
    if text.as_bytes().get(close) != Some(&b'}') {
        return None;
    }
    let line_start = text[..near.span.start].rfind('\n').map_or(0, |i| i + 1);
    let indent: String = text[line_start..near.span.start]
        .chars()
        .take_while(|c| c.is_whitespace())
        .collect();
    let before_close = text[..close].trim_end_matches([' ', '\t']);
    let insert = if before_close.ends_with('\n') {
        format!("{indent}similarity in {interval} => {actions}\n")
    } else {
        format!("\n{indent}similarity in {interval} => {actions}\n")
    };
    let at = before_close.len();
    Some(Fix {
        title: format!("Add an arm for similarity in {interval} to `{rules}`"),
        edits: vec![(Span::new(at, at), insert)],
    })
}
