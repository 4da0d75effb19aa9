//! The fitted rules as text: a `rules` block whose arms carry their evidence as `///`
//! comments, checked by the checker against the sweeps' source files before anything is
//! written; or the same as JSON.

use super::against::{Against, AgainstTransfer};
use super::{Band, BandFit, Candidate, Comparison, Estimate, Evidence, Fit, FitError, Objective};
use crate::check::{check_files, CheckOutput};
use crate::text::signed;
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

/// A name the grammar accepts for a rules block.
pub fn is_ident(s: &str) -> bool {
    const RESERVED: [&str; 5] = ["and", "or", "not", "when", "else"];
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !RESERVED.contains(&s)
}

/// Band `k`'s condition as an arm writes it.
pub fn condition(bands: &[Band], k: usize) -> String {
    let b = &bands[k];
    match (k, bands.len()) {
        (_, 1) => "similarity in [0, 1]".to_string(),
        (0, _) => format!("similarity < {}", b.hi.text),
        (k, n) if k + 1 == n => format!("similarity >= {}", b.lo.text),
        _ => format!("similarity in {}..{}", b.lo.text, b.hi.text),
    }
}

/// `after N episodes, next P` (no `next` for the built-in default).
fn action(after: u32, next: &str) -> String {
    if next == "default" {
        format!("after {after} episodes")
    } else {
        format!("after {after} episodes, next {next}")
    }
}

fn objective_text(fit: &Fit) -> String {
    let t = &fit.target;
    match fit.objective {
        Objective::TotalToThreshold => format!(
            "total_to_threshold (total episodes, pre-training included, until {} of the \
             last {} `{t}` episodes are solved; fewer is better; a seed that never got \
             there is censored: it counts the episodes it ran and ranks below those that did)",
            fit.threshold, fit.window
        ),
        Objective::Auc => format!(
            "auc (`{t}`'s summed episode success over all episodes of the run, \
             pre-training included; higher is better)"
        ),
        Objective::Final => format!(
            "final (mean success of the last {} `{t}` episodes within the first {} \
             episodes of the run; higher is better)",
            fit.window,
            fit.budget.unwrap_or(0)
        ),
    }
}

/// Words of at most `width` columns per line, each line prefixed.
fn wrap(text: &str, prefix: &str, width: usize) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && prefix.len() + line.chars().count() + 1 + word.len() > width {
            let _ = writeln!(out, "{prefix}{line}");
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        let _ = writeln!(out, "{prefix}{line}");
    }
    out
}

fn seeds_word(n: usize) -> String {
    if n == 1 {
        "1 seed".into()
    } else {
        format!("{n} seeds")
    }
}

/// A value's objective: `0.231 [0.190, 0.270] over 2 seeds`, or for totals
/// `1200 [1100, 1300] episodes, 2 of 2 seeds reached`.
fn value_text(objective: Objective, c: &Candidate) -> String {
    let Some(e) = &c.objective else {
        return "no result".into();
    };
    match objective {
        Objective::TotalToThreshold => {
            let censored = c.reached < c.values.len();
            format!(
                "{}{:.0} [{:.0}, {:.0}] episodes, {} of {} reached{}",
                if censored { "≥ " } else { "" },
                e.mean,
                e.lo,
                e.hi,
                c.reached,
                seeds_word(c.values.len()),
                if censored { " (censored)" } else { "" }
            )
        }
        Objective::Auc | Objective::Final => format!(
            "{:.3} [{:.3}, {:.3}] over {}",
            e.mean,
            e.lo,
            e.hi,
            seeds_word(c.values.len())
        ),
    }
}

