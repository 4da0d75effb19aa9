//! The TextMate grammar (editors/vscode/syntaxes/kcac.tmLanguage.json) against the shipped
//! curricula: run by a small TextMate interpreter (first match wins by position, then by
//! pattern order; `begin`/`end` regions carry over lines), every non-blank character of
//! every curriculum gets a scope of its own, and every scope the grammar names appears.

use regex::Regex;
use serde_json::Value;
use std::collections::{BTreeSet, HashMap};
use std::path::Path;

enum Pattern {
    Match {
        re: Regex,
        name: Option<String>,
        captures: Vec<(usize, String)>,
    },
    Region {
        begin: Regex,
        end: Regex,
        name: String,
        inner: Vec<Pattern>,
    },
}

fn compile(v: &Value, repo: &HashMap<String, Value>, depth: usize) -> Vec<Pattern> {
    assert!(depth < 8, "includes nest too deep");
    let mut out = Vec::new();
    for p in v.as_array().expect("patterns is a list") {
        if let Some(inc) = p.get("include").and_then(Value::as_str) {
            let key = inc.strip_prefix('#').expect("only #repository includes");
            let r = repo
                .get(key)
                .unwrap_or_else(|| panic!("no repository entry {key}"));
            out.extend(compile(&r["patterns"], repo, depth + 1));
        } else if let Some(m) = p.get("match").and_then(Value::as_str) {
            let captures = p
                .get("captures")
                .and_then(Value::as_object)
                .map(|c| {
                    c.iter()
                        .map(|(k, v)| (k.parse().unwrap(), v["name"].as_str().unwrap().to_string()))
                        .collect()
                })
                .unwrap_or_default();
            out.push(Pattern::Match {
                re: Regex::new(m).unwrap_or_else(|e| panic!("{m}: {e}")),
                name: p.get("name").and_then(Value::as_str).map(String::from),
                captures,
            });
        } else {
            let begin = p["begin"].as_str().expect("begin");
            let end = p["end"].as_str().expect("end");
            out.push(Pattern::Region {
                begin: Regex::new(begin).unwrap(),
                end: Regex::new(end).unwrap(),
                name: p["name"].as_str().expect("a region has a name").to_string(),
                inner: p
                    .get("patterns")
                    .map(|ps| compile(ps, repo, depth + 1))
                    .unwrap_or_default(),
            });
        }
    }
    out
}

fn grammar() -> (Vec<Pattern>, BTreeSet<String>) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("editors/vscode/syntaxes/kcac.tmLanguage.json");
    let g: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(g["scopeName"], "source.kcac");
    let repo: HashMap<String, Value> = g["repository"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let mut names = BTreeSet::new();
    fn walk(v: &Value, names: &mut BTreeSet<String>) {
        match v {
            Value::Object(m) => {
                if let Some(Value::String(n)) = m.get("name") {
                    names.insert(n.clone());
                }
                m.values().for_each(|x| walk(x, names));
            }
            Value::Array(a) => a.iter().for_each(|x| walk(x, names)),
            _ => {}
        }
    }
    walk(&g["repository"], &mut names);
    (compile(&g["patterns"], &repo, 0), names)
}

