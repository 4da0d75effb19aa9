//! Comparing arms (one run directory = one curriculum over several seeds): per arm, final
//! success, the normalised area under the target stage's success curve and the total
//! episodes to the threshold, each with a bootstrap interval over seeds; per arm against a
//! baseline, one claim line with the intervals of the differences and a verdict.

use super::learnability::Learnability;
use super::stats::{self, Interval, Verdict};
use super::summary::{CurriculumSummary, MeanStd};
use super::ReportError;
use crate::text::signed;
use std::path::{Path, PathBuf};

/// One arm's statistics over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmStats {
    pub label: String,
    pub seeds: usize,
    pub final_success: Option<Interval>,
    pub auc: Option<Interval>,
    /// Seeds that reached the threshold.
    pub reached: usize,
    /// Total episodes to the threshold over the seeds that reached it.
    pub total_reached: Option<MeanStd>,
    /// Total episodes to the threshold over all seeds, a seed that never reached it counted
    /// as the episodes it ran: a lower bound when `censored`.
    pub total: Option<Interval>,
    pub censored: bool,
}

/// Each seed's final success (seeds with target-stage episodes).
fn finals(s: &CurriculumSummary) -> Vec<f64> {
    finite(s.seeds.iter().filter_map(|x| x.final_success))
}

fn aucs(s: &CurriculumSummary) -> Vec<f64> {
    finite(s.seeds.iter().filter_map(|x| x.auc))
}

/// Each seed's total episodes to the threshold, censored seeds at the episodes they ran.
fn totals(s: &CurriculumSummary) -> Vec<f64> {
    s.seeds
        .iter()
        .map(|x| f64::from(x.total_to_threshold.unwrap_or(x.total_episodes)))
        .collect()
}

fn finite(xs: impl Iterator<Item = f64>) -> Vec<f64> {
    xs.filter(|x| x.is_finite()).collect()
}

pub fn arm_stats(s: &CurriculumSummary) -> ArmStats {
    let reached = s.reached();
    ArmStats {
        label: s.label.clone(),
        seeds: s.seeds.len(),
        final_success: stats::bootstrap_mean(&finals(s)),
        auc: stats::bootstrap_mean(&aucs(s)),
        reached,
        total_reached: MeanStd::of(
            &s.seeds
                .iter()
                .filter_map(|x| x.total_to_threshold.map(f64::from))
                .collect::<Vec<_>>(),
        ),
        total: stats::bootstrap_mean(&totals(s)),
        censored: reached < s.seeds.len(),
    }
}

/// One metric of a claim: the difference (this arm − the baseline) and what it says.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    pub ci: Option<Interval>,
    pub verdict: Verdict,
    /// Why the verdict is inconclusive whatever the interval says.
    pub note: Option<&'static str>,
}

/// An arm against the baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub arm: String,
    pub baseline: String,
    /// Final success, higher is better.
    pub final_success: Difference,
    /// Normalised AUC of the target stage's success, higher is better.
    pub auc: Difference,
    /// Total episodes to the threshold, relative (−0.38 = 38 % fewer), fewer is better.
    pub episodes: Difference,
    pub arm_total: Option<Interval>,
    pub baseline_total: Option<Interval>,
    pub arm_reached: (usize, usize),
    pub baseline_reached: (usize, usize),
}

/// A difference's verdict: inconclusive without data or with fewer than 2 seeds an arm.
pub fn difference(
    ci: Option<Interval>,
    higher_is_better: bool,
    n_a: usize,
    n_b: usize,
) -> Difference {
    let (verdict, note) = match &ci {
        None => (Verdict::Inconclusive, Some("no data")),
        Some(_) if n_a < 2 || n_b < 2 => (Verdict::Inconclusive, Some("fewer than 2 seeds")),
        Some(d) => (Verdict::of(d, higher_is_better), None),
    };
    Difference { ci, verdict, note }
}

