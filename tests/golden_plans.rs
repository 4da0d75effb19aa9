//! Golden plans: every curriculum of every file in `curricula/` and in
//! `tests/golden/cases/` compiles to exactly the bytes pinned under `tests/golden/plans/`.
//!
//! A mismatch, a missing golden or a golden for a curriculum that no longer exists fails the
//! test with a readable diff. Regenerate only on purpose:
//!
//! ```text
//! KCAC_BLESS=1 cargo test --test golden_plans
//! git diff tests/golden/plans
//! ```

mod golden_support;
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// (directory of .kcac sources, directory of their goldens)
const SUITES: [(&str, &str); 2] = [
    ("curricula", "tests/golden/plans"),
    ("tests/golden/cases", "tests/golden/plans/cases"),
];

fn kcac_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "kcac"))
        .collect();
    v.sort();
    v
}

fn json_files(dir: &Path) -> BTreeSet<String> {
    match std::fs::read_dir(dir) {
        Err(_) => BTreeSet::new(),
        Ok(rd) => rd
            .map(|e| e.expect("a directory entry").path())
            .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "json"))
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect(),
    }
}

/// A unified diff of two texts (lines), three lines of context.
fn diff(old: &str, new: &str) -> String {
    let a: Vec<&str> = old.lines().collect();
    let b: Vec<&str> = new.lines().collect();
    // LCS table; plans are a few thousand lines at most.
    let (n, m) = (a.len(), b.len());
    let mut lcs = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    // Edit script: (' ' | '-' | '+', old line no, text).
    let mut ops: Vec<(char, usize, usize, &str)> = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < n || j < m {
        if i < n && j < m && a[i] == b[j] {
            ops.push((' ', i, j, a[i]));
            i += 1;
            j += 1;
        } else if i < n && (j == m || lcs[i + 1][j] >= lcs[i][j + 1]) {
            ops.push(('-', i, j, a[i]));
            i += 1;
        } else {
            ops.push(('+', i, j, b[j]));
            j += 1;
        }
    }
    let mut out = String::new();
    let changed: Vec<usize> = ops
        .iter()
        .enumerate()
        .filter(|(_, o)| o.0 != ' ')
        .map(|(k, _)| k)
        .collect();
    let mut k = 0;
    while k < changed.len() {
        let start = changed[k].saturating_sub(3);
        let mut end = changed[k];
        while k < changed.len() && changed[k] <= end + 6 {
            end = changed[k];
            k += 1;
        }
        let end = (end + 3).min(ops.len() - 1);
        let _ = writeln!(
            out,
            "@@ golden line {} / new line {} @@",
            ops[start].1 + 1,
            ops[start].2 + 1
        );
        for op in &ops[start..=end] {
            let _ = writeln!(out, "{}{}", op.0, op.3);
        }
    }
    out
}

#[test]
fn golden_plans() {
    golden_support::assert_in_crate_root();
    let bless = golden_support::bless();
    let mut failures = Vec::new();
    let mut checked = 0;
    for (src_dir, golden_dir) in SUITES {
        let golden_dir = Path::new(golden_dir);
        let mut expected = BTreeSet::new();
        for file in kcac_files(Path::new(src_dir)) {
            // Relative to the crate root, as a user would type it: the plan records it.
            let shown = file.to_string_lossy().replace('\\', "/");
            let loaded = match kcac::plan::load_compilation(Path::new(&shown)) {
                Ok(l) => l,
                Err(f) => {
                    failures.push(format!("{shown} does not compile:\n{f}"));
                    continue;
                }
            };
            let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
            // A curriculum is pinned under the file that declares it, not under every importer.
            for cur in loaded.compilation.own_curriculum_names() {
                let name = format!("{stem}__{cur}.json");
                expected.insert(name.clone());
                let text = match loaded.plan(Some(&cur)) {
                    Ok(p) => kcac::plan::plan_to_json(&p),
                    Err(f) => {
                        failures.push(format!(
                            "{shown}: curriculum `{cur}` does not compile:\n{f}"
                        ));
                        continue;
                    }
                };
                // A golden must also load back as the same plan.
                match kcac::plan::parse_plan(&text, Path::new(&name)) {
                    Ok(back) => assert_eq!(
                        kcac::plan::plan_to_json(&back),
                        text,
                        "{name} does not round-trip"
                    ),
                    Err(e) => {
                        failures.push(format!("{name}: the compiled plan does not load back: {e}"))
                    }
                }
                checked += 1;
                let path = golden_dir.join(&name);
                let golden = std::fs::read_to_string(&path).ok();
                if golden.as_deref() == Some(text.as_str()) {
                    continue;
                }
                if bless {
                    std::fs::create_dir_all(golden_dir).expect("create the golden directory");
                    std::fs::write(&path, &text).expect("write a golden");
                    eprintln!("blessed {}", path.display());
                    continue;
                }
                match golden {
                    None => failures.push(format!(
                        "{} is missing (curriculum `{cur}` of {shown}); create it with KCAC_BLESS=1 cargo test --test golden_plans",
                        path.display()
                    )),
                    Some(g) => failures.push(format!(
                        "{} differs from the plan of `{cur}` in {shown}:\n{}",
                        path.display(),
                        diff(&g, &text)
                    )),
                }
            }
        }
        for stale in json_files(golden_dir).difference(&expected) {
            let path = golden_dir.join(stale);
            if bless {
                std::fs::remove_file(&path).expect("remove a stale golden");
                eprintln!("removed {}", path.display());
            } else {
                failures.push(format!(
                    "{} pins no curriculum that exists any more",
                    path.display()
                ));
            }
        }
    }
    assert!(checked > 0 || bless, "no curricula found to check");
    if !failures.is_empty() {
        panic!(
            "{} golden plan problem(s) (review, then KCAC_BLESS=1 cargo test --test golden_plans):\n\n{}",
            failures.len(),
            failures.join("\n\n")
        );
    }
}

#[test]
fn the_diff_is_readable() {
    let d = diff("a\nb\nc\nd\n", "a\nB\nc\nd\ne\n");
    assert_eq!(
        d,
        "@@ golden line 1 / new line 1 @@\n a\n-b\n+B\n c\n d\n+e\n"
    );
}
