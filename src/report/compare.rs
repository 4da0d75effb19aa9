//! Comparing arms (one run directory = one curriculum over several seeds): per arm, final
//! success and the normalised area under the target stage's success curve (means with
//! Student's t intervals over seeds) and the total episodes to the threshold (a censored
//! figure: the Kaplan–Meier median with its Brookmeyer–Crowley interval); per arm against a
//! baseline, one claim line: Welch's t for the differences of means (with `--paired`, the
//! paired t over the seeds both arms ran), the log-rank test for the censored figures, Holm's correction over the report's tests, and what the seeds can
//! resolve (docs/running.md, "Statistics").

use super::learnability::Learnability;
use super::stats::{self, Bounds, Interval, Method, Power, Verdict};
use super::summary::{CurriculumSummary, MeanStd};
use super::survival::{self, KaplanMeier, LogRank, Observation};
use super::ReportError;
use crate::text::signed;
use std::path::{Path, PathBuf};

/// One arm's statistics over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmStats {
    pub label: String,
    pub seeds: usize,
    /// The mean with its Student's t interval.
    pub final_success: Option<Interval>,
    /// The interquartile mean of final success (a bootstrap interval from
    /// [`stats::IQM_MIN_SEEDS`] seeds).
    pub final_iqm: Option<Interval>,
    pub auc: Option<Interval>,
    /// Seeds that reached the threshold.
    pub reached: usize,
    /// Total episodes to the threshold over the seeds that reached it.
    pub total_reached: Option<MeanStd>,
    /// Total episodes to the threshold over all seeds, a seed that never reached it counted
    /// as the episodes it ran: a lower bound when `censored` (Student's t interval;
    /// `comparison.csv` only).
    pub total: Option<Interval>,
    /// Total episodes to the threshold: the Kaplan–Meier median, censored seeds at the
    /// episodes they ran.
    pub total_km: Option<KaplanMeier>,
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

/// Each seed's total episodes to the threshold as a censored observation.
fn total_observations(s: &CurriculumSummary) -> Vec<Observation> {
    s.seeds
        .iter()
        .map(|x| {
            Observation::of(
                x.total_to_threshold.map(f64::from),
                f64::from(x.total_episodes),
            )
        })
        .collect()
}

fn finite(xs: impl Iterator<Item = f64>) -> Vec<f64> {
    xs.filter(|x| x.is_finite()).collect()
}

/// Success values are the task's metric, usually in [0, 1]: when every value given lies in
/// [0, 1], intervals are clipped to it (a difference to [−1, 1]).
fn success_bounds(values: &[&[f64]], difference: bool) -> Bounds {
    let fractions = values
        .iter()
        .all(|xs| xs.iter().all(|x| (0.0..=1.0).contains(x)));
    match (fractions, difference) {
        (false, _) => None,
        (true, false) => stats::FRACTION,
        (true, true) => stats::FRACTION_DIFFERENCE,
    }
}

/// A mean of success values with its t interval.
fn success_mean(xs: &[f64]) -> Option<Interval> {
    stats::mean_interval(xs, success_bounds(&[xs], false))
}

pub fn arm_stats(s: &CurriculumSummary) -> ArmStats {
    let reached = s.reached();
    let f = finals(s);
    ArmStats {
        label: s.label.clone(),
        seeds: s.seeds.len(),
        final_success: success_mean(&f),
        final_iqm: stats::iqm_interval(&f),
        auc: success_mean(&aucs(s)),
        reached,
        total_reached: MeanStd::of(
            &s.seeds
                .iter()
                .filter_map(|x| x.total_to_threshold.map(f64::from))
                .collect::<Vec<_>>(),
        ),
        total: stats::mean_interval(&totals(s), None),
        total_km: survival::kaplan_meier(&total_observations(s)),
        censored: reached < s.seeds.len(),
    }
}

/// One metric of a claim: the difference (this arm − the baseline) and what it says.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    pub ci: Option<Interval>,
    /// The test's two-sided p-value (Welch's t; the exact permutation test when neither arm
    /// has any spread); `None` without one.
    pub p: Option<f64>,
    /// The p-value after Holm's correction over every test of the report's claims.
    pub holm: Option<f64>,
    pub verdict: Verdict,
    /// Why the verdict is inconclusive whatever the interval says.
    pub note: Option<&'static str>,
}