fn comparison_text(c: &Comparison, best: &Candidate, runner: &Candidate) -> String {
    let n = best.values.len().min(runner.values.len());
    let verdict = if c.distinguishable { "yes" } else { "no" };
    let diff = match &c.difference {
        None => "no interval".to_string(),
        Some(Estimate { mean, lo, hi, .. }) if c.relative => format!(
            "total {} %, 95 % CI [{} %, {} %]",
            signed(mean * 100.0, 0),
            signed(lo * 100.0, 0),
            signed(hi * 100.0, 0)
        ),
        Some(Estimate { mean, lo, hi, .. }) => format!(
            "difference {}, 95 % CI [{}, {}]",
            signed(*mean, 3),
            signed(*lo, 3),
            signed(*hi, 3)
        ),
    };
    let note = c
        .note
        .as_deref()
        .map_or(String::new(), |n| format!("; {n}"));
    format!(
        "distinguishable at {}: {verdict} ({diff}{note})",
        seeds_word(n)
    )
}

/// Where `--against`'s rules land on band `f`'s values for transfer `t`.
fn against_text(fit: &Fit, f: &BandFit, a: &Against, t: &AgainstTransfer) -> String {
    let head = format!(
        "against `{}` ({}): sim {:.3} ({} → {}) fires `{}`",
        a.rules, a.at, t.similarity, t.from, t.to, t.arm
    );
    let free = if t.matching > 1 {
        format!(
            " (the best of the {} observed values it allows)",
            t.matching
        )
    } else {
        String::new()
    };
    match t.rank {
        None => format!(
            "{head}: no observed value matches it (the band has {}), so the grid says nothing \
             of it",
            t.values
        ),
        Some(1) => format!("{head}: that is the chosen value{free}"),
        Some(r) => {
            let theirs = &f.candidates[r - 1];
            let vs = t.comparison.as_ref().map_or(String::new(), |c| {
                format!(
                    "; the chosen value against it: {}",
                    comparison_text(c, &f.candidates[0], theirs)
                )
            });
            format!(
                "{head}: {}{free}, ranked {r} of {}: {}{vs}",
                action(theirs.after_episodes, &theirs.next),
                t.values,
                value_text(fit.objective, theirs)
            )
        }
    }
}

/// The `///` evidence of band `k`.
fn evidence(fit: &Fit, k: usize) -> String {
    let band = &fit.bands[k];
    let mut text = String::new();
    match &band.evidence {
        Evidence::Fitted(f) => {
            let transfers: Vec<String> = f
                .transfers
                .iter()
                .map(|t| {
                    format!(
                        "sim {:.3} ({} → {}, sweep {})",
                        t.similarity, t.from, t.to, t.sweep
                    )
                })
                .collect();
            let grid = if f.runs == 1 {
                "1 grid point".to_string()
            } else {
                format!("{} grid points", f.runs)
            };
            text += &wrap(
                &format!(
                    "evidence: {}; {grid}, {} in all",
                    transfers.join(", "),
                    seeds_word(f.seeds)
                ),
                "  /// ",
                100,
            );
            let best = &f.candidates[0];
            text += &wrap(
                &format!(
                    "chosen: {}: {}",
                    action(best.after_episodes, &best.next),
                    value_text(fit.objective, best)
                ),
                "  /// ",
                100,
            );
            match (f.candidates.get(1), &f.comparison) {
                (Some(r), Some(c)) => {
                    text += &wrap(
                        &format!(
                            "runner-up: {}: {}",
                            action(r.after_episodes, &r.next),
                            value_text(fit.objective, r)
                        ),
                        "  /// ",
                        100,
                    );
                    if f.candidates.len() > 2 {
                        text += &wrap(
                            &format!("({} other values ranked lower)", f.candidates.len() - 2),
                            "  /// ",
                            100,
                        );
                    }
                    text += &wrap(&comparison_text(c, best, r), "  /// ", 100);
                }
                _ => {
                    text +=
                        "  /// runner-up: none (one value observed: nothing was chosen between)\n";
                }
            }
            if fit.objective == Objective::TotalToThreshold
                && f.candidates.iter().all(|c| c.reached == 0)
            {
                text += &wrap(
                    "(no seed of any value reached the threshold: the ranking rests on the \
                     episodes run, lower bounds only; a lower --threshold or another objective \
                     says more)",
                    "  /// ",
                    100,
                );
            }
            if best.next == "default" {
                text += "  /// (the built-in default params: the arm has no `next`)\n";
            }
            if let Some(a) = &fit.against {
                for t in a.transfers.iter().filter(|t| t.band == k) {
                    text += &wrap(&against_text(fit, f, a, t), "  /// ", 100);
                }
            }
        }
        Evidence::Borrowed { band: from } => {
            text += &wrap(
                &format!(
                    "no runs in this band: it takes the arm of the nearest band with runs \
                     (band {}, `{}`), whose evidence is there",
                    from + 1,
                    condition(&fit.bands, *from)
                ),
                "  /// ",
                100,
            );
        }
    }
    text
}

