//! Statistics over seeds, chosen for the 2-10 seeds a run has (docs/running.md,
//! "Statistics"):
//!
//! - a mean: Student's t interval, n − 1 degrees of freedom ([`mean_interval`]);
//! - a difference of two arms' means: Welch's t interval and test, Welch–Satterthwaite
//!   degrees of freedom ([`welch`]); when neither arm has any spread, the exact
//!   permutation test over seed labels ([`permutation_p`]) decides instead;
//! - a difference of two arms that ran the same seeds, seed against seed (`kcacc report
//!   --paired`): the paired t interval and test over the seeds' differences, n − 1 degrees
//!   of freedom ([`paired`]); when the differences have no spread, the exact sign-flip test
//!   ([`sign_flip_p`]) decides instead;
//! - the smallest difference two arms' seeds can resolve at 80 % power ([`power`],
//!   [`paired_power`]);
//! - Holm's correction over the tests of one report ([`holm`]);
//! - the interquartile mean with a percentile bootstrap interval ([`iqm_interval`]: a
//!   statistic without a t form, so the bootstrap, and only from [`IQM_MIN_SEEDS`] seeds);
//! - the percentile bootstrap itself ([`bootstrap_mean`], [`bootstrap_diff`],
//!   [`bootstrap_relative_diff`]), kept for `kcacc rules fit` and the IQM.
//!
//! Censored figures (Kaplan–Meier, log-rank) are in `survival.rs`. Pure functions over
//! `&[f64]`; every generator has a fixed seed, so a report is deterministic.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Resamples of every bootstrap in a report.
pub const RESAMPLES: usize = 10_000;
/// The generator's seed of every bootstrap in a report.
pub const SEED: u64 = 0x6b63_6163;
/// Two-sided confidence level of the intervals.
pub const LEVEL: f64 = 0.95;
/// Two-sided significance level of the tests (1 − [`LEVEL`]).
pub const ALPHA: f64 = 1.0 - LEVEL;
/// The power of the minimum detectable effect ([`power`]).
pub const POWER: f64 = 0.8;
/// Seeds from which the IQM gets a (bootstrap) interval; below it, the point alone.
pub const IQM_MIN_SEEDS: usize = 10;
/// Seed labellings an exact permutation test enumerates at most.
pub const PERMUTATION_LIMIT: u64 = 2_000_000;

/// How an interval was computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// One value: the point itself, no interval (`[n=1]`).
    Single,
    /// Every value the same (in both arms, for a difference): the point; there is no spread
    /// for a t interval to scale, and the report says so instead of printing a width of 0.
    NoSpread,
    /// Student's t with `df` = n − 1 degrees of freedom.
    StudentT { df: f64 },
    /// Welch's t with Welch–Satterthwaite degrees of freedom `df`.
    Welch { df: f64 },
    /// Paired t over the seeds' differences, `df` = pairs − 1.
    Paired { df: f64 },
    /// Paired, and every seed's difference the same: the point; the exact sign-flip test
    /// decides.
    PairedNoSpread,
    /// Percentile bootstrap over seeds ([`RESAMPLES`] resamples, seed [`SEED`]).
    Bootstrap,
}

/// A point estimate and its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub estimate: f64,
    pub lo: f64,
    pub hi: f64,
    /// Seeds behind it (the smaller arm's for a difference).
    pub n: usize,
    pub method: Method,
}

