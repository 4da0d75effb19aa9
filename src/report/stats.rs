//! Statistics over seeds: percentile bootstrap confidence intervals of a mean and of the
//! difference between two arms' means (each arm's seeds resampled independently). Pure
//! functions over `&[f64]`; the generator has a fixed seed, so a report is deterministic.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Resamples of every bootstrap in a report.
pub const RESAMPLES: usize = 10_000;
/// The generator's seed of every bootstrap in a report.
pub const SEED: u64 = 0x6b63_6163;
/// Two-sided confidence level of the intervals.
pub const LEVEL: f64 = 0.95;

/// A point estimate and its percentile bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub estimate: f64,
    pub lo: f64,
    pub hi: f64,
    /// Seeds behind it (the smaller arm's for a difference).
    pub n: usize,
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
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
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

fn interval(estimate: f64, mut stats: Vec<f64>, n: usize) -> Interval {
    stats.sort_by(f64::total_cmp);
    let tail = (1.0 - LEVEL) / 2.0;
    Interval {
        estimate,
        lo: quantile(&stats, tail),
        hi: quantile(&stats, 1.0 - tail),
        n,
    }
}

/// The mean of `xs` with its 95 % percentile bootstrap interval over `resamples` resamples;
/// `None` without values. One value gives the point itself.
pub fn bootstrap_mean_with(xs: &[f64], resamples: usize, seed: u64) -> Option<Interval> {
    if xs.is_empty() {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let stats = (0..resamples.max(1))
        .map(|_| resample_mean(xs, &mut rng))
        .collect();
    Some(interval(mean(xs), stats, xs.len()))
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
    Some(interval(estimate, stats, a.len().min(b.len())))
}

/// mean(a) − mean(b) with its 95 % bootstrap interval.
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

/// What a difference's interval says about a claimed direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The interval excludes 0 in the claimed direction.
    Supported,
    /// The interval excludes 0 in the other direction.
    Contradicted,
    Inconclusive,
}

impl Verdict {
    /// The verdict of `d` (this arm − the baseline) on the claim "this arm is higher"
    /// (`higher_is_better`) or "lower".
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

    #[test]
    fn identical_values_give_a_point() {
        let ci = bootstrap_mean(&[0.7; 5]).unwrap();
        assert_eq!((ci.estimate, ci.lo, ci.hi, ci.n), (0.7, 0.7, 0.7, 5));
        let one = bootstrap_mean(&[0.8]).unwrap();
        assert_eq!((one.lo, one.hi), (0.8, 0.8));
        assert!(bootstrap_mean(&[]).is_none());
    }

    #[test]
    fn the_interval_holds_the_mean_and_stays_within_the_data() {
        let xs = [0.1, 0.4, 0.5, 0.9, 0.3, 0.6];
        let ci = bootstrap_mean(&xs).unwrap();
        assert!((ci.estimate - 0.4666666666666667).abs() < 1e-12);
        assert!(ci.lo < ci.estimate && ci.estimate < ci.hi, "{ci:?}");
        assert!(ci.lo >= 0.1 && ci.hi <= 0.9, "{ci:?}");
        assert!(ci.hi - ci.lo > 0.1, "not degenerate: {ci:?}");
    }

    #[test]
    fn it_is_deterministic_and_depends_on_the_seed() {
        let xs: Vec<f64> = (0..12u32)
            .map(|i| f64::from((i * 7919) % 97) / 97.0 + f64::from(i) * 1e-3)
            .collect();
        let ys = [0.3, 0.5, 0.45];
        assert_eq!(bootstrap_mean(&xs), bootstrap_mean(&xs));
        assert_eq!(bootstrap_diff(&xs, &ys), bootstrap_diff(&xs, &ys));
        let other = bootstrap_mean_with(&xs, RESAMPLES, SEED + 1).unwrap();
        assert_ne!(bootstrap_mean(&xs).unwrap(), other);
        assert_eq!(bootstrap_mean(&xs).unwrap().estimate, other.estimate);
    }

    #[test]
    fn widths_shrink_with_more_seeds() {
        let pattern = [0.2, 0.8, 0.5, 0.3, 0.7];
        let width = |copies: usize| {
            let xs: Vec<f64> = pattern.iter().copied().cycle().take(5 * copies).collect();
            let ci = bootstrap_mean(&xs).unwrap();
            ci.hi - ci.lo
        };
        let (w5, w20, w80) = (width(1), width(4), width(16));
        assert!(w5 > w20 && w20 > w80, "{w5} {w20} {w80}");
        // Roughly 1/√n: four times the seeds, about half the width.
        assert!((w5 / w20 - 2.0).abs() < 0.4, "{w5} {w20}");
    }

    #[test]
    fn clearly_separated_arms_exclude_zero() {
        let a = [0.9, 0.95, 0.85, 1.0];
        let b = [0.1, 0.0, 0.2, 0.05];
        let d = bootstrap_diff(&a, &b).unwrap();
        assert!((d.estimate - 0.8375).abs() < 1e-12);
        assert!(d.lo > 0.5 && d.hi < 1.0, "{d:?}");
        assert_eq!(Verdict::of(&d, true), Verdict::Supported);
        assert_eq!(Verdict::of(&d, false), Verdict::Contradicted);
        let r = bootstrap_diff(&b, &a).unwrap();
        assert!(r.hi < -0.5, "{r:?}");
        assert_eq!(Verdict::of(&r, true), Verdict::Contradicted);
    }

    #[test]
    fn overlapping_arms_are_inconclusive() {
        let a = [0.2, 0.8, 0.5, 0.4];
        let b = [0.3, 0.7, 0.6, 0.2];
        let d = bootstrap_diff(&a, &b).unwrap();
        assert!(d.lo < 0.0 && d.hi > 0.0, "{d:?}");
        assert_eq!(Verdict::of(&d, true), Verdict::Inconclusive);
        assert_eq!(Verdict::of(&d, false), Verdict::Inconclusive);
    }

    #[test]
    fn relative_differences() {
        let d = bootstrap_relative_diff(&[60.0, 60.0], &[100.0, 100.0]).unwrap();
        assert!((d.estimate + 0.4).abs() < 1e-12 && d.lo == d.estimate && d.hi == d.estimate);
        assert_eq!(Verdict::of(&d, false), Verdict::Supported);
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