/// The `rules` block with its evidence, without imports.
pub fn rules_kcac(fit: &Fit) -> String {
    let mut s = String::new();
    let sweeps: Vec<String> = fit
        .sweeps
        .iter()
        .map(|x| format!("`{}`", x.sweep))
        .collect();
    s += &wrap(
        &format!(
            "Fitted by `kcacc rules fit` from sweep{} {} (target `{}`), objective {}. Each \
             arm's comment gives its evidence (docs/plan.md, \"Fitting M from sweeps\").",
            if sweeps.len() == 1 { "" } else { "s" },
            sweeps.join(", "),
            fit.target,
            objective_text(fit)
        ),
        "/// ",
        96,
    );
    let _ = writeln!(s, "rules {} {{", fit.name);
    let _ = writeln!(s, "  metric {}", fit.metric);
    for (k, b) in fit.bands.iter().enumerate() {
        s += &evidence(fit, k);
        let _ = writeln!(
            s,
            "  {} => {}",
            condition(&fit.bands, k),
            action(b.after_episodes, &b.next)
        );
    }
    s.push_str("}\n");
    // In `kcacc fmt`'s canonical layout, so the emitted file passes `fmt --check`; the text
    // is ours and always parses, so the formatter cannot refuse it.
    crate::fmt::format_text(std::path::Path::new("fitted.kcac"), &s).unwrap_or(s)
}

/// The fit as JSON (the `Fit` structure, pretty-printed).
pub fn json(fit: &Fit) -> String {
    let mut j = serde_json::to_string_pretty(fit).expect("a fit always serialises");
    j.push('\n');
    j
}

/// The sweeps' root files (as recorded), each once, as found from here.
pub(super) fn sources(fit: &Fit) -> Result<Vec<PathBuf>, FitError> {
    let mut out: Vec<PathBuf> = Vec::new();
    for s in &fit.sweeps {
        let p = PathBuf::from(&s.source);
        if !p.is_file() {
            return Err(FitError::Input {
                what: format!(
                    "{}: the sweep's source file `{}` (recorded in its sweep.json) is not \
                     found from here; run `kcacc rules fit` from the directory the sweep was \
                     run in, so that the fitted rules can be checked against its params sets",
                    s.dir.display(),
                    s.source
                ),
            });
        }
        let abs = std::fs::canonicalize(&p).unwrap_or(p);
        if !out.contains(&abs) {
            out.push(abs);
        }
    }
    Ok(out)
}

/// `--out` must not replace a sweep's source file (the fitted file imports it).
pub fn refuse_source(fit: &Fit, out: &Path) -> Result<(), FitError> {
    let Ok(out) = std::fs::canonicalize(out) else {
        return Ok(()); // a new file is no source file
    };
    if sources(fit)?.contains(&out) {
        return Err(FitError::Usage(format!(
            "--out {}: that is the sweeps' source file, which the fitted rules import; write \
             them to a file of their own (or print them and append them by hand)",
            out.display()
        )));
    }
    Ok(())
}