impl Interval {
    /// The interval lies strictly above 0.
    pub fn above_zero(&self) -> bool {
        self.lo > 0.0
    }
    /// The interval lies strictly below 0.
    pub fn below_zero(&self) -> bool {
        self.hi < 0.0
    }
    /// Whether it has a width to print (not one seed, not all seeds equal).
    pub fn has_width(&self) -> bool {
        !matches!(
            self.method,
            Method::Single | Method::NoSpread | Method::PairedNoSpread
        )
    }
    fn point(estimate: f64, n: usize, method: Method) -> Interval {
        Interval {
            estimate,
            lo: estimate,
            hi: estimate,
            n,
            method,
        }
    }
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// The sample variance (n − 1 in the denominator); 0 for fewer than 2 values.
fn variance(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    let m = mean(xs);
    xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (xs.len() - 1) as f64
}

/// All values equal (to rounding): no spread.
fn no_spread(xs: &[f64]) -> bool {
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    hi - lo <= 1e-12 * hi.abs().max(lo.abs()).max(1.0)
}

fn student(df: f64) -> StudentsT {
    StudentsT::new(0.0, 1.0, df).expect("positive, finite degrees of freedom")
}

/// The `p`-quantile of Student's t with `df` (> 0, not necessarily whole) degrees of
/// freedom.
pub fn t_quantile(p: f64, df: f64) -> f64 {
    student(df).inverse_cdf(p)
}

/// The two-sided p-value of `t` under Student's t with `df` degrees of freedom.
pub fn t_p_value(t: f64, df: f64) -> f64 {
    (2.0 * student(df).sf(t.abs())).clamp(0.0, 1.0)
}

/// The quantile of the two-sided 95 % interval with `df` degrees of freedom.
fn t_crit(df: f64) -> f64 {
    t_quantile(1.0 - ALPHA / 2.0, df)
}

/// The range a figure cannot leave (a fraction: 0 to 1; a difference of two: −1 to 1).
/// An interval is clipped to it: clipping removes only impossible values, so coverage is
/// unchanged.
pub type Bounds = Option<(f64, f64)>;
/// [`Bounds`] of a fraction.
pub const FRACTION: Bounds = Some((0.0, 1.0));
/// [`Bounds`] of a difference of two fractions.
pub const FRACTION_DIFFERENCE: Bounds = Some((-1.0, 1.0));

fn clip(mut ci: Interval, bounds: Bounds) -> Interval {
    if let Some((lo, hi)) = bounds {
        ci.lo = ci.lo.clamp(lo, hi);
        ci.hi = ci.hi.clamp(lo, hi);
    }
    ci
}

/// The mean of `xs` with its 95 % Student's t interval (n − 1 degrees of freedom), clipped
/// to `bounds`; `None` without values. One value: the point ([`Method::Single`]); all
/// values equal: the point ([`Method::NoSpread`]).
pub fn mean_interval(xs: &[f64], bounds: Bounds) -> Option<Interval> {
    let n = xs.len();
    if n == 0 {
        return None;
    }
    let m = mean(xs);
    if n == 1 {
        return Some(Interval::point(m, 1, Method::Single));
    }
    if no_spread(xs) {
        return Some(Interval::point(m, n, Method::NoSpread));
    }
    let df = (n - 1) as f64;
    let half = t_crit(df) * (variance(xs) / n as f64).sqrt();
    Some(clip(
        Interval {
            estimate: m,
            lo: m - half,
            hi: m + half,
            n,
            method: Method::StudentT { df },
        },
        bounds,
    ))
}

/// A difference of two arms' means with its interval and two-sided p-value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanDifference {
    /// mean(a) − mean(b); [`Method::Welch`], or [`Method::NoSpread`] when neither arm has
    /// any spread, or [`Method::Single`] when an arm has one seed.
    pub ci: Interval,
    /// Welch's t test; the exact permutation test for [`Method::NoSpread`]; `None` with
    /// one seed in an arm (or a permutation test too large to enumerate).
    pub p: Option<f64>,
}

/// mean(a) − mean(b) with its 95 % Welch interval (Welch–Satterthwaite degrees of freedom)
/// and Welch's t test, clipped to `bounds`; `None` when an arm has no values.
///
/// Degenerate cases, each a stated rule: an arm with one seed gives the point and no test;
/// no spread in either arm gives the point and the exact permutation test over seed labels
/// (which needs no variance: `1.0, 1.0, 1.0` against `0.0, 0.0, 0.0` has p = 0.1, the
/// smallest any test of 3 against 3 seeds' labels can give).
pub fn welch(a: &[f64], b: &[f64], bounds: Bounds) -> Option<MeanDifference> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let d = mean(a) - mean(b);
    let n = a.len().min(b.len());
    if n < 2 {
        return Some(MeanDifference {
            ci: Interval::point(d, n, Method::Single),
            p: None,
        });
    }
    if no_spread(a) && no_spread(b) {
        return Some(MeanDifference {
            ci: Interval::point(d, n, Method::NoSpread),
            p: permutation_p(a, b),
        });
    }
    let (va, vb) = (variance(a) / a.len() as f64, variance(b) / b.len() as f64);
    let se = (va + vb).sqrt();
    let df = (va + vb).powi(2) / (va * va / (a.len() - 1) as f64 + vb * vb / (b.len() - 1) as f64);
    let half = t_crit(df) * se;
    Some(MeanDifference {
        ci: clip(
            Interval {
                estimate: d,
                lo: d - half,
                hi: d + half,
                n,
                method: Method::Welch { df },
            },
            bounds,
        ),
        p: Some(t_p_value(d / se, df)),
    })
}

