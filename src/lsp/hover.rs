//! Hover text (Markdown): what a name is, from the source (doc comment, written text,
//! `extends` resolved) and, when the file checks clean, from the compilation (presence
//! vector, similarity to every other task, a params set's resolved values, a stage's
//! length and params with the rule arm that chose them).

use super::complete::{BUILTINS, ENTITIES};
use super::index::Facts;
use super::symbols::{effective_reward, NameKind, Symbols};
use crate::vocab::keys::{self, Kind, Spec, PARAMS, SCENE};
use std::fmt::Write;

fn code(s: &mut String, text: &str) {
    let _ = writeln!(s, "```kcac\n{}\n```", text.trim_end());
}

fn doc(s: &mut String, d: &Option<String>) {
    if let Some(d) = d {
        let _ = writeln!(s, "{d}\n");
    }
}

/// Hover for a declared name.
pub fn for_symbol(
    syms: &Symbols,
    facts: Option<&Facts>,
    kind: NameKind,
    name: &str,
) -> Option<String> {
    let def = syms.def(kind, name)?;
    let mut s = String::new();
    let text = syms.slice(def.file, def.item_span);
    let where_ = if def.file == 0 {
        String::new()
    } else {
        format!(" (in {})", syms.path(def.file).display())
    };
    let _ = writeln!(s, "**{} `{name}`**{where_}\n", kind.word());
    doc(&mut s, &def.doc);
    match kind {
        NameKind::Component => code(&mut s, text),
        NameKind::Task => {
            let head = text.lines().next().unwrap_or("");
            if let Some((reward, from)) = effective_reward(syms, name) {
                let via = if from == name {
                    String::new()
                } else {
                    format!(" (inherited from `{from}`)")
                };
                let _ = writeln!(s, "effective reward{via}:");
                code(&mut s, reward);
            } else {
                code(&mut s, head);
            }
            match facts.and_then(|f| f.tasks.get(name).map(|t| (f, t))) {
                Some((f, t)) => {
                    let present: Vec<&str> = f
                        .basis
                        .iter()
                        .zip(&t.presence)
                        .filter(|(_, &p)| p == 1)
                        .map(|(b, _)| b.as_str())
                        .collect();
                    let bits: Vec<String> = t.presence.iter().map(u8::to_string).collect();
                    let _ = writeln!(
                        s,
                        "presence over ({}): [{}] — {}\n",
                        f.basis.join(", "),
                        bits.join(", "),
                        if present.is_empty() {
                            "none".into()
                        } else {
                            present.join(", ")
                        }
                    );
                    if !t.similarity.is_empty() {
                        let _ = writeln!(s, "cosine similarity to the other tasks:\n");
                        for (other, v) in &t.similarity {
                            let _ = writeln!(s, "- `{other}`: {v:.3}");
                        }
                    }
                }
                None => {
                    let _ = writeln!(
                        s,
                        "_(presence and similarity appear when the file checks clean)_"
                    );
                }
            }
        }
        NameKind::Params => {
            code(&mut s, text);
            match facts.and_then(|f| f.params.get(name)) {
                Some(rows) => {
                    let _ = writeln!(s, "resolved values:\n");
                    for (k, v, filled) in rows {
                        let note = if *filled { " _(built-in default)_" } else { "" };
                        let _ = writeln!(s, "- `{k}` = {v}{note}");
                    }
                }
                None => {
                    let _ = writeln!(s, "_(resolved values appear when the file checks clean)_");
                }
            }
        }
        NameKind::Curriculum => {
            code(&mut s, text);
            if let Some(why) = facts.and_then(|f| f.unplanned.get(name)) {
                let _ = writeln!(s, "no plan: {why}");
            }
        }
        NameKind::Rules | NameKind::Generate | NameKind::Sweep => code(&mut s, text),
    }
    Some(s)
}

/// Hover for a `stage` line: its derived length and params, as `kcacc explain` tells it.
pub fn for_stage(facts: Option<&Facts>, curriculum: &str, index: usize, task: &str) -> String {
    let mut s = String::new();
    match facts.and_then(|f| f.stages.get(&(curriculum.to_string(), index))) {
        Some(st) => {
            let _ = writeln!(
                s,
                "**stage {} of {}** of `{curriculum}`: task `{task}`\n\n- length: {}\n- params: `{}`",
                index + 1,
                st.of,
                st.length,
                st.params
            );
            for w in &st.why {
                let _ = writeln!(s, "- {w}");
            }
        }
        None => {
            let _ = writeln!(
                s,
                "**stage {}** of `{curriculum}`: task `{task}`",
                index + 1
            );
            match facts.and_then(|f| f.unplanned.get(curriculum)) {
                Some(why) => {
                    let _ = writeln!(s, "\nno plan: {why}");
                }
                None => {
                    let _ = writeln!(
                        s,
                        "\n_(length and params appear when the file checks clean)_"
                    );
                }
            }
        }
    }
    s
}

/// Hover for a word that is not a declared name: a built-in function, entity, params key
/// or scene setting.
pub fn for_word(word: &str) -> Option<String> {
    if let Some((_, sig, d)) = BUILTINS.iter().find(|b| b.0 == word) {
        return Some(format!("**built-in** `{sig}`\n\n{d}"));
    }
    if let Some((_, d)) = ENTITIES.iter().find(|e| e.0 == word) {
        return Some(format!("**entity** `{word}`\n\n{d}"));
    }
    if let Some(spec) = keys::find(&PARAMS, word) {
        return Some(key_hover("params key", spec));
    }
    if let Some(spec) = keys::find(&SCENE, word) {
        return Some(key_hover("scene setting", spec));
    }
    None
}

/// A key's row of the table: what it sets, what it takes and its default.
fn key_hover<K>(what: &str, spec: &Spec<K>) -> String {
    let range = match spec.kind {
        Kind::Bool | Kind::Word { .. } => String::new(),
        k => format!(", range {}", k.notation()),
    };
    format!(
        "**{what}** `{}`\n\n{}\n\ntakes {}{range}; default {}",
        spec.key,
        spec.meaning,
        spec.kind.wanted(),
        spec.default.text()
    )
}