/// Check the rules block against the sweeps' source files (their params sets): a temporary
/// file that imports them and holds the block, checked like `kcacc check`.
pub fn check_rules(fit: &Fit, rules: &str) -> Result<(), FitError> {
    let mut text = String::new();
    for src in sources(fit)? {
        let _ = writeln!(
            text,
            "import \"{}\"",
            src.to_string_lossy().replace('\\', "\\\\")
        );
    }
    text.push('\n');
    text.push_str(rules);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let tmp = std::env::temp_dir().join(format!(
        "kcacc-rules-fit-{}-{nanos}.kcac",
        std::process::id()
    ));
    std::fs::write(&tmp, &text).map_err(|e| FitError::Io {
        path: tmp.clone(),
        message: e.to_string(),
    })?;
    let out = check_files(std::slice::from_ref(&tmp));
    let _ = std::fs::remove_file(&tmp);
    let errors = error_lines(&out);
    if errors.is_empty() {
        Ok(())
    } else {
        Err(FitError::Check(errors.join("\n")))
    }
}

/// A check's errors, one indented `file:line:col: code: message` line each.
pub(super) fn error_lines(out: &CheckOutput) -> Vec<String> {
    out.diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| {
            let at = match (&d.file, &d.primary) {
                (Some(f), Some(l)) => {
                    let (line, col) = f.line_col(l.span.start);
                    format!("{}:{line}:{col}: ", f.name())
                }
                _ => String::new(),
            };
            format!("  {at}{}: {}", d.code, d.message)
        })
        .collect()
}

fn relative(path: &Path, base: &Path) -> PathBuf {
    let p: Vec<Component> = path.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c);
    }
    out
}

/// The file written to `out`: an `import` of each sweep's root file (relative to `out`'s
/// directory), then the rules, so that it checks on its own.
pub fn with_imports(fit: &Fit, rules: &str, out: &Path) -> Result<String, FitError> {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .map_or_else(|| abs(Path::new(".")), abs);
    let mut text = String::new();
    for src in sources(fit)? {
        let rel = relative(&src, &dir);
        let _ = writeln!(
            text,
            "import \"{}\"",
            rel.to_string_lossy().replace('\\', "/")
        );
    }
    text.push('\n');
    text.push_str(rules);
    Ok(text)
}

/// Write `text` to `path` through a temporary file in the same directory and a rename, so
/// that nothing half-written is left behind.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), FitError> {
    let io = |p: &Path, e: std::io::Error| FitError::Io {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    let name = path
        .file_name()
        .ok_or_else(|| FitError::Usage(format!("--out {}: not a file name", path.display())))?;
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    std::fs::write(&tmp, text).map_err(|e| io(path, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::Edge;

    fn band(lo: &str, hi: &str) -> Band {
        let edge = |t: &str| Edge {
            value: t.parse().unwrap(),
            text: t.into(),
        };
        Band {
            lo: edge(lo),
            hi: edge(hi),
            after_episodes: 10,
            next: "p".into(),
            evidence: Evidence::Borrowed { band: 0 },
        }
    }

    #[test]
    fn conditions_cover_the_unit_interval_once() {
        assert_eq!(condition(&[band("0", "1")], 0), "similarity in [0, 1]");
        let three = [band("0", "0.4"), band("0.4", "0.7"), band("0.7", "1")];
        let conds: Vec<String> = (0..3).map(|k| condition(&three, k)).collect();
        assert_eq!(
            conds,
            [
                "similarity < 0.4",
                "similarity in 0.4..0.7",
                "similarity >= 0.7"
            ]
        );
    }

    #[test]
    fn names_and_actions() {
        assert!(is_ident("fitted") && is_ident("_x9"));
        assert!(!is_ident("9x") && !is_ident("a-b") && !is_ident("") && !is_ident("when"));
        assert_eq!(action(60, "lr_1e4"), "after 60 episodes, next lr_1e4");
        assert_eq!(action(60, "default"), "after 60 episodes");
        assert_eq!(wrap("a b c", "/// ", 7), "/// a b\n/// c\n");
    }
}