/// The exact two-sided permutation test of mean(a) = mean(b) over seed labels: the fraction
/// of the C(na + nb, na) ways to label the pooled seeds whose |difference of means| is at
/// least the observed one. `None` when an arm is empty or there are more than
/// [`PERMUTATION_LIMIT`] labellings.
pub fn permutation_p(a: &[f64], b: &[f64]) -> Option<f64> {
    let (na, n) = (a.len(), a.len() + b.len());
    if a.is_empty() || b.is_empty() || n > 63 || binomial(n, na)? > PERMUTATION_LIMIT {
        return None;
    }
    let pooled: Vec<f64> = a.iter().chain(b).copied().collect();
    let total: f64 = pooled.iter().sum();
    let stat = |sum_a: f64| (sum_a / na as f64 - (total - sum_a) / (n - na) as f64).abs();
    let observed = stat(a.iter().sum());
    let tolerance = 1e-9 * observed.max(1.0);
    let (mut extreme, mut all) = (0u64, 0u64);
    // Every na-subset of n as a bit mask, in increasing order (Gosper's hack).
    let mut mask: u64 = (1u64 << na) - 1;
    while mask < 1u64 << n {
        let sum_a: f64 = (0..n)
            .filter(|i| mask >> i & 1 == 1)
            .map(|i| pooled[i])
            .sum();
        all += 1;
        if stat(sum_a) >= observed - tolerance {
            extreme += 1;
        }
        let c = mask & mask.wrapping_neg();
        let r = mask + c;
        mask = (((r ^ mask) >> 2) / c) | r;
    }
    Some(extreme as f64 / all as f64)
}

/// C(n, k), `None` past u64 (also the log-rank test's count of labellings).
pub(super) fn binomial(n: usize, k: usize) -> Option<u64> {
    let k = k.min(n - k) as u64;
    let mut c: u64 = 1;
    for i in 0..k {
        c = c.checked_mul(n as u64 - i)? / (i + 1);
    }
    Some(c)
}

/// mean(a − b) over pairs (`a[i]` and `b[i]` are one seed's values in the two arms) with its
/// 95 % paired t interval (pairs − 1 degrees of freedom) and the paired t test, clipped to
/// `bounds`; `None` without pairs or when the arms' lengths differ.
///
/// Pairing removes what a seed does in both arms (its initial weights, its exploration noise
/// up to where the arms part), so when seeds' outcomes go together across arms it resolves
/// smaller differences than [`welch`]; when they do not, it has fewer degrees of freedom and
/// resolves less. Choose it before seeing the results, not after. Degenerate cases: one pair
/// gives the point and no test; every difference the same gives the point and the exact
/// sign-flip test ([`sign_flip_p`]: five pairs that all moved by the same amount give p 0.0625,
/// the smallest five pairs can give).
pub fn paired(a: &[f64], b: &[f64], bounds: Bounds) -> Option<MeanDifference> {
    if a.is_empty() || a.len() != b.len() {
        return None;
    }
    let diffs: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let (n, d) = (diffs.len(), mean(&diffs));
    if n < 2 {
        return Some(MeanDifference {
            ci: Interval::point(d, n, Method::Single),
            p: None,
        });
    }
    if no_spread(&diffs) {
        return Some(MeanDifference {
            ci: Interval::point(d, n, Method::PairedNoSpread),
            p: sign_flip_p(&diffs),
        });
    }
    let df = (n - 1) as f64;
    let se = (variance(&diffs) / n as f64).sqrt();
    let half = t_crit(df) * se;
    Some(MeanDifference {
        ci: clip(
            Interval {
                estimate: d,
                lo: d - half,
                hi: d + half,
                n,
                method: Method::Paired { df },
            },
            bounds,
        ),
        p: Some(t_p_value(d / se, df)),
    })
}

/// Pairs up to which [`sign_flip_p`] enumerates every sign (2^20 ≈ 10⁶).
pub const SIGN_FLIP_LIMIT: usize = 20;

/// The exact two-sided sign-flip (paired permutation) test of mean difference 0: under it each
/// pair's difference is as likely to have the other sign, so the p-value is the fraction of
/// the 2^n sign assignments whose |sum| is at least the observed one. `None` without
/// differences or beyond [`SIGN_FLIP_LIMIT`] pairs.
pub fn sign_flip_p(diffs: &[f64]) -> Option<f64> {
    let n = diffs.len();
    if n == 0 || n > SIGN_FLIP_LIMIT {
        return None;
    }
    let observed = diffs.iter().sum::<f64>().abs();
    let tolerance = 1e-9 * observed.max(1.0);
    let all = 1u64 << n;
    let extreme = (0..all)
        .filter(|mask| {
            let sum: f64 = (0..n)
                .map(|i| {
                    if mask >> i & 1 == 1 {
                        -diffs[i]
                    } else {
                        diffs[i]
                    }
                })
                .sum();
            sum.abs() >= observed - tolerance
        })
        .count();
    Some(extreme as f64 / all as f64)
}

/// What two arms' seeds can resolve: the minimum detectable effect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Power {
    /// The smallest true difference of means that a two-sided test at α = 0.05 detects with
    /// 80 % power, at the pooled spread: (t(0.975, df) + t(0.8, df)) · sd · √(1/na + 1/nb).
    pub mde: f64,
    /// The pooled standard deviation.
    pub sd: f64,
    /// na + nb − 2.
    pub df: f64,
    pub n_a: usize,
    pub n_b: usize,
    /// From the seeds' differences ([`paired_power`]): `sd` is theirs, `n_a` = `n_b` the
    /// pairs.
    pub paired: bool,
}