/// `arm` against `baseline`. A seed that never reached the threshold counts as the episodes
/// it ran, a lower bound: "fewer" is supported only when every seed of the arm reached it,
/// and contradicted only when every seed of the baseline did.
pub fn claim(arm: &CurriculumSummary, baseline: &CurriculumSummary) -> Claim {
    let (fa, fb) = (finals(arm), finals(baseline));
    let (aa, ab) = (aucs(arm), aucs(baseline));
    let (ta, tb) = (totals(arm), totals(baseline));
    let episodes = episodes_difference(
        &ta,
        &tb,
        arm.reached() < arm.seeds.len(),
        baseline.reached() < baseline.seeds.len(),
    );
    Claim {
        arm: arm.label.clone(),
        baseline: baseline.label.clone(),
        final_success: difference(stats::bootstrap_diff(&fa, &fb), true, fa.len(), fb.len()),
        auc: difference(stats::bootstrap_diff(&aa, &ab), true, aa.len(), ab.len()),
        episodes,
        arm_total: stats::bootstrap_mean(&ta),
        baseline_total: stats::bootstrap_mean(&tb),
        arm_reached: (arm.reached(), arm.seeds.len()),
        baseline_reached: (baseline.reached(), baseline.seeds.len()),
    }
}

/// Total episodes to the threshold of `ta` against `tb` (per seed, a seed that never reached
/// it at the episodes it ran): the relative difference, fewer is better. A censored total
/// is a lower bound, so "fewer" is supported only when no seed of `ta` is censored, and
/// contradicted only when no seed of `tb` is.
pub fn episodes_difference(
    ta: &[f64],
    tb: &[f64],
    arm_censored: bool,
    baseline_censored: bool,
) -> Difference {
    let mut episodes = difference(
        stats::bootstrap_relative_diff(ta, tb),
        false,
        ta.len(),
        tb.len(),
    );
    match episodes.verdict {
        Verdict::Supported if arm_censored => {
            episodes.verdict = Verdict::Inconclusive;
            episodes.note = Some("censored seeds of this arm");
        }
        Verdict::Contradicted if baseline_censored => {
            episodes.verdict = Verdict::Inconclusive;
            episodes.note = Some("censored seeds of the baseline");
        }
        _ => {}
    }
    episodes
}

fn verdict_text(d: &Difference) -> String {
    match d.note {
        Some(note) => format!("{} ({note})", d.verdict.as_str()),
        None => d.verdict.as_str().to_string(),
    }
}

fn absolute(name: &str, d: &Difference) -> String {
    match &d.ci {
        None => format!("{name} — no data"),
        Some(ci) => format!(
            "{name} {} (95 % CI of the difference [{}, {}]) — {}",
            signed(ci.estimate, 2),
            signed(ci.lo, 2),
            signed(ci.hi, 2),
            verdict_text(d)
        ),
    }
}

fn total_text(ci: &Option<Interval>, censored: bool) -> String {
    match ci {
        None => "—".into(),
        Some(ci) => format!("{}{:.0}", if censored { "≥" } else { "" }, ci.estimate),
    }
}

impl Claim {
    /// `claim: <arm> vs <baseline>: final success +0.23 (95 % CI of the difference [+0.05,
    /// +0.41]) — supported; AUC …; total episodes to threshold −38 % …`.
    pub fn line(&self) -> String {
        let pct = |x: f64| format!("{} %", signed(100.0 * x, 0));
        let episodes = match &self.episodes.ci {
            None => "total episodes to threshold — no data".to_string(),
            Some(ci) => format!(
                "total episodes to threshold {} ({} vs {}; 95 % CI [{}, {}]; reached by {} of {} \
                 vs {} of {} seeds) — {}",
                pct(ci.estimate),
                total_text(&self.arm_total, self.arm_reached.0 < self.arm_reached.1),
                total_text(
                    &self.baseline_total,
                    self.baseline_reached.0 < self.baseline_reached.1
                ),
                pct(ci.lo),
                pct(ci.hi),
                self.arm_reached.0,
                self.arm_reached.1,
                self.baseline_reached.0,
                self.baseline_reached.1,
                verdict_text(&self.episodes)
            ),
        };
        format!(
            "claim: {} vs {}: {}; {}; {}",
            self.arm,
            self.baseline,
            absolute("final success", &self.final_success),
            absolute("AUC", &self.auc),
            episodes
        )
    }
}

/// The claims of every arm but the baseline against it.
pub fn claims(summaries: &[CurriculumSummary], baseline: usize) -> Vec<Claim> {
    summaries
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != baseline)
        .map(|(_, s)| claim(s, &summaries[baseline]))
        .collect()
}

/// One field of `comparison.csv`, written as csv's serializer writes the value (`1.0`,
/// `true`, empty for `None`).
#[derive(Debug, serde::Serialize)]
#[serde(untagged)]
enum Cell {
    Text(String),
    Count(u64),
    Number(Option<f64>),
    Flag(bool),
}