/// A difference's verdict from its interval alone: inconclusive without data or with fewer
/// than 2 seeds an arm (`kcacc rules fit` judges its bootstrap intervals so).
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
    Difference {
        ci,
        p: None,
        holm: None,
        verdict,
        note,
    }
}

/// How a claim sets an arm's seeds against the baseline's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pairing {
    /// Two independent samples of seeds (Welch).
    #[default]
    Independent,
    /// Seed against seed: the arms ran the same seed numbers (`kcacc report --paired`).
    BySeed,
}

/// mean(a) − mean(b) by [`stats::welch`] (success values: clipped as [`success_bounds`]
/// says) and its verdict.
pub fn mean_difference(a: &[f64], b: &[f64], higher_is_better: bool) -> Difference {
    difference_of(
        stats::welch(a, b, success_bounds(&[a, b], true)),
        a,
        b,
        higher_is_better,
    )
}

/// mean(a − b) over pairs (`a[i]`, `b[i]` one seed's values) by [`stats::paired`] and its
/// verdict.
pub fn paired_difference(a: &[f64], b: &[f64], higher_is_better: bool) -> Difference {
    difference_of(
        stats::paired(a, b, success_bounds(&[a, b], true)),
        a,
        b,
        higher_is_better,
    )
}

fn difference_of(
    d: Option<stats::MeanDifference>,
    a: &[f64],
    b: &[f64],
    higher_is_better: bool,
) -> Difference {
    let Some(d) = d else {
        return difference(None, higher_is_better, a.len(), b.len());
    };
    let note = match d.ci.method {
        Method::Single => Some("fewer than 2 seeds"),
        _ => None,
    };
    Difference {
        ci: Some(d.ci),
        p: d.p,
        holm: None,
        verdict: Verdict::of_difference(&d, higher_is_better),
        note,
    }
}

/// A censored figure of two arms (fewer is better): each arm's Kaplan–Meier median and the
/// log-rank test between them.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeToEvent {
    pub arm: Option<KaplanMeier>,
    pub baseline: Option<KaplanMeier>,
    pub test: Option<LogRank>,
    pub holm: Option<f64>,
    pub verdict: Verdict,
    pub note: Option<&'static str>,
    /// The smallest hazard ratio the test's events resolve at 80 % power.
    pub detectable_hazard_ratio: Option<f64>,
}

/// `a` against `b`, "sooner" the claim: supported when the log-rank test rejects at 5 % with
/// `a` getting there sooner (more events than expected), contradicted when `b` does.
pub fn time_to_event(a: &[Observation], b: &[Observation]) -> TimeToEvent {
    let test = survival::log_rank(a, b);
    let (verdict, note) = match &test {
        _ if a.is_empty() || b.is_empty() => (Verdict::Inconclusive, Some("no data")),
        _ if a.len() < 2 || b.len() < 2 => (Verdict::Inconclusive, Some("fewer than 2 seeds")),
        None => (
            Verdict::Inconclusive,
            Some("no seed of either arm got there"),
        ),
        Some(t) => match Verdict::of_test(Some(t.p), t.sooner(), true) {
            Verdict::Inconclusive if t.min_p >= stats::ALPHA => (
                Verdict::Inconclusive,
                Some("no ordering of so few seeds reaches 5 %"),
            ),
            v => (v, None),
        },
    };
    TimeToEvent {
        arm: survival::kaplan_meier(a),
        baseline: survival::kaplan_meier(b),
        detectable_hazard_ratio: test
            .as_ref()
            .and_then(|t| survival::detectable_hazard_ratio(t.events, a.len(), b.len())),
        test,
        holm: None,
        verdict,
        note,
    }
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
    /// Total episodes to the threshold, censored; fewer (sooner) is better.
    pub episodes: TimeToEvent,
    /// Target-stage steps to the first solved evaluation episode, censored; fewer is better.
    /// `None` unless both arms have evaluations of the target stage.
    pub first_solved: Option<TimeToEvent>,
    pub arm_reached: (usize, usize),
    pub baseline_reached: (usize, usize),
    /// What the seeds resolve in final success and AUC (80 % power, two-sided α 0.05).
    pub final_power: Option<Power>,
    pub auc_power: Option<Power>,
    /// How final success and AUC set the seeds against each other (the censored figures'
    /// log-rank test is over the two arms' seeds either way).
    pub pairing: Pairing,
}