/// The minimum detectable effect of `a` against `b` at the spread they show; `None` with
/// fewer than 2 seeds in an arm. A pooled spread of 0 gives 0 (the report prints "n/a").
pub fn power(a: &[f64], b: &[f64]) -> Option<Power> {
    let (na, nb) = (a.len(), b.len());
    if na < 2 || nb < 2 {
        return None;
    }
    let df = (na + nb - 2) as f64;
    let sd = (((na - 1) as f64 * variance(a) + (nb - 1) as f64 * variance(b)) / df).sqrt();
    let factor = t_crit(df) + t_quantile(POWER, df);
    Some(Power {
        mde: factor * sd * (1.0 / na as f64 + 1.0 / nb as f64).sqrt(),
        sd,
        df,
        n_a: na,
        n_b: nb,
        paired: false,
    })
}

/// The minimum detectable effect of the paired t test over the pairs `a[i]`, `b[i]`:
/// (t(0.975, n − 1) + t(0.8, n − 1)) · sd(a − b) / √n; `None` with fewer than 2 pairs or
/// arms of different lengths.
pub fn paired_power(a: &[f64], b: &[f64]) -> Option<Power> {
    let n = a.len();
    if n < 2 || n != b.len() {
        return None;
    }
    let diffs: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let df = (n - 1) as f64;
    let sd = variance(&diffs).sqrt();
    Some(Power {
        mde: (t_crit(df) + t_quantile(POWER, df)) * sd / (n as f64).sqrt(),
        sd,
        df,
        n_a: n,
        n_b: n,
        paired: true,
    })
}

/// Holm's step-down adjusted p-values, in the order given: the i-th smallest p times
/// (m − i + 1), made monotone and capped at 1. A test "survives Holm" at 5 % when its
/// adjusted p is below 0.05; then the chance of any false verdict among the m is at most 5 %.
pub fn holm(ps: &[f64]) -> Vec<f64> {
    let m = ps.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| ps[i].total_cmp(&ps[j]));
    let mut out = vec![0.0; m];
    let mut running: f64 = 0.0;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * ps[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// The interquartile mean (rliable's IQM: `scipy.stats.trim_mean(x, 0.25)`): the mean after
/// ⌊n/4⌋ values are cut from each end; `None` without values. Below 4 values it is the mean.
pub fn iqm(xs: &[f64]) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    let mut s = xs.to_vec();
    s.sort_by(f64::total_cmp);
    let cut = s.len() / 4;
    Some(mean(&s[cut..s.len() - cut]))
}

/// The IQM with its 95 % percentile bootstrap interval (seeds resampled, as rliable does;
/// the IQM has no t form). Below [`IQM_MIN_SEEDS`] seeds the point alone, as
/// [`Method::Single`] (no interval): a percentile bootstrap over so few seeds is too
/// narrow to print.
pub fn iqm_interval(xs: &[f64]) -> Option<Interval> {
    let estimate = iqm(xs)?;
    let n = xs.len();
    if n < IQM_MIN_SEEDS {
        return Some(Interval::point(estimate, n, Method::Single));
    }
    if no_spread(xs) {
        return Some(Interval::point(estimate, n, Method::NoSpread));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut buf = vec![0.0; n];
    let stats = (0..RESAMPLES)
        .map(|_| {
            for v in buf.iter_mut() {
                *v = xs[rng.random_range(0..n)];
            }
            iqm(&buf).expect("not empty")
        })
        .collect();
    Some(percentile(estimate, stats, n))
}

/// The `q`-quantile of sorted values (linear interpolation between order statistics).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    match sorted.get(i + 1) {
        Some(next) if frac > 0.0 => sorted[i] + frac * (next - sorted[i]),
        _ => sorted[i],
    }
}

/// The mean of one resample (with replacement) of `xs`.
fn resample_mean(xs: &[f64], rng: &mut ChaCha8Rng) -> f64 {
    let n = xs.len();
    (0..n).map(|_| xs[rng.random_range(0..n)]).sum::<f64>() / n as f64
}

fn percentile(estimate: f64, mut stats: Vec<f64>, n: usize) -> Interval {
    stats.sort_by(f64::total_cmp);
    let tail = ALPHA / 2.0;
    Interval {
        estimate,
        lo: quantile(&stats, tail),
        hi: quantile(&stats, 1.0 - tail),
        n,
        method: if n == 1 {
            Method::Single
        } else {
            Method::Bootstrap
        },
    }
}

