//! `--against RULES`: where a written `rules` block (the paper's M, typed in) lands on the
//! grid the fit read. For every fitted transfer: the arm those rules fire at its similarity,
//! the observed value that arm sets, its rank among the band's values, and the fit's choice
//! against it with the same interval as the runner-up's, so that "do the fitted rules point
//! the way M does?" is answered from the runs and not by eye.

use super::{choose, emit, Comparison, Evidence, Fit, FitError};
use crate::check::{check_files, lexical_path, model::Rules};
use serde::Serialize;
use std::path::PathBuf;

/// The named rules, read against the fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Against {
    pub rules: String,
    /// Where the block is written, `file:line`.
    pub at: String,
    pub transfers: Vec<AgainstTransfer>,
}

/// One fitted transfer as the named rules time it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgainstTransfer {
    /// The fit's band (0-based).
    pub band: usize,
    pub sweep: String,
    pub from: String,
    pub to: String,
    pub similarity: f64,
    /// The arm that fires at `similarity`, as written.
    pub arm: String,
    /// What the arm sets; `None` leaves that setting free (any observed value matches).
    pub after_episodes: Option<u32>,
    pub next: Option<String>,
    /// The band's observed values, and how many of them the arm's settings match.
    pub values: usize,
    pub matching: usize,
    /// 1-based rank of the best matching value; `None` when no observed value matches.
    pub rank: Option<usize>,
    /// The fit's choice against the rules' value; `None` when they are the same value or
    /// the rules' value was not run.
    pub comparison: Option<Comparison>,
}

/// Find `name` among the rules of the sweeps' source files and read every fitted transfer
/// through it.
pub fn against(fit: &Fit, name: &str) -> Result<Against, FitError> {
    let (rules, at) = find(fit, name)?;
    if rules.metric.name() != fit.metric {
        return Err(FitError::Input {
            what: format!(
                "--against {name}: its arms are written against {} similarity and the \
                 sweeps' similarities are {}, so its bands do not apply to them",
                rules.metric, fit.metric
            ),
        });
    }
    let mut transfers = Vec::new();
    for (k, band) in fit.bands.iter().enumerate() {
        let Evidence::Fitted(f) = &band.evidence else {
            continue;
        };
        for t in &f.transfers {
            // Checked rules cover [0, 1], so an arm always fires.
            let Some(arm) = rules.arm_for(t.similarity).map(|i| &rules.arms[i]) else {
                continue;
            };
            let matches = |c: &&super::Candidate| {
                arm.after_episodes.is_none_or(|a| a == c.after_episodes)
                    && arm.next.as_ref().is_none_or(|n| *n == c.next)
            };
            let matching = f.candidates.iter().filter(matches).count();
            let rank = f.candidates.iter().position(|c| matches(&c));
            let comparison = rank
                .filter(|&i| i > 0)
                .map(|i| choose::compare(fit.objective, &f.candidates[0], &f.candidates[i]));
            transfers.push(AgainstTransfer {
                band: k,
                sweep: t.sweep.clone(),
                from: t.from.clone(),
                to: t.to.clone(),
                similarity: t.similarity,
                arm: arm.text.clone(),
                after_episodes: arm.after_episodes,
                next: arm.next.clone(),
                values: f.candidates.len(),
                matching,
                rank: rank.map(|i| i + 1),
                comparison,
            });
        }
    }
    Ok(Against {
        rules: name.to_string(),
        at,
        transfers,
    })
}

/// The rules block `name` in the sweeps' source files (imports included), with where it is.
fn find(fit: &Fit, name: &str) -> Result<(Rules, String), FitError> {
    // Checked as the sweeps recorded them (after `sources` has said which are missing), so
    // that the files are named as the user gave them, like a plan's provenance.
    emit::sources(fit)?;
    let mut recorded: Vec<PathBuf> = Vec::new();
    for s in &fit.sweeps {
        let p = PathBuf::from(&s.source);
        if !recorded.contains(&p) {
            recorded.push(p);
        }
    }
    let out = check_files(&recorded);
    let errors = emit::error_lines(&out);
    if !errors.is_empty() {
        return Err(FitError::Input {
            what: format!(
                "--against {name}: the sweeps' source files do not check clean, so their \
                 rules cannot be read:\n{}",
                errors.join("\n")
            ),
        });
    }
    let mut names: Vec<String> = Vec::new();
    for program in out.files.iter().filter_map(|f| f.program.as_ref()) {
        if let Some(r) = program.rules.iter().find(|r| r.name == name) {
            let file = &program.files[r.loc.file];
            let file_name = lexical_path(&file.path)
                .to_string_lossy()
                .replace('\\', "/");
            return Ok((r.clone(), format!("{file_name}:{}", r.loc.line)));
        }
        names.extend(program.rules.iter().map(|r| r.name.clone()));
    }
    names.sort();
    names.dedup();
    Err(FitError::Usage(format!(
        "--against {name}: no `rules {name}` in the sweeps' source files or their imports ({})",
        if names.is_empty() {
            "they declare no rules".to_string()
        } else {
            format!("their rules: {}", names.join(", "))
        }
    )))
}