/// `f`'s value of each seed both runs ran and have it for, in seed order: (arm's, baseline's).
fn seed_pairs(
    arm: &CurriculumSummary,
    baseline: &CurriculumSummary,
    f: impl Fn(&super::summary::SeedSummary) -> Option<f64>,
) -> (Vec<f64>, Vec<f64>) {
    let mut pairs: Vec<(u64, f64, f64)> = baseline
        .seeds
        .iter()
        .filter_map(|b| {
            let a = arm.seeds.iter().find(|a| a.seed == b.seed)?;
            let (x, y) = (f(a)?, f(b)?);
            (x.is_finite() && y.is_finite()).then_some((b.seed, x, y))
        })
        .collect();
    pairs.sort_by_key(|p| p.0);
    pairs.into_iter().map(|(_, x, y)| (x, y)).unzip()
}

/// AUC is the mean success over the whole target stage, so two runs whose target stages
/// have different lengths average over different spans of training (a second stage of a
/// task against the whole of a longer one): its interval is printed, its verdict is
/// inconclusive, and the line says why.
fn like_for_like(
    mut auc: Difference,
    arm: &CurriculumSummary,
    baseline: &CurriculumSummary,
) -> Difference {
    if arm.target_max_episodes != baseline.target_max_episodes && auc.ci.is_some() {
        auc.verdict = Verdict::Inconclusive;
        auc.note = Some("target stages of different lengths: not like for like");
    }
    auc
}

/// `arm` against `baseline` (without Holm's correction: [`claims`] applies it). Paired
/// ([`Pairing::BySeed`]), final success and AUC are over the seeds both ran.
pub fn claim(arm: &CurriculumSummary, baseline: &CurriculumSummary, pairing: Pairing) -> Claim {
    let (final_success, auc, final_power, auc_power) = match pairing {
        Pairing::Independent => {
            let (fa, fb) = (finals(arm), finals(baseline));
            let (aa, ab) = (aucs(arm), aucs(baseline));
            (
                mean_difference(&fa, &fb, true),
                mean_difference(&aa, &ab, true),
                stats::power(&fa, &fb),
                stats::power(&aa, &ab),
            )
        }
        Pairing::BySeed => {
            let (fa, fb) = seed_pairs(arm, baseline, |s| s.final_success);
            let (aa, ab) = seed_pairs(arm, baseline, |s| s.auc);
            (
                paired_difference(&fa, &fb, true),
                paired_difference(&aa, &ab, true),
                stats::paired_power(&fa, &fb),
                stats::paired_power(&aa, &ab),
            )
        }
    };
    let auc = like_for_like(auc, arm, baseline);
    Claim {
        arm: arm.label.clone(),
        baseline: baseline.label.clone(),
        final_success,
        auc,
        episodes: time_to_event(&total_observations(arm), &total_observations(baseline)),
        first_solved: None,
        arm_reached: (arm.reached(), arm.seeds.len()),
        baseline_reached: (baseline.reached(), baseline.seeds.len()),
        final_power,
        auc_power,
        pairing,
    }
}

/// The target-stage steps to the first solved evaluation of the seeds with evaluations,
/// censored at the target-stage steps they trained.
fn first_solved_observations(l: &Learnability) -> Vec<Observation> {
    l.seeds
        .iter()
        .filter(|s| s.evaluated)
        .map(|s| {
            Observation::of(
                s.first_solved.map(|x| x as f64),
                s.target_steps.unwrap_or(0) as f64,
            )
        })
        .collect()
}

