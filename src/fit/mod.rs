//! `kcacc rules fit`: the rules M learned from sweeps' results instead of written by hand.
//!
//! A sweep that varies a pre-training length (`stage T for [..] episodes`) or the next
//! stage's params set (`stage U with [..]`) holds, per grid point, one transfer T → U at the
//! similarity sim(T, U), the values an arm would set for it (T's length, U's params), and
//! each seed's results on the target (last) stage. [`read`] turns the sweeps into those
//! observations; [`choose`] groups them into similarity bands and ranks, per band, the
//! observed values by the objective over seeds, the best against the runner-up with a
//! bootstrap interval (`report::stats`, `report::compare`); [`emit`] prints the `rules`
//! block (each arm with its evidence as a `///` comment), checks it with the checker and
//! writes it. `kcacc explain` shows an arm's comment as the provenance of what it derives.
//! [`against`] reads the grid through a written rules block (`--against`): where its
//! choices rank.
//!
//! Above `report` and `sweep` in the layering: it reads their outputs, nothing reads it.

pub mod against;
pub mod choose;
pub mod emit;
pub mod read;

use serde::Serialize;
use std::path::PathBuf;

pub use crate::check::model::BOUND_TOLERANCE;

/// What "best" means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Total episodes, pre-training included, until the fraction of the last `window`
    /// target-stage episodes solved reaches the threshold; fewer is better. A seed that
    /// never reached it is censored: it counts the episodes it ran (a lower bound) and
    /// ranks below seeds that reached it.
    TotalToThreshold,
    /// The target stage's summed per-episode success over the seed's total episodes
    /// (pre-training counted as zero success); higher is better.
    Auc,
    /// The mean success of the last `window` target-stage episodes within the first
    /// `budget` episodes of the whole run (0 when the target stage had not begun); higher
    /// is better.
    Final,
}

impl Objective {
    pub fn as_str(self) -> &'static str {
        match self {
            Objective::TotalToThreshold => "total_to_threshold",
            Objective::Auc => "auc",
            Objective::Final => "final",
        }
    }
}

#[derive(Debug, Clone)]
pub struct FitOptions {
    pub objective: Objective,
    /// The fraction of the last `window` target-stage episodes solved (success above the
    /// target task's `solved_above`) that counts as reaching the threshold.
    pub threshold: f64,
    /// Episodes of the moving window; default: the target stage's success window, else 10.
    pub window: Option<u32>,
    /// `final`'s budget of total episodes; default: the shortest finished seed's total.
    pub budget: Option<u32>,
    /// Band edges inside (0, 1), increasing; default: midpoints between the observed
    /// similarities.
    pub edges: Option<Vec<String>>,
    /// The rules block's name.
    pub name: String,
    /// A `rules` block of the sweeps' source files to read the grid through (`--against`).
    pub against: Option<String>,
}

impl Default for FitOptions {
    fn default() -> FitOptions {
        FitOptions {
            objective: Objective::TotalToThreshold,
            threshold: DEFAULT_THRESHOLD,
            window: None,
            budget: None,
            edges: None,
            name: "fitted".into(),
            against: None,
        }
    }
}

/// The and the paper's "until success reaches 0.9".
pub const DEFAULT_THRESHOLD: f64 = 0.9;

/// A band edge: its value and the text the rules print.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Edge {
    pub value: f64,
    pub text: String,
}

/// A mean over seeds with its 95 % bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub mean: f64,
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
}

/// One transfer that a band's runs trained.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transfer {
    pub sweep: String,
    pub from: String,
    pub to: String,
    pub similarity: f64,
}

/// One observed value of a band: a length and a params set, with its seeds' objective.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    pub after_episodes: u32,
    /// The params set; `default` is the built-in default.
    pub next: String,
    /// `sweep: point` of every grid point behind it.
    pub points: Vec<String>,
    /// Per sample: its seed and objective value.
    pub seeds: Vec<u64>,
    pub values: Vec<f64>,
    /// Samples that reached the threshold (`total_to_threshold`; all samples otherwise).
    pub reached: usize,
    pub objective: Option<Estimate>,
}

/// The best value against the runner-up.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The difference's interval excludes 0 in the best's favour.
    pub distinguishable: bool,
    /// The difference is relative (best / runner-up − 1, for totals) rather than absolute.
    pub relative: bool,
    pub difference: Option<Estimate>,
    /// Why it cannot be distinguishable whatever the interval says, when so.
    pub note: Option<String>,
}

/// A band fitted from its own runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BandFit {
    pub transfers: Vec<Transfer>,
    /// Grid points behind the band.
    pub runs: usize,
    /// Seeds behind the band, over all its values.
    pub seeds: usize,
    /// Ranked, best first.
    pub candidates: Vec<Candidate>,
    /// The best against the runner-up (none with one value).
    pub comparison: Option<Comparison>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Evidence {
    Fitted(BandFit),
    /// No runs in this band: it takes the arm of band `band` (0-based), the nearest.
    Borrowed {
        band: usize,
    },
}

/// One arm: [lo, hi) (the last band [lo, 1]) → after N episodes, next P.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Band {
    pub lo: Edge,
    pub hi: Edge,
    pub after_episodes: u32,
    pub next: String,
    pub evidence: Evidence,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRef {
    pub dir: PathBuf,
    pub sweep: String,
    /// The sweep's root `.kcac`, as it recorded it.
    pub source: String,
}