/// The mean of `xs` with its 95 % percentile bootstrap interval over `resamples` resamples;
/// `None` without values. One value gives the point itself. At 3-5 seeds this interval is
/// too narrow (it covers a normal mean about 79 % of the time at 3 seeds): the report uses
/// [`mean_interval`]; `kcacc rules fit` still uses this one.
pub fn bootstrap_mean_with(xs: &[f64], resamples: usize, seed: u64) -> Option<Interval> {
    if xs.is_empty() {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let stats = (0..resamples.max(1))
        .map(|_| resample_mean(xs, &mut rng))
        .collect();
    Some(percentile(mean(xs), stats, xs.len()))
}

/// [`bootstrap_mean_with`] with the report's resamples and seed.
pub fn bootstrap_mean(xs: &[f64]) -> Option<Interval> {
    bootstrap_mean_with(xs, RESAMPLES, SEED)
}

/// A statistic of the two arms' resampled means, each arm resampled independently.
fn bootstrap_two(
    a: &[f64],
    b: &[f64],
    resamples: usize,
    seed: u64,
    stat: impl Fn(f64, f64) -> Option<f64>,
) -> Option<Interval> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let estimate = stat(mean(a), mean(b))?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stats = Vec::with_capacity(resamples.max(1));
    for _ in 0..resamples.max(1) {
        let (ma, mb) = (resample_mean(a, &mut rng), resample_mean(b, &mut rng));
        // A resample in which the statistic is undefined (a zero denominator) is dropped.
        if let Some(s) = stat(ma, mb) {
            stats.push(s);
        }
    }
    if stats.is_empty() {
        return None;
    }
    Some(percentile(estimate, stats, a.len().min(b.len())))
}

/// mean(a) − mean(b) with its 95 % bootstrap interval (see [`bootstrap_mean_with`]; the
/// report uses [`welch`]).
pub fn bootstrap_diff_with(a: &[f64], b: &[f64], resamples: usize, seed: u64) -> Option<Interval> {
    bootstrap_two(a, b, resamples, seed, |ma, mb| Some(ma - mb))
}

/// [`bootstrap_diff_with`] with the report's resamples and seed.
pub fn bootstrap_diff(a: &[f64], b: &[f64]) -> Option<Interval> {
    bootstrap_diff_with(a, b, RESAMPLES, SEED)
}

/// mean(a) / mean(b) − 1 (the relative difference) with its 95 % bootstrap interval;
/// `None` when mean(b) is 0.
pub fn bootstrap_relative_diff(a: &[f64], b: &[f64]) -> Option<Interval> {
    bootstrap_two(a, b, RESAMPLES, SEED, |ma, mb| {
        (mb != 0.0).then(|| ma / mb - 1.0)
    })
}

/// What a difference says about a claimed direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The interval (the test) excludes 0 in the claimed direction.
    Supported,
    /// The interval (the test) excludes 0 in the other direction.
    Contradicted,
    Inconclusive,
}

impl Verdict {
    /// The verdict of `d` (this arm − the baseline) on the claim "this arm is higher"
    /// (`higher_is_better`) or "lower": by its interval.
    pub fn of(d: &Interval, higher_is_better: bool) -> Verdict {
        let (better, worse) = if higher_is_better {
            (d.above_zero(), d.below_zero())
        } else {
            (d.below_zero(), d.above_zero())
        };
        if better {
            Verdict::Supported
        } else if worse {
            Verdict::Contradicted
        } else {
            Verdict::Inconclusive
        }
    }

    /// The verdict of a test with p-value `p` whose effect (this arm − the baseline, or
    /// "this arm sooner") has the sign of `effect`: supported or contradicted when p is
    /// below [`ALPHA`].
    pub fn of_test(p: Option<f64>, effect: f64, higher_is_better: bool) -> Verdict {
        match p {
            Some(p) if p < ALPHA && effect != 0.0 => {
                if (effect > 0.0) == higher_is_better {
                    Verdict::Supported
                } else {
                    Verdict::Contradicted
                }
            }
            _ => Verdict::Inconclusive,
        }
    }