/// Total episodes to the threshold of `ta` against `tb` (per seed, a seed that never reached
/// it at the episodes it ran) as `kcacc rules fit` compares them: the relative difference
/// with its percentile bootstrap interval, fewer is better. A censored total is a lower
/// bound, so "fewer" is supported only when no seed of `ta` is censored, and contradicted
/// only when no seed of `tb` is. (The report's claims use [`time_to_event`].)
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

fn verdict_text(verdict: Verdict, note: Option<&str>) -> String {
    match note {
        Some(note) => format!("{} ({note})", verdict.as_str()),
        None => verdict.as_str().to_string(),
    }
}

/// `p 0.012`, `p < 0.001`.
pub fn p_text(p: f64) -> String {
    if p < 0.001 {
        "p < 0.001".into()
    } else {
        format!("p {p:.3}")
    }
}

/// `; p 0.012, Holm 0.036`.
fn tests_text(p: Option<f64>, holm: Option<f64>) -> String {
    match (p, holm) {
        (Some(p), Some(h)) => format!("{}, Holm {}", p_text(p), &p_text(h)[2..]),
        (Some(p), None) => p_text(p),
        _ => String::new(),
    }
}

fn absolute(name: &str, d: &Difference) -> String {
    let Some(ci) = &d.ci else {
        return format!("{name} — no data");
    };
    let tests = tests_text(d.p, d.holm);
    let how = match ci.method {
        Method::Single => "one seed in an arm: no interval".to_string(),
        Method::NoSpread | Method::PairedNoSpread => format!(
            "{}{}",
            if ci.method == Method::NoSpread {
                "no spread in either arm: no interval; exact permutation test over seed labels"
                    .to_string()
            } else {
                format!(
                    "the same difference on every seed: no interval; exact sign-flip test over \
                     the {} pairs",
                    ci.n
                )
            },
            if tests.is_empty() {
                String::new()
            } else {
                format!(", {tests}")
            }
        ),
        method => {
            let kind = match method {
                Method::Welch { df } => format!("Welch t, df {df:.1}"),
                Method::Paired { df } => format!("paired t over {} seeds, df {df:.0}", ci.n),
                Method::StudentT { df } => format!("t, df {df:.0}"),
                _ => "percentile bootstrap".to_string(),
            };
            format!(
                "95 % CI of the difference [{}, {}], {kind}{}",
                signed(ci.lo, 2),
                signed(ci.hi, 2),
                if tests.is_empty() {
                    String::new()
                } else {
                    format!("; {tests}")
                }
            )
        }
    };
    format!(
        "{name} {} ({how}) — {}",
        signed(ci.estimate, 2),
        verdict_text(d.verdict, d.note)
    )
}

/// A count (episodes, steps) as the report prints it.
fn count(x: f64) -> String {
    format!("{x:.0}")
}

/// A Kaplan–Meier median with its interval: `10 [9, 11]`; not reached within the follow-up:
/// `≥30`; an end of the interval beyond the follow-up: `≥30` in its place.
pub fn km_text(km: &Option<KaplanMeier>) -> String {
    let Some(km) = km else {
        return "—".into();
    };
    let beyond = if km.follow_up.is_finite() {
        format!("≥{}", count(km.follow_up))
    } else {
        "—".to_string()
    };
    let end = |x: Option<f64>| x.map_or(beyond.clone(), count);
    match km.lo {
        None => beyond,
        Some(_) => format!("{} [{}, {}]", end(km.median), end(km.lo), end(km.hi)),
    }
}

fn censored_text(
    name: &str,
    t: &TimeToEvent,
    reached: Option<((usize, usize), (usize, usize))>,
) -> String {
    let reached = reached.map_or(String::new(), |((a, n), (b, m))| {
        format!("; reached by {a} of {n} vs {b} of {m} seeds")
    });
    let test = match &t.test {
        None => String::new(),
        Some(lr) => format!(
            "; log-rank, {}: {}",
            if lr.exact {
                "exact over seed labels"
            } else {
                "χ² approximation"
            },
            tests_text(Some(lr.p), t.holm)
        ),
    };
    format!(
        "{name}: median {} vs {} (Kaplan–Meier{reached}{test}) — {}",
        km_text(&t.arm),
        km_text(&t.baseline),
        verdict_text(t.verdict, t.note)
    )
}

