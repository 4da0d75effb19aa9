//! The module layering that HACKING.md draws, checked: every `crate::X` a module names
//! (in `use` lines or paths) must be one of the modules it may depend on. The table below
//! is the diagram; a new module, or a new arrow, is added here and in HACKING.md together.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Module → the modules it may use. Leaves first; each phase of the pipeline may use the
/// ones before it, never one after it.
const LAYERS: &[(&str, &[&str])] = &[
    // Leaves: shared words and runtime pieces that know nothing of the pipeline.
    ("num", &[]),
    ("text", &[]),
    ("atomic", &[]),
    ("env", &[]),
    ("vocab", &["num"]),
    ("syntax", &["num"]),
    ("reward", &["num"]),
    ("sim", &["env", "num", "vocab", "reward"]),
    ("rl", &["env", "num", "vocab", "atomic"]),
    // The pipeline.
    ("check", &["num", "vocab", "syntax", "reward"]),
    ("analysis", &["num", "vocab", "reward", "check"]),
    (
        "plan",
        &[
            "num", "vocab", "text", "syntax", "reward", "check", "analysis",
        ],
    ),
    // The run directory's contract (files, rows, events): below the executor that writes it,
    // so that its readers need not know the executor.
    ("rundir", &["num", "vocab", "atomic", "plan"]),
    (
        "run",
        &[
            "num", "vocab", "text", "atomic", "env", "reward", "sim", "rl", "plan", "rundir",
        ],
    ),
    (
        "report",
        &["num", "vocab", "text", "atomic", "plan", "rundir"],
    ),
    // On top.
    // Drawing episodes (pure: poses → frames → GIF/PNG), and the report's episodes section.
    (
        "render",
        &[
            "num", "vocab", "text", "atomic", "env", "reward", "sim", "plan", "rundir", "run",
            "report",
        ],
    ),
    (
        "sweep",
        &[
            "num", "vocab", "text", "atomic", "check", "analysis", "plan", "rundir", "report",
        ],
    ),
    // Editor support: the formatter (tokens and comments, checked by reparsing) and the
    // language server.
    ("fmt", &["num", "atomic", "syntax", "check"]),
    (
        "lsp",
        &["num", "vocab", "syntax", "check", "analysis", "plan", "fmt"],
    ),
    // The rules M fitted from sweeps' results.
    (
        "fit",
        &[
            "num", "vocab", "text", "atomic", "check", "analysis", "plan", "rundir", "report",
            "sweep", "fmt",
        ],
    ),
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The `.rs` files of module `name`: `src/name.rs` or everything under `src/name/`.
fn files_of(name: &str) -> Vec<PathBuf> {
    let single = src().join(format!("{name}.rs"));
    if single.is_file() {
        return vec![single];
    }
    let mut out = Vec::new();
    let mut stack = vec![src().join(name)];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Every `crate::NAME` in a file's code (line comments skipped), with its line.
fn crate_refs(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(k) = rest.find("crate::") {
            let after = &rest[k + "crate::".len()..];
            let name: String = after
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.push((i + 1, name));
            }
            rest = after;
        }
    }
    out
}

/// The top-level modules `src/lib.rs` declares.
fn declared_modules() -> BTreeSet<String> {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect()
}

#[test]
fn every_module_is_in_the_layer_table() {
    let table: BTreeSet<String> = LAYERS.iter().map(|(m, _)| m.to_string()).collect();
    let declared = declared_modules();
    let missing: Vec<&String> = declared.difference(&table).collect();
    let stale: Vec<&String> = table.difference(&declared).collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "tests/layering.rs and src/lib.rs disagree: not in the table {missing:?}, not a module {stale:?} \
         (add the module with its allowed dependencies here and in HACKING.md)"
    );
}

#[test]
fn no_module_uses_one_above_it() {
    let allowed: BTreeMap<&str, &[&str]> = LAYERS.iter().copied().collect();
    let mut violations = Vec::new();
    for (module, may_use) in LAYERS {
        for file in files_of(module) {
            let text = std::fs::read_to_string(&file).unwrap();
            for (line, used) in crate_refs(&text) {
                let known = allowed.contains_key(used.as_str());
                if used != *module && known && !may_use.contains(&used.as_str()) {
                    violations.push(format!(
                        "{}:{line}: `{module}` uses `crate::{used}`, which is not below it",
                        file.strip_prefix(src().parent().unwrap())
                            .unwrap()
                            .display()
                    ));
                }
            }
        }
    }
    assert!(
        violations.is_empty(),
        "upward or sideways arrows (see HACKING.md's layers):\n{}",
        violations.join("\n")
    );
}

#[test]
fn the_table_has_no_cycles() {
    // Each module may only use modules listed before it.
    let mut seen: BTreeSet<&str> = BTreeSet::new();
    for (module, may_use) in LAYERS {
        for dep in *may_use {
            assert!(
                seen.contains(dep),
                "`{module}` may use `{dep}`, listed after it"
            );
        }
        seen.insert(module);
    }
}

#[test]
fn the_scanner_sees_paths_and_skips_comments() {
    let refs =
        crate_refs("use crate::plan::{self, Plan};\nlet x = crate::run::go(); // crate::report\n");
    assert_eq!(refs, [(1, "plan".to_string()), (2, "run".to_string())]);
}