/// Scopes per byte of `text` ("" where no rule applies).
fn scopes(patterns: &[Pattern], text: &str) -> Vec<String> {
    let mut out = vec![String::new(); text.len()];
    // An open region: its end, its name and its inner patterns.
    let mut open: Option<(&Regex, &str, &[Pattern])> = None;
    let mut line_start = 0;
    for line in text.split_inclusive('\n') {
        let body = line.trim_end_matches('\n');
        let mut i = 0;
        while i < body.len() {
            if let Some((end, name, inner)) = open {
                // Inside a region: its own patterns or its end, whichever comes first.
                let e = end.find_at(body, i);
                let sub = first(inner, body, i);
                let inner_first = match (&e, &sub) {
                    (_, Some((s, _, _))) => e.as_ref().is_none_or(|e| *s < e.start()),
                    _ => false,
                };
                if let (true, Some((s, len, scope))) = (inner_first, sub) {
                    out[line_start + i..line_start + s].fill(name.to_string());
                    out[line_start + s..line_start + s + len].fill(scope);
                    i = s + len.max(1);
                } else if let Some(e) = e {
                    out[line_start + i..line_start + e.end()].fill(name.to_string());
                    i = e.end().max(i + 1);
                    open = None;
                } else {
                    out[line_start + i..line_start + body.len()].fill(name.to_string());
                    i = body.len();
                }
                continue;
            }
            // The earliest match of any pattern; ties go to the earlier pattern.
            let mut best: Option<(usize, usize, usize)> = None; // (start, end, index)
            for (k, p) in patterns.iter().enumerate() {
                let m = match p {
                    Pattern::Match { re, .. } => re.find_at(body, i),
                    Pattern::Region { begin, .. } => begin.find_at(body, i),
                };
                if let Some(m) = m {
                    if best.is_none_or(|b| m.start() < b.0) && m.end() > m.start() {
                        best = Some((m.start(), m.end(), k));
                    }
                }
            }
            let Some((s, e, k)) = best else { break };
            match &patterns[k] {
                Pattern::Match { re, name, captures } => {
                    if let Some(n) = name {
                        out[line_start + s..line_start + e].fill(n.clone());
                    }
                    if let Some(c) = re.captures_at(body, s) {
                        for (g, n) in captures {
                            if let Some(m) = c.get(*g) {
                                out[line_start + m.start()..line_start + m.end()].fill(n.clone());
                            }
                        }
                    }
                }
                Pattern::Region {
                    end, name, inner, ..
                } => {
                    out[line_start + s..line_start + e].fill(name.clone());
                    open = Some((end, name, inner));
                }
            }
            i = e;
        }
        line_start += line.len();
    }
    out
}

/// A region's inner patterns: the first match at or after `i`: (start, len, scope).
fn first(patterns: &[Pattern], body: &str, i: usize) -> Option<(usize, usize, String)> {
    patterns
        .iter()
        .filter_map(|p| match p {
            Pattern::Match { re, name, .. } => re
                .find_at(body, i)
                .filter(|m| m.end() > m.start())
                .map(|m| (m.start(), m.len(), name.clone().unwrap_or_default())),
            Pattern::Region { .. } => None,
        })
        .min_by_key(|m| m.0)
}

#[test]
fn every_character_of_the_curricula_is_scoped_and_every_scope_is_used() {
    let (patterns, names) = grammar();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula");
    let mut seen = BTreeSet::new();
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "kcac"))
        .collect();
    files.sort();
    assert!(files.len() > 10);
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let sc = scopes(&patterns, &text);
        for (i, c) in text.char_indices() {
            if !c.is_whitespace() {
                let (line, col) = (
                    text[..i].matches('\n').count() + 1,
                    i - text[..i].rfind('\n').map_or(0, |k| k + 1) + 1,
                );
                assert!(
                    !sc[i].is_empty(),
                    "{}:{line}:{col}: `{c}` has no scope",
                    path.display()
                );
            }
        }
        seen.extend(sc.into_iter().filter(|s| !s.is_empty()));
    }
    // The shipped curricula have no strings with escapes and no block comments; a sample
    // covers them.
    let extra = "import \"a\\\"b.kcac\" /* a block\ncomment */\n";
    seen.extend(
        scopes(&patterns, extra)
            .into_iter()
            .filter(|s| !s.is_empty()),
    );
    let unused: Vec<_> = names.difference(&seen).collect();
    assert!(
        unused.is_empty(),
        "scopes never used by the curricula: {unused:?}"
    );
}

#[test]
fn the_interpreter_scopes_a_sample_as_expected() {
    let (patterns, _) = grammar();
    let text = "/// doc\ncomponent end = delta(dist(tips, block_2)) /* a\nb */ + 1\n";
    let sc = scopes(&patterns, text);
    let at = |s: &str| sc[text.find(s).unwrap()].clone();
    assert_eq!(at("/// doc"), "comment.line.documentation.kcac");
    assert_eq!(at("component"), "storage.type.kcac");
    assert_eq!(at("end"), "entity.name.function.kcac");
    assert_eq!(at("delta"), "support.function.builtin.kcac");
    assert_eq!(at("tips"), "variable.language.entity.kcac");
    assert_eq!(at("b */"), "comment.block.kcac");
    assert_eq!(at("+ 1"), "keyword.operator.arithmetic.kcac");
    assert_eq!(at("1\n"), "constant.numeric.kcac");
}