impl Claim {
    /// `claim: <arm> vs <baseline>: final success +0.23 (95 % CI of the difference [+0.05,
    /// +0.41], Welch t, df 3.8; p 0.030, Holm 0.090) — supported; AUC …; total episodes to
    /// threshold: median 10 [9, 11] vs ≥30 (Kaplan–Meier; reached by …; log-rank …) — …`.
    pub fn line(&self) -> String {
        let mut line = format!(
            "claim: {} vs {}: {}; {}; {}",
            self.arm,
            self.baseline,
            absolute("final success", &self.final_success),
            absolute("AUC", &self.auc),
            censored_text(
                "total episodes to threshold",
                &self.episodes,
                Some((self.arm_reached, self.baseline_reached))
            )
        );
        if let Some(f) = &self.first_solved {
            line.push_str("; ");
            line.push_str(&censored_text(
                "target-stage steps to the first solved evaluation",
                f,
                None,
            ));
        }
        line
    }

    /// What the seeds resolve: `power: at the spread these seeds show, 3 vs 3 seeds resolve
    /// a difference of 0.32 in final success (pooled SD 0.10) and …`.
    pub fn power_line(&self) -> String {
        let paired = self.pairing == Pairing::BySeed;
        let one = |name: &str, p: &Option<Power>| match p {
            None if paired => format!("{name}: n/a (fewer than 2 seeds in both arms)"),
            None => format!("{name}: n/a (fewer than 2 seeds in an arm)"),
            Some(p) if p.sd == 0.0 && paired => {
                format!("{name}: n/a (the same difference on every seed)")
            }
            Some(p) if p.sd == 0.0 => format!("{name}: n/a (no spread in either arm)"),
            Some(p) if paired => format!(
                "{:.2} in {name} (SD of the seeds' differences {:.2})",
                p.mde, p.sd
            ),
            Some(p) => format!("{:.2} in {name} (pooled SD {:.2})", p.mde, p.sd),
        };
        let seeds = self
            .final_power
            .or(self.auc_power)
            .map_or(String::new(), |p| {
                if paired {
                    format!("{} seeds paired ", p.n_a)
                } else {
                    format!("{} vs {} seeds ", p.n_a, p.n_b)
                }
            });
        let spread = if paired {
            "the spread of the seeds' differences"
        } else {
            "the spread these seeds show"
        };
        let mut out = format!(
            "power: at {spread}, {seeds}resolve {} and {} with 80 % power \
             (two-sided α 0.05); smaller differences can hide behind an inconclusive verdict",
            one("final success", &self.final_power),
            one("AUC", &self.auc_power),
        );
        if let Some(hr) = self.episodes.detectable_hazard_ratio {
            let events = self.episodes.test.map_or(0, |t| t.events);
            out.push_str(&format!(
                "; the log-rank test's {events} events resolve a hazard ratio of {hr:.1} \
                 (Schoenfeld)"
            ));
        }
        out
    }

    /// The p-values of this claim's tests, in a fixed order, for Holm's correction.
    fn p_values(&self) -> Vec<Option<f64>> {
        vec![
            self.final_success.p,
            self.auc.p,
            self.episodes.test.map(|t| t.p),
            self.first_solved.as_ref().and_then(|f| f.test.map(|t| t.p)),
        ]
    }

    fn set_holm(&mut self, adjusted: &mut impl Iterator<Item = Option<f64>>) {
        let mut next = || adjusted.next().flatten();
        self.final_success.holm = next();
        self.auc.holm = next();
        self.episodes.holm = next();
        let h = next();
        if let Some(f) = &mut self.first_solved {
            f.holm = h;
        }
    }
}

/// The tests (p-values) of `claims`: the family Holm's correction is over.
pub fn family(claims: &[Claim]) -> usize {
    claims
        .iter()
        .flat_map(Claim::p_values)
        .filter(Option::is_some)
        .count()
}