/// An interval's estimate, lower and upper end.
fn interval_cells(ci: &Option<Interval>) -> [Cell; 3] {
    [
        Cell::Number(ci.map(|c| c.estimate)),
        Cell::Number(ci.map(|c| c.lo)),
        Cell::Number(ci.map(|c| c.hi)),
    ]
}

/// The columns of `comparison.csv` before the per-budget ones.
const COLUMNS: [&str; 24] = [
    "label",
    "seeds",
    "final_mean",
    "final_lo",
    "final_hi",
    "auc_mean",
    "auc_lo",
    "auc_hi",
    "reached",
    "episodes_reached_mean",
    "episodes_mean",
    "episodes_lo",
    "episodes_hi",
    // The episodes' mean and interval are lower bounds (some seed never reached it).
    "episodes_lower_bound",
    "window",
    "threshold",
    "dir",
    // Learnability (target stage): seeds with a solved evaluation episode, the mean over
    // them and the median with censored seeds as +∞ of its target-stage and total steps.
    "first_solved_reached",
    "first_solved_steps_mean",
    "first_solved_steps_median",
    "first_solved_total_steps_mean",
    "first_solved_total_steps_median",
    "target_wall_s_mean",
    "target_steps_per_s_mean",
];

/// `comparison.csv`: one row per arm; then per budget B (target-stage environment steps)
/// `eval_success_at_B_mean`, `_lo`, `_hi`, `_n`.
pub fn write_csv(
    path: &Path,
    arms: &[(ArmStats, &CurriculumSummary, PathBuf, &Learnability)],
) -> Result<(), ReportError> {
    let io = |source: std::io::Error| ReportError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    let mut header: Vec<String> = COLUMNS.iter().map(|c| c.to_string()).collect();
    // Every run has the report's budgets.
    if let Some((_, _, _, l)) = arms.first() {
        for b in &l.budgets {
            for part in ["mean", "lo", "hi", "n"] {
                header.push(format!("eval_success_at_{b}_{part}"));
            }
        }
    }
    w.write_record(&header).map_err(|e| io(e.into()))?;
    for (a, s, dir, l) in arms {
        let num = Cell::Number;
        let mut row = vec![Cell::Text(a.label.clone()), Cell::Count(a.seeds as u64)];
        row.extend(interval_cells(&a.final_success));
        row.extend(interval_cells(&a.auc));
        row.extend([
            Cell::Count(a.reached as u64),
            num(a.total_reached.map(|m| m.mean)),
        ]);
        row.extend(interval_cells(&a.total));
        row.extend([
            Cell::Flag(a.censored),
            Cell::Count(u64::from(s.window)),
            num(Some(s.threshold)),
            Cell::Text(dir.display().to_string()),
            Cell::Count(l.first_solved.reached as u64),
            num(l.first_solved.mean),
            num(l.first_solved.median),
            num(l.first_solved_total.mean),
            num(l.first_solved_total.median),
            num(l.wall_s.map(|m| m.mean)),
            num(l.steps_per_s.map(|m| m.mean)),
        ]);
        for ci in &l.at_budget {
            row.extend(interval_cells(ci));
            row.push(Cell::Count(ci.map_or(0, |c| c.n as u64)));
        }
        w.serialize(&row).map_err(|e| io(e.into()))?;
    }
    let bytes = w.into_inner().map_err(|e| io(e.into_error()))?;
    crate::atomic::write(path, &bytes).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::summary::SeedSummary;

    fn seed(seed: u64, final_success: f64, to_threshold: Option<u32>) -> SeedSummary {
        ran(seed, final_success, to_threshold, 100)
    }

    /// A seed that ran 10 pre-training and `target` target-stage episodes.
    fn ran(seed: u64, final_success: f64, to_threshold: Option<u32>, target: u32) -> SeedSummary {
        SeedSummary {
            seed,
            pre_episodes: vec![10],
            target_episodes: target,
            to_threshold,
            total_to_threshold: to_threshold.map(|t| 10 + t),
            total_episodes: 10 + target,
            final_success: Some(final_success),
            final_return: None,
            auc: Some(final_success / 2.0),
            final_eval_success: None,
            wall_s: 0.0,
            finished: true,
        }
    }

    fn arm(label: &str, seeds: Vec<SeedSummary>) -> CurriculumSummary {
        CurriculumSummary {
            label: label.into(),
            target: "t".into(),
            window: 10,
            solved_above: 0.9,
            threshold: 0.5,
            seeds,
            pre_episodes: vec![],
            to_threshold: None,
            final_success: None,
            final_return: None,
            final_eval_success: None,
            wall_s: None,
        }
    }

    #[test]
    fn signs_are_written_out() {
        assert_eq!(signed(0.234, 2), "+0.23");
        assert_eq!(signed(-0.1, 2), "−0.10");
        assert_eq!(signed(-0.001, 2), "+0.00");
        assert_eq!(signed(-38.2, 0), "−38");
    }

    #[test]
    fn a_better_arm_is_supported_and_censoring_is_a_lower_bound() {
        let good = arm(
            "good",
            vec![
                seed(0, 1.0, Some(20)),
                seed(1, 0.9, Some(30)),
                seed(2, 0.95, Some(25)),
            ],
        );
        let bad = arm(
            "bad",
            vec![seed(0, 0.0, None), seed(1, 0.1, None), seed(2, 0.05, None)],
        );
        let stats = arm_stats(&bad);
        assert_eq!((stats.reached, stats.censored), (0, true));
        assert_eq!(stats.total.unwrap().estimate, 110.0);
        assert!(stats.total_reached.is_none());

        let c = claim(&good, &bad);
        assert_eq!(c.final_success.verdict, Verdict::Supported);
        assert_eq!(c.auc.verdict, Verdict::Supported);
        // 35 vs at least 110 episodes: fewer, whatever the censored seeds would have needed.
        assert_eq!(c.episodes.verdict, Verdict::Supported);
        let e = c.episodes.ci.unwrap();
        assert!((e.estimate - (35.0 / 110.0 - 1.0)).abs() < 1e-12);
        let line = c.line();
        assert!(
            line.starts_with("claim: good vs bad: final success +0.90"),
            "{line}"
        );
        assert!(line.contains("−68 % (35 vs ≥110;"), "{line}");
        assert!(
            line.contains("reached by 3 of 3 vs 0 of 3 seeds) — supported"),
            "{line}"
        );

        // The other way round: at least 110 vs 35 is more, a contradiction.
        let r = claim(&bad, &good);
        assert_eq!(r.final_success.verdict, Verdict::Contradicted);
        assert_eq!(r.episodes.verdict, Verdict::Contradicted);
    }

    #[test]
    fn fewer_episodes_than_a_lower_bound_prove_nothing() {
        // A seed of the arm stopped after 50 episodes without reaching the threshold: it
        // might have needed more than the baseline's 110.
        let arm_ = arm(
            "short",
            vec![
                ran(0, 1.0, Some(20), 100),
                ran(1, 1.0, Some(30), 100),
                ran(2, 0.0, None, 40),
            ],
        );
        let base = arm(
            "base",
            vec![
                seed(0, 1.0, Some(100)),
                seed(1, 1.0, Some(100)),
                seed(2, 1.0, Some(100)),
            ],
        );
        let c = claim(&arm_, &base);
        let e = c.episodes.ci.unwrap();
        assert!(e.hi < 0.0, "the interval alone would say fewer: {e:?}");
        assert_eq!(c.episodes.verdict, Verdict::Inconclusive);
        assert_eq!(c.episodes.note, Some("censored seeds of this arm"));
        assert!(c.line().contains("(≥40 vs 110;"), "{}", c.line());
        // Censored seeds of the baseline: "more" cannot be established.
        let r = claim(&base, &arm_);
        assert!(r.episodes.ci.unwrap().lo > 0.0);
        assert_eq!(r.episodes.verdict, Verdict::Inconclusive);
        assert_eq!(r.episodes.note, Some("censored seeds of the baseline"));
    }

    #[test]
    fn one_seed_is_never_conclusive() {
        let a = arm("a", vec![seed(0, 1.0, Some(5))]);
        let b = arm("b", vec![seed(0, 0.0, None)]);
        let stats = arm_stats(&a);
        let f = stats.final_success.unwrap();
        assert_eq!((f.estimate, f.lo, f.hi, f.n), (1.0, 1.0, 1.0, 1));
        let c = claim(&a, &b);
        assert_eq!(c.final_success.verdict, Verdict::Inconclusive);
        assert!(
            c.line().contains("inconclusive (fewer than 2 seeds)"),
            "{}",
            c.line()
        );
    }
}