/// A fit: the rules and everything behind them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fit {
    pub name: String,
    pub metric: String,
    pub target: String,
    pub objective: Objective,
    pub threshold: f64,
    pub window: u32,
    /// `final`'s budget of total episodes.
    pub budget: Option<u32>,
    pub sweeps: Vec<SweepRef>,
    pub bands: Vec<Band>,
    /// `--against`: where the named rules' choices rank on the grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub against: Option<against::Against>,
    pub warnings: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Bad options or paths (exit status 2).
    #[error("{0}")]
    Usage(String),
    #[error("{} is not a sweep directory: {what}", dir.display())]
    NotASweep { dir: PathBuf, what: String },
    /// The sweeps' content does not allow a fit (exit status 1).
    #[error("{what}")]
    Input { what: String },
    /// The emitted rules did not check clean (a bug; exit status 1).
    #[error("the fitted rules do not check clean:\n{0}")]
    Check(String),
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
}

impl FitError {
    /// Usage and I/O problems (exit 2), as opposed to input that allows no fit (exit 1).
    pub fn is_usage_or_io(&self) -> bool {
        match self {
            FitError::Usage(_) | FitError::NotASweep { .. } | FitError::Io { .. } => true,
            FitError::Input { .. } | FitError::Check(_) => false,
        }
    }
}

/// Fit the rules from sweep directories.
pub fn fit(dirs: &[PathBuf], opts: &FitOptions) -> Result<Fit, FitError> {
    if !(0.0..=1.0).contains(&opts.threshold) {
        return Err(FitError::Usage(format!(
            "the threshold {} is not a fraction of episodes solved (0 to 1)",
            opts.threshold
        )));
    }
    if opts.budget == Some(0) {
        return Err(FitError::Usage(
            "--budget must be at least 1 episode".into(),
        ));
    }
    if !emit::is_ident(&opts.name) {
        return Err(FitError::Usage(format!(
            "--name `{}` is not a name (letters, digits and `_`, not starting with a digit)",
            opts.name
        )));
    }
    let edges = match &opts.edges {
        Some(e) => Some(choose::parse_edges(e)?),
        None => None,
    };
    let r = read::read_all(dirs, opts)?;
    let edges = edges
        .unwrap_or_else(|| choose::midpoint_edges(&choose::distinct_similarities(&r.observations)));
    let bands = choose::bands(opts.objective, &r.observations, &edges)?;
    let mut warnings = r.warnings;
    for (k, b) in bands.iter().enumerate() {
        if let Evidence::Fitted(f) = &b.evidence {
            if opts.objective == Objective::TotalToThreshold
                && f.candidates.iter().all(|c| c.reached == 0)
            {
                warnings.push(format!(
                    "band {} ({}): no seed reached the threshold, so its values are ranked by \
                     the episodes they ran (lower bounds)",
                    k + 1,
                    emit::condition(&bands, k)
                ));
            }
            if f.candidates.len() == 1 {
                warnings.push(format!(
                    "band {} ({}): one value observed, so there was nothing to choose between",
                    k + 1,
                    emit::condition(&bands, k)
                ));
            } else if f.candidates.iter().all(|c| c.values.len() < 2) {
                warnings.push(format!(
                    "band {} ({}): one seed per value, so no two values can be told apart",
                    k + 1,
                    emit::condition(&bands, k)
                ));
            }
        }
    }
    let mut seen = std::collections::HashSet::new();
    warnings.retain(|w| seen.insert(w.clone()));
    let mut fit = Fit {
        name: opts.name.clone(),
        metric: r.metric,
        target: r.target,
        objective: opts.objective,
        threshold: opts.threshold,
        window: r.window,
        budget: r.budget,
        sweeps: r
            .sweeps
            .iter()
            .map(|s| SweepRef {
                dir: s.dir.clone(),
                sweep: s.sweep.clone(),
                source: s.source.clone(),
            })
            .collect(),
        bands,
        against: None,
        warnings,
    };
    if let Some(name) = &opts.against {
        fit.against = Some(against::against(&fit, name)?);
    }
    Ok(fit)
}

/// What `kcacc rules fit` prints or writes.
#[derive(Debug, Clone)]
pub struct Fitted {
    pub fit: Fit,
    /// The `rules` block with its evidence comments (no imports).
    pub rules: String,
    /// The text written to `out` (with imports), or printed.
    pub text: String,
    /// Where it was written.
    pub written: Option<PathBuf>,
}

/// The output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Kcac,
    Json,
}

/// Fit, check the emitted rules against the sweeps' source files, and write them to `out`
/// (atomically) when given: the front door of `kcacc rules fit`.
pub fn fit_rules(
    dirs: &[PathBuf],
    opts: &FitOptions,
    format: Format,
    out: Option<&std::path::Path>,
) -> Result<Fitted, FitError> {
    let fit = fit(dirs, opts)?;
    if let Some(path) = out {
        emit::refuse_source(&fit, path)?;
    }
    let rules = emit::rules_kcac(&fit);
    emit::check_rules(&fit, &rules)?;
    let text = match format {
        Format::Kcac => match out {
            Some(path) => emit::with_imports(&fit, &rules, path)?,
            None => rules.clone(),
        },
        Format::Json => emit::json(&fit),
    };
    if let Some(path) = out {
        emit::write_atomic(path, &text)?;
    }
    Ok(Fitted {
        fit,
        rules,
        text,
        written: out.map(|p| p.to_path_buf()),
    })
}