/// The claims of every arm but the baseline against it, with Holm's correction over all
/// their tests; `learn` (per run, as `summaries`; may be empty) adds the steps to the first
/// solved evaluation.
pub fn claims(
    summaries: &[CurriculumSummary],
    learn: &[Learnability],
    baseline: usize,
    pairing: Pairing,
) -> Vec<Claim> {
    let mut out: Vec<Claim> = summaries
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != baseline)
        .map(|(i, s)| {
            let mut c = claim(s, &summaries[baseline], pairing);
            if let (Some(a), Some(b)) = (learn.get(i), learn.get(baseline)) {
                if a.evaluated > 0 && b.evaluated > 0 {
                    c.first_solved = Some(time_to_event(
                        &first_solved_observations(a),
                        &first_solved_observations(b),
                    ));
                }
            }
            c
        })
        .collect();
    let ps: Vec<Option<f64>> = out.iter().flat_map(Claim::p_values).collect();
    let adjusted = stats::holm(&ps.iter().flatten().copied().collect::<Vec<_>>());
    let mut adjusted = adjusted.into_iter();
    let mut per_test = ps
        .iter()
        .map(|p| p.map(|_| adjusted.next().expect("one each")));
    for c in &mut out {
        c.set_holm(&mut per_test);
    }
    out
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
const COLUMNS: [&str; 34] = [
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
    // Over all seeds, censored ones at the episodes they ran (Student's t interval).
    "episodes_mean",
    "episodes_lo",
    "episodes_hi",
    // The episodes' mean and interval are lower bounds (some seed never reached it).
    "episodes_lower_bound",
    "window",
    "threshold",
    "dir",
    // Learnability (target stage): seeds with a solved evaluation episode, the mean over
    // them and the Kaplan–Meier median (censored seeds at the steps they trained) of its
    // target-stage and total steps.
    "first_solved_reached",
    "first_solved_steps_mean",
    "first_solved_steps_median",
    "first_solved_total_steps_mean",
    "first_solved_total_steps_median",
    "target_wall_s_mean",
    "target_steps_per_s_mean",
    // Added with the statistics of issue #22: the IQM of final success, the Kaplan–Meier
    // median of the total episodes to the threshold with its Brookmeyer–Crowley interval,
    // and that interval of the first solved evaluation's target-stage steps (empty: not
    // reached within the follow-up).
    "final_iqm",
    "episodes_km_median",
    "episodes_km_lo",
    "episodes_km_hi",
    "first_solved_steps_km_lo",
    "first_solved_steps_km_hi",
    // Held (issue #19): seeds with a window of 10 evaluation rounds solving 80 % of their
    // episodes, the mean over them and the Kaplan–Meier median of its target-stage steps,
    // and the seeds whose last 10 rounds hold.
    "held_reached",
    "held_steps_mean",
    "held_steps_median",
    "holding_at_end",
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
            num(a.final_iqm.map(|i| i.estimate)),
            num(a.total_km.and_then(|k| k.median)),
            num(a.total_km.and_then(|k| k.lo)),
            num(a.total_km.and_then(|k| k.hi)),
            num(l.first_solved.km.and_then(|k| k.lo)),
            num(l.first_solved.km.and_then(|k| k.hi)),
            Cell::Count(l.first_held.reached as u64),
            num(l.first_held.mean),
            num(l.first_held.median),
            Cell::Count(l.holding_at_end as u64),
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
            target_max_episodes: 30,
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
    fn a_better_arm_is_supported_by_welch_and_log_rank() {
        let good = arm(
            "good",
            vec![
                seed(0, 1.0, Some(20)),
                seed(1, 0.9, Some(30)),
                seed(2, 0.95, Some(25)),
                seed(3, 0.85, Some(22)),
            ],
        );
        let bad = arm(
            "bad",
            vec![
                seed(0, 0.0, None),
                seed(1, 0.1, None),
                seed(2, 0.05, None),
                seed(3, 0.2, None),
            ],
        );
        let stats = arm_stats(&bad);
        assert_eq!((stats.reached, stats.censored), (0, true));
        assert_eq!(stats.total.unwrap().estimate, 110.0);
        let km = stats.total_km.unwrap();
        assert_eq!((km.median, km.follow_up), (None, 110.0));
        assert_eq!(km_text(&stats.total_km), "≥110");
        assert!(stats.total_reached.is_none());

        let c = claim(&good, &bad, Pairing::Independent);
        // Welch: +0.8375, df 5.58 (as scipy's ttest_ind(equal_var=False)).
        let f = c.final_success.ci.unwrap();
        assert!(matches!(f.method, Method::Welch { df } if (df - 5.584_615).abs() < 1e-5));
        assert_eq!(c.final_success.verdict, Verdict::Supported);
        assert_eq!(c.auc.verdict, Verdict::Supported);
        // 4 that reached against 4 that never did: 2 of the 70 labellings are as extreme.
        let lr = c.episodes.test.unwrap();
        assert!(lr.exact && (lr.p - 2.0 / 70.0).abs() < 1e-12, "{lr:?}");
        assert_eq!(c.episodes.verdict, Verdict::Supported);
        let line = c.line();
        assert!(
            line.starts_with(
                "claim: good vs bad: final success +0.84 (95 % CI of the difference [+0.70, \
                 +0.97], Welch t, df 5.6; p < 0.001) — supported; AUC +0.42"
            ),
            "{line}"
        );
        assert!(
            line.ends_with(
                "total episodes to threshold: median 34 [30, 40] vs ≥110 (Kaplan–Meier; \
                 reached by 4 of 4 vs 0 of 4 seeds; log-rank, exact over seed labels: p 0.029) \
                 — supported"
            ),
            "{line}"
        );
        let power = c.power_line();
        assert!(
            power.starts_with("power: at the spread these seeds show, 4 vs 4 seeds resolve 0."),
            "{power}"
        );

        // The other way round: a contradiction.
        let r = claim(&bad, &good, Pairing::Independent);
        assert_eq!(r.final_success.verdict, Verdict::Contradicted);
        assert_eq!(r.episodes.verdict, Verdict::Contradicted);
    }

    #[test]
    fn three_seeds_against_three_cannot_order_a_censored_figure() {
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
        let c = claim(&good, &bad, Pairing::Independent);
        assert_eq!(c.final_success.verdict, Verdict::Supported);
        // Every reached seed before every censored one is 2 of 20 labellings: p 0.1.
        assert_eq!(c.episodes.verdict, Verdict::Inconclusive);
        assert_eq!(
            c.episodes.note,
            Some("no ordering of so few seeds reaches 5 %")
        );
        assert!(
            c.line()
                .contains("log-rank, exact over seed labels: p 0.100) — inconclusive (no ordering"),
            "{}",
            c.line()
        );
    }

    #[test]
    fn a_seed_censored_early_leaves_the_risk_set() {
        // A seed of the arm stopped after 50 episodes without reaching the threshold: it
        // says its time is above 50, nothing more; the median is that of the others.
        let arm_ = arm(
            "short",
            vec![
                ran(0, 1.0, Some(20), 100),
                ran(1, 1.0, Some(30), 100),
                ran(2, 0.0, None, 40),
            ],
        );
        let s = arm_stats(&arm_);
        let km = s.total_km.unwrap();
        assert_eq!((km.events, km.follow_up), (2, 50.0));
        // 30 with 3 at risk, 40 with the 2 left: 2/3 · 1/2 = 1/3, the median 40.
        assert_eq!(km.median, Some(40.0));
        assert_eq!(s.total.unwrap().estimate, (30.0 + 40.0 + 50.0) / 3.0);
    }

    #[test]
    fn one_seed_is_never_conclusive() {
        let a = arm("a", vec![seed(0, 1.0, Some(5))]);
        let b = arm("b", vec![seed(0, 0.0, None)]);
        let stats = arm_stats(&a);
        let f = stats.final_success.unwrap();
        assert_eq!((f.estimate, f.lo, f.hi, f.n), (1.0, 1.0, 1.0, 1));
        let c = claim(&a, &b, Pairing::Independent);
        assert_eq!(c.final_success.verdict, Verdict::Inconclusive);
        assert!(
            c.line().contains("inconclusive (fewer than 2 seeds)"),
            "{}",
            c.line()
        );
    }
}