    /// The verdict of a [`welch`] or [`paired`] difference: by its interval; by the exact
    /// test when there is no spread; inconclusive with one seed in an arm.
    pub fn of_difference(d: &MeanDifference, higher_is_better: bool) -> Verdict {
        match d.ci.method {
            Method::Single => Verdict::Inconclusive,
            Method::NoSpread | Method::PairedNoSpread => {
                Verdict::of_test(d.p, d.ci.estimate, higher_is_better)
            }
            _ => Verdict::of(&d.ci, higher_is_better),
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Supported => "supported",
            Verdict::Contradicted => "contradicted",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn t_quantiles_match_the_tables() {
        // Two-sided 95 % and one-sided 80 % points (any statistics table, or R's qt).
        for (df, q975, q80) in [
            (1.0, 12.706_204_7, 1.376_381_9),
            (2.0, 4.302_652_7, 1.060_660_2),
            (3.0, 3.182_446_3, 0.978_472_3),
            (4.0, 2.776_445_1, 0.940_965_4),
            (5.0, 2.570_581_8, 0.919_543_8),
            (8.0, 2.306_004_1, 0.888_889_5),
            (10.0, 2.228_138_9, 0.879_057_8),
            (30.0, 2.042_272_5, 0.853_767_3),
        ] {
            assert!(close(t_quantile(0.975, df), q975, 1e-6), "df {df}");
            assert!(close(t_quantile(0.8, df), q80, 1e-6), "df {df}");
            assert!(close(t_quantile(0.025, df), -q975, 1e-6), "df {df}");
        }
        // Fractional degrees of freedom (Welch): between the neighbours; qt(0.975, 2.5).
        assert!(close(t_quantile(0.975, 2.5), 3.574_654_8, 1e-6));
        assert!(close(t_p_value(2.776_445_1, 4.0), 0.05, 1e-7));
        assert!(close(t_p_value(-12.706_204_7, 1.0), 0.05, 1e-7));
    }

    #[test]
    fn a_mean_gets_a_t_interval_and_degenerate_cases_a_stated_point() {
        let ci = mean_interval(&[0.1, 0.4, 0.5, 0.9, 0.3, 0.6], None).unwrap();
        // mean 0.4667, sd 0.2733, se 0.1116, t(0.975, 5) = 2.5706.
        assert!(close(ci.estimate, 0.466_666_7, 1e-6));
        assert!(
            close(ci.hi - ci.estimate, 2.570_581_8 * 0.111_555_4, 1e-5),
            "{ci:?}"
        );
        assert_eq!(ci.method, Method::StudentT { df: 5.0 });
        // Clipped to a fraction's range.
        let wide = mean_interval(&[0.0, 1.0, 1.0], FRACTION).unwrap();
        assert_eq!(wide.hi, 1.0);
        assert!(wide.lo == 0.0 && wide.has_width());
        let same = mean_interval(&[0.7; 5], FRACTION).unwrap();
        assert_eq!(
            (same.lo, same.hi, same.method),
            (0.7, 0.7, Method::NoSpread)
        );
        assert!(!same.has_width());
        let one = mean_interval(&[0.8], None).unwrap();
        assert_eq!(
            (one.lo, one.hi, one.n, one.method),
            (0.8, 0.8, 1, Method::Single)
        );
        assert!(mean_interval(&[], None).is_none());
    }

    #[test]
    fn paired_matches_a_worked_example() {
        // Differences 0.4, 0.2, 0.3, 0.25, 0.1: mean 0.25, sd √0.0125, se 0.05, t 5.0 at
        // df 4 (scipy.stats.ttest_rel: p 0.007490); 95 % CI 0.25 ± 2.776445 × 0.05.
        let a = [0.9, 0.8, 0.7, 0.95, 0.6];
        let b = [0.5, 0.6, 0.4, 0.7, 0.5];
        let d = paired(&a, &b, FRACTION_DIFFERENCE).unwrap();
        assert_eq!(d.ci.method, Method::Paired { df: 4.0 });
        assert!(close(d.ci.estimate, 0.25, 1e-12));
        assert!(close(d.ci.lo, 0.25 - 2.776_445_1 * 0.05, 1e-7), "{d:?}");
        assert!(close(d.ci.hi, 0.25 + 2.776_445_1 * 0.05, 1e-7), "{d:?}");
        assert!(close(d.p.unwrap(), 0.007_490, 1e-5), "{d:?}");
        assert_eq!(Verdict::of_difference(&d, true), Verdict::Supported);
        // The same values unpaired: the seeds' spread stays in, and Welch is wider.
        let w = welch(&a, &b, FRACTION_DIFFERENCE).unwrap();
        assert!(w.ci.hi - w.ci.lo > d.ci.hi - d.ci.lo, "{w:?} {d:?}");
        let p = paired_power(&a, &b).unwrap();
        assert!(p.paired && p.n_a == 5 && p.df == 4.0);
        // (2.776445 + 0.940965) · √0.0125 / √5 = 3.717410 × 0.05.
        assert!(close(p.mde, 3.717_410_5 * 0.05, 1e-6), "{p:?}");
        // Arms of different lengths cannot be paired.
        assert!(paired(&a, &b[..4], None).is_none());
        assert!(paired_power(&a, &b[..4]).is_none());
    }

    #[test]
    fn the_sign_flip_test_is_exact() {
        // Five pairs that all moved by the same amount: 2 of the 32 signings are as extreme.
        let d = paired(&[1.0; 5], &[0.5; 5], None).unwrap();
        assert_eq!(d.ci.method, Method::PairedNoSpread);
        assert!(!d.ci.has_width());
        assert!(close(d.p.unwrap(), 0.0625, 1e-12));
        assert_eq!(Verdict::of_difference(&d, true), Verdict::Inconclusive);
        // Six such pairs: 2/64 < 0.05.
        let d = paired(&[1.0; 6], &[0.0; 6], None).unwrap();
        assert!(close(d.p.unwrap(), 0.031_25, 1e-12));
        assert_eq!(Verdict::of_difference(&d, true), Verdict::Supported);
        assert_eq!(Verdict::of_difference(&d, false), Verdict::Contradicted);
        // No difference at all: every signing is as extreme.
        assert_eq!(sign_flip_p(&[0.0; 4]), Some(1.0));
        // 1, 2, 3: |sum| ≥ 6 only for all + and all −; 2/8.
        assert!(close(sign_flip_p(&[1.0, 2.0, 3.0]).unwrap(), 0.25, 1e-12));
        // 3, −1, 1: the sums' sizes over the 8 signings are 5, 3, 3, 1 twice each: 6 of 8
        // reach 3.
        assert!(close(sign_flip_p(&[3.0, -1.0, 1.0]).unwrap(), 0.75, 1e-12));
        assert!(sign_flip_p(&[]).is_none());
        assert!(sign_flip_p(&[1.0; SIGN_FLIP_LIMIT + 1]).is_none());
        let one = paired(&[1.0], &[0.0], None).unwrap();
        assert_eq!((one.ci.method, one.p), (Method::Single, None));
    }

    #[test]
    fn welch_matches_a_worked_example() {
        // scipy.stats.ttest_ind(a, b, equal_var=False): t = 15.648, df = 5.5846,
        // 95 % CI [0.70414, 0.97086], p = 7.95e-6.
        let a = [0.9, 0.95, 0.85, 1.0];
        let b = [0.1, 0.0, 0.2, 0.05];
        let d = welch(&a, &b, None).unwrap();
        let Method::Welch { df } = d.ci.method else {
            panic!("{d:?}")
        };
        assert!(close(df, 5.584_615, 1e-5), "{df}");
        assert!(close(d.ci.estimate, 0.8375, 1e-12));
        assert!(
            close(d.ci.lo, 0.704_139, 1e-5) && close(d.ci.hi, 0.970_861, 1e-5),
            "{d:?}"
        );
        assert!(close(d.p.unwrap(), 7.954_6e-6, 1e-9), "{d:?}");
        assert_eq!(Verdict::of_difference(&d, true), Verdict::Supported);
        assert_eq!(Verdict::of_difference(&d, false), Verdict::Contradicted);
        let r = welch(&b, &a, None).unwrap();
        assert_eq!(Verdict::of_difference(&r, true), Verdict::Contradicted);
        // Overlapping arms.
        let o = welch(&[0.2, 0.8, 0.5, 0.4], &[0.3, 0.7, 0.6, 0.2], None).unwrap();
        assert!(
            o.ci.lo < 0.0 && o.ci.hi > 0.0 && o.p.unwrap() > 0.5,
            "{o:?}"
        );
        assert_eq!(Verdict::of_difference(&o, true), Verdict::Inconclusive);
    }

    #[test]
    fn one_arm_without_spread_leaves_the_other_arms_degrees_of_freedom() {
        let d = welch(&[1.0, 1.0, 1.0], &[0.0, 0.0, 0.3], FRACTION_DIFFERENCE).unwrap();
        assert_eq!(d.ci.method, Method::Welch { df: 2.0 });
        // se = 0.1732 / √3 = 0.1; 0.9 ± 4.3027 · 0.1, the top clipped at 1.
        assert!(
            close(d.ci.lo, 0.9 - 0.430_265_3, 1e-6) && d.ci.hi == 1.0,
            "{d:?}"
        );
    }

    #[test]
    fn no_spread_in_either_arm_is_decided_by_the_permutation_test() {
        // 3 against 3: 2 of the 20 labellings are as extreme, p = 0.1, inconclusive.
        let d = welch(&[1.0; 3], &[0.0; 3], FRACTION_DIFFERENCE).unwrap();
        assert_eq!(
            (d.ci.method, d.ci.lo, d.ci.hi),
            (Method::NoSpread, 1.0, 1.0)
        );
        assert!(close(d.p.unwrap(), 0.1, 1e-12));
        assert_eq!(Verdict::of_difference(&d, true), Verdict::Inconclusive);
        // 4 against 4: 2 of 70, p = 0.029, supported.
        let d = welch(&[1.0; 4], &[0.0; 4], FRACTION_DIFFERENCE).unwrap();
        assert!(close(d.p.unwrap(), 2.0 / 70.0, 1e-12));
        assert_eq!(Verdict::of_difference(&d, true), Verdict::Supported);
        // Equal arms: p = 1, nothing to say.
        let d = welch(&[0.5; 3], &[0.5; 4], None).unwrap();
        assert_eq!((d.ci.estimate, d.p), (0.0, Some(1.0)));
        assert_eq!(Verdict::of_difference(&d, true), Verdict::Inconclusive);
        // One seed: no test.
        let d = welch(&[1.0], &[0.0, 0.1], None).unwrap();
        assert_eq!((d.ci.method, d.p), (Method::Single, None));
        assert_eq!(Verdict::of_difference(&d, true), Verdict::Inconclusive);
        assert!(welch(&[], &[1.0], None).is_none());
    }

    #[test]
    fn the_permutation_test_counts_labellings() {
        // 1, 2 against 3, 4: |d| = 2; of the 6 labellings, {1,2} and {3,4} are as extreme.
        assert!(close(
            permutation_p(&[1.0, 2.0], &[3.0, 4.0]).unwrap(),
            2.0 / 6.0,
            1e-12
        ));
        // 1, 4 against 2, 3: |d| = 0, every labelling is as extreme.
        assert_eq!(permutation_p(&[1.0, 4.0], &[2.0, 3.0]), Some(1.0));
        assert_eq!(binomial(10, 5), Some(252));
        let big: Vec<f64> = (0..20).map(f64::from).collect();
        assert!(permutation_p(&big, &big).is_none(), "C(40, 20) labellings");
    }

    #[test]
    fn the_minimum_detectable_effect() {
        // 5 against 5 seeds, pooled sd 0.1: (t(0.975, 8) + t(0.8, 8)) · 0.1 · √0.4.
        let a = [0.3, 0.4, 0.5, 0.4, 0.4];
        let b = [0.2, 0.3, 0.4, 0.3, 0.3];
        let p = power(&a, &b).unwrap();
        let sd = (0.02f64 / 4.0).sqrt();
        assert!(close(p.sd, sd, 1e-12), "{p:?}");
        let expect = (2.306_004_1 + 0.888_889_5) * sd * 0.4f64.sqrt();
        assert!(close(p.mde, expect, 1e-6), "{p:?}");
        assert_eq!(p.df, 8.0);
        assert!(power(&[0.1], &b).is_none());
        assert_eq!(power(&[0.5; 3], &[0.5; 3]).unwrap().mde, 0.0);
    }

    #[test]
    fn holm_adjusts_step_down() {
        let adj = holm(&[0.01, 0.04, 0.03, 0.5]);
        // Sorted 0.01, 0.03, 0.04, 0.5 times 4, 3, 2, 1 = 0.04, 0.09, 0.08 → 0.09, 0.5.
        let expect = [0.04, 0.09, 0.09, 0.5];
        for (x, e) in adj.iter().zip(expect) {
            assert!(close(*x, e, 1e-12), "{adj:?}");
        }
        assert_eq!(holm(&[0.6, 0.9]), vec![1.0, 1.0]);
        assert!(holm(&[]).is_empty());
    }

    #[test]
    fn the_interquartile_mean() {
        assert_eq!(iqm(&[1.0, 2.0, 3.0]), Some(2.0));
        // 8 values: 2 cut from each end, the mean of 2, 3, 4, 5.
        assert_eq!(iqm(&[9.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 100.0]), Some(3.5));
        assert!(iqm(&[]).is_none());
        let few = iqm_interval(&[0.1, 0.5, 0.9]).unwrap();
        assert!(!few.has_width() && few.n == 3);
        let xs: Vec<f64> = (0..12).map(|i| f64::from(i) / 11.0).collect();
        let ci = iqm_interval(&xs).unwrap();
        assert_eq!(ci.method, Method::Bootstrap);
        assert!(ci.lo < ci.estimate && ci.estimate < ci.hi, "{ci:?}");
    }

    #[test]
    fn the_bootstrap_is_deterministic_and_depends_on_the_seed() {
        let xs: Vec<f64> = (0..12u32)
            .map(|i| f64::from((i * 7919) % 97) / 97.0 + f64::from(i) * 1e-3)
            .collect();
        let ys = [0.3, 0.5, 0.45];
        assert_eq!(bootstrap_mean(&xs), bootstrap_mean(&xs));
        assert_eq!(bootstrap_diff(&xs, &ys), bootstrap_diff(&xs, &ys));
        let other = bootstrap_mean_with(&xs, RESAMPLES, SEED + 1).unwrap();
        assert_ne!(bootstrap_mean(&xs).unwrap(), other);
        assert_eq!(bootstrap_mean(&xs).unwrap().estimate, other.estimate);
        let one = bootstrap_mean(&[0.8]).unwrap();
        assert_eq!((one.lo, one.hi, one.method), (0.8, 0.8, Method::Single));
        let d = bootstrap_relative_diff(&[60.0, 60.0], &[100.0, 100.0]).unwrap();
        assert!(close(d.estimate, -0.4, 1e-12) && d.lo == d.estimate && d.hi == d.estimate);
        assert!(bootstrap_relative_diff(&[1.0], &[0.0]).is_none());
    }

    #[test]
    fn quantiles_interpolate() {
        let s = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&s, 0.0), 0.0);
        assert_eq!(quantile(&s, 1.0), 4.0);
        assert_eq!(quantile(&s, 0.5), 2.0);
        assert!((quantile(&s, 0.1) - 0.4).abs() < 1e-12);
    }
}
