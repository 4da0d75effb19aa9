//! `kcacc fmt`'s three properties over every shipped curriculum and over the mutation
//! corpus' files that check clean: it keeps every comment, it is idempotent, and the plan
//! compiled from the formatted file equals the original's except for the source (path and
//! hash) and the source positions and text quoted in provenance.

mod fuzz_support;

use kcac::plan;
use serde_json::Value;
use std::path::Path;

/// Every plan a file gives (one per curriculum, or the plan of every task), as JSON with
/// the source and provenance positions taken out; `Err` text for a plan that fails.
fn plans(path: &Path) -> Vec<Result<Value, String>> {
    let loaded = match plan::load_compilation(path) {
        Ok(l) => l,
        Err(e) => return vec![Err(format!("does not check: {e}"))],
    };
    let names = loaded.compilation.curriculum_names();
    let picks: Vec<Option<&str>> = if names.is_empty() {
        vec![None]
    } else {
        names.iter().map(|n| Some(n.as_str())).collect()
    };
    picks
        .into_iter()
        .map(|c| match loaded.plan(c) {
            Ok(p) => {
                let mut v = serde_json::to_value(&p).expect("plan serializes");
                v.as_object_mut().unwrap().remove("source");
                for stage in v["stages"].as_array_mut().unwrap() {
                    for pv in stage["provenance"].as_array_mut().unwrap() {
                        let origin = pv["origin"].as_object_mut().unwrap();
                        for k in ["line", "arm", "file"] {
                            origin.remove(k);
                        }
                    }
                }
                Ok(v)
            }
            // Build errors quote lines; only their count is compared.
            Err(e) => Err(format!("{} build errors", e.diagnostics().len())),
        })
        .collect()
}

/// The comments of a text, in order, each with its trailing blanks dropped.
fn comments(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    let mut in_string = false;
    while let Some(i) = rest.find(['/', '"', '\n']) {
        let c = rest.as_bytes()[i];
        let tail = &rest[i..];
        if c == b'\n' {
            in_string = false;
            rest = &rest[i + 1..];
        } else if c == b'"' {
            in_string = !in_string;
            rest = &rest[i + 1..];
        } else if !in_string && tail.starts_with("//") {
            let end = tail.find('\n').unwrap_or(tail.len());
            out.push(tail[..end].trim_end().to_string());
            rest = &tail[end..];
        } else if !in_string && tail.starts_with("/*") {
            let end = tail.find("*/").map_or(tail.len(), |k| k + 2);
            let body: Vec<&str> = tail[..end].split('\n').map(str::trim_end).collect();
            out.push(body.join("\n"));
            rest = &tail[end..];
        } else {
            rest = &rest[i + 1..];
        }
    }
    out
}

/// Format `text` (which parses), check idempotence and comments, and compare the plans of
/// the original and formatted file, written as `name` in two copies of the curricula.
fn assert_properties(what: &str, name: &str, text: &str, orig_dir: &Path, fmt_dir: &Path) {
    let formatted = kcac::fmt::format_text(Path::new(name), text)
        .unwrap_or_else(|d| panic!("{what}: not formatted: {}", d[0]));
    let again = kcac::fmt::format_text(Path::new(name), &formatted).expect("formats again");
    assert_eq!(again, formatted, "{what}: fmt is not idempotent");
    assert_eq!(
        comments(&formatted),
        comments(text),
        "{what}: comments changed"
    );
    std::fs::write(orig_dir.join(name), text).unwrap();
    std::fs::write(fmt_dir.join(name), &formatted).unwrap();
    let (a, b) = (plans(&orig_dir.join(name)), plans(&fmt_dir.join(name)));
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a.iter().zip(&b) {
        assert!(x == y, "{what}: plans differ\n{x:?}\n{y:?}");
    }
}

fn copies() -> (tempfile::TempDir, tempfile::TempDir) {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (name, bytes) in fuzz_support::sources() {
        std::fs::write(a.path().join(&name), &bytes).unwrap();
        std::fs::write(b.path().join(&name), &bytes).unwrap();
    }
    (a, b)
}

#[test]
fn shipped_curricula_keep_their_meaning_and_comments() {
    let (a, b) = copies();
    let sources = fuzz_support::sources();
    assert!(sources.len() > 10);
    for (name, bytes) in &sources {
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert_properties(name, name, &text, a.path(), b.path());
        // Put the pristine file back: later files import it.
        std::fs::write(a.path().join(name), bytes).unwrap();
        std::fs::write(b.path().join(name), bytes).unwrap();
    }
}

#[test]
fn shipped_curricula_are_formatted() {
    for (name, bytes) in fuzz_support::sources() {
        let text = String::from_utf8(bytes).unwrap();
        let out = kcac::fmt::format_text(Path::new(&name), &text).unwrap();
        assert!(
            out == text,
            "{name} is not in the canonical layout: run `kcacc fmt curricula/{name}`"
        );
    }
}

#[test]
fn scrambled_layouts_of_the_curricula_format_back() {
    // Every curriculum with its whitespace rewritten (indentation removed, runs of spaces
    // doubled) formats to the same text as the original: the layout is canonical.
    for (name, bytes) in fuzz_support::sources() {
        let text = String::from_utf8(bytes).unwrap();
        let scrambled: String = text
            .lines()
            .map(|l| {
                let t = l.trim_start();
                if t.contains("//") || t.contains("/*") || t.contains('"') {
                    t.to_string()
                } else {
                    t.replace(' ', "   ").replace("(", "( ").replace(",", " ,")
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let want = kcac::fmt::format_text(Path::new(&name), &text).unwrap();
        let got = kcac::fmt::format_text(Path::new(&name), &scrambled)
            .unwrap_or_else(|d| panic!("{name}: {}", d[0]));
        assert_eq!(got, want, "{name}");
    }
}

#[test]
fn mutated_curricula_that_check_clean_keep_their_meaning() {
    let sources = fuzz_support::sources();
    let (a, b) = copies();
    let (mut clean, mut parsed, mut refused) = (0, 0, 0);
    for case in 0..1000 {
        let (name, bytes) = fuzz_support::case(&sources, case);
        let Ok(text) = String::from_utf8(bytes) else {
            continue;
        };
        let file = format!("case_{name}");
        let path = a.path().join(&file);
        std::fs::write(&path, &text).unwrap();
        let checks = kcac::check::load_program(&path).is_ok();
        match kcac::fmt::format_text(Path::new(&file), &text) {
            Ok(out) => {
                parsed += 1;
                let again = kcac::fmt::format_text(Path::new(&file), &out).unwrap();
                assert_eq!(again, out, "case {case}: not idempotent");
                assert_eq!(comments(&out), comments(&text), "case {case}: comments");
                if checks {
                    clean += 1;
                    assert_properties(&format!("case {case}"), &file, &text, a.path(), b.path());
                }
            }
            Err(d) => {
                refused += 1;
                assert!(!checks, "case {case}: a clean file was refused: {}", d[0]);
                assert!(
                    d.iter().all(|d| d.code != "kcac::fmt::internal"),
                    "case {case}: {}",
                    d[0]
                );
            }
        }
    }
    // Both paths must be exercised (the split depends on which curricula are shipped).
    assert!(
        clean > 20 && refused > 200,
        "clean {clean}, parsed {parsed}, refused {refused}"
    );
}
