//! Censored figures over seeds (episodes to the threshold, steps to the first solved
//! evaluation): a seed that never got there is *censored* at what it ran, which says only
//! that its time is later. The Kaplan–Meier estimate of the fraction of seeds not there yet,
//! its median with the Brookmeyer–Crowley interval, and the log-rank test between two arms
//! use censored seeds for what they say and no more (docs/running.md, "Statistics").

use super::stats::{binomial, ALPHA};
use statrs::distribution::{ContinuousCDF, Normal};

/// One seed: the time of its event (`event`), or the time it was last seen without one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub time: f64,
    pub event: bool,
}

impl Observation {
    /// `Some(t)`: the event at `t`; `None`: censored at `follow_up`.
    pub fn of(value: Option<f64>, follow_up: f64) -> Observation {
        match value {
            Some(time) => Observation { time, event: true },
            None => Observation {
                time: follow_up,
                event: false,
            },
        }
    }
}

/// The Kaplan–Meier median of one arm and its 95 % Brookmeyer–Crowley interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KaplanMeier {
    pub n: usize,
    pub events: usize,
    /// The latest time any seed was seen (event or censored).
    pub follow_up: f64,
    /// The first time the estimated fraction not there yet is at most one half (the midpoint
    /// to the next event time where it is exactly one half); `None`: not reached within the
    /// follow-up (more than half the seeds censored before it), or exactly one half until the
    /// end of the follow-up.
    pub median: Option<f64>,
    /// The interval: the times at which "the median is here" is not rejected at 5 %, i.e. the
    /// 95 % pointwise band of the curve (Greenwood's variance on the log(−log) scale) holds
    /// one half. `None`: not reached within the follow-up.
    pub lo: Option<f64>,
    pub hi: Option<f64>,
}

/// The two-sided 95 % normal quantile.
fn z() -> f64 {
    Normal::new(0.0, 1.0)
        .expect("the standard normal")
        .inverse_cdf(1.0 - ALPHA / 2.0)
}

/// Distinct event times with the seeds at risk and the events at each, in order.
fn event_times(obs: &[Observation]) -> Vec<(f64, usize, usize)> {
    let mut times: Vec<f64> = obs.iter().filter(|o| o.event).map(|o| o.time).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
        .into_iter()
        .map(|t| {
            // A seed censored at t was still at risk at t (the usual convention).
            let at_risk = obs.iter().filter(|o| o.time >= t).count();
            let events = obs.iter().filter(|o| o.event && o.time == t).count();
            (t, at_risk, events)
        })
        .collect()
}

/// The Kaplan–Meier estimate of `obs`; `None` without seeds.
pub fn kaplan_meier(obs: &[Observation]) -> Option<KaplanMeier> {
    if obs.is_empty() {
        return None;
    }
    let z = z();
    let mut s = 1.0;
    let mut greenwood = 0.0;
    let (mut median, mut lo, mut hi) = (None, None, None);
    let mut half_at: Option<f64> = None;
    for (t, n, d) in event_times(obs) {
        let (n, d) = (n as f64, d as f64);
        s *= 1.0 - d / n;
        greenwood += if n > d {
            d / (n * (n - d))
        } else {
            f64::INFINITY
        };
        if let Some(h) = half_at.take() {
            // Exactly one half from `h` to this event: the midpoint.
            median = Some((h + t) / 2.0);
        }
        if median.is_none() {
            if (s - 0.5).abs() < 1e-12 {
                half_at = Some(t);
            } else if s < 0.5 {
                median = Some(t);
            }
        }
        let (band_lo, band_hi) = band(s, greenwood, z);
        if lo.is_none() && band_lo <= 0.5 {
            lo = Some(t);
        }
        if hi.is_none() && band_hi < 0.5 {
            hi = Some(t);
        }
    }
    Some(KaplanMeier {
        n: obs.len(),
        events: obs.iter().filter(|o| o.event).count(),
        follow_up: obs.iter().map(|o| o.time).fold(f64::NEG_INFINITY, f64::max),
        median,
        lo,
        hi,
    })
}

/// The 95 % pointwise band of the curve at `s` with Greenwood sum `g`, on the log(−log)
/// scale (it stays inside [0, 1] and covers better than the plain one at few seeds).
fn band(s: f64, g: f64, z: f64) -> (f64, f64) {
    if s <= 0.0 || !g.is_finite() {
        return (0.0, 0.0);
    }
    if s >= 1.0 {
        return (1.0, 1.0);
    }
    let se = g.sqrt() / s.ln().abs();
    let k = (z * se).exp();
    (s.powf(k), s.powf(1.0 / k))
}

/// Seed labellings up to which the log-rank test's p-value is exact (its permutation
/// distribution over every labelling of the pooled seeds); above, the χ² approximation
/// (2 × 7 seeds give 3432 labellings, 2 × 8 give 12,870, 2 × 9 give 48,620).
pub const EXACT_LOG_RANK_LIMIT: u64 = 20_000;

/// The log-rank test of two arms' times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRank {
    /// (O − E)² / V.
    pub chi2: f64,
    pub p: f64,
    /// `p` is the exact permutation p-value over seed labels (else: χ² with one degree of
    /// freedom, which at a few seeds a side is too small: 3 seeds that all got there before
    /// 3 that never did give χ² 5.05, "p 0.025", where exactly 2 of the 20 labellings are
    /// that extreme, p 0.1).
    pub exact: bool,
    /// The smallest p-value the exact test could give at these seeds (0 for the
    /// approximation): at or above 0.05, no result could have been significant.
    pub min_p: f64,
    /// Events of the first arm, and those expected if both arms had one hazard: O > E means
    /// the first arm gets there sooner.
    pub observed: f64,
    pub expected: f64,
    /// Events in both arms.
    pub events: usize,
}

impl LogRank {
    /// O − E of the first arm: positive when it gets there sooner.
    pub fn sooner(&self) -> f64 {
        self.observed - self.expected
    }
}

/// The pooled seeds in time order, as bit masks: per distinct event time, the seeds at risk
/// and those with the event.
struct RiskSets {
    /// (at risk, events) per distinct event time.
    sets: Vec<(u64, u64)>,
}

impl RiskSets {
    fn new(sorted: &[Observation]) -> RiskSets {
        let mut sets = Vec::new();
        let mut i = 0;
        while i < sorted.len() {
            let t = sorted[i].time;
            let mut j = i;
            let mut events = 0u64;
            while j < sorted.len() && sorted[j].time == t {
                if sorted[j].event {
                    events |= 1 << j;
                }
                j += 1;
            }
            if events != 0 {
                // Everyone from i on is at risk at t (sorted by time).
                let at_risk = (!0u64 << i) & low_bits(sorted.len());
                sets.push((at_risk, events));
            }
            i = j;
        }
        RiskSets { sets }
    }

    /// (O, E, V) of the seeds in `a` (a mask over the sorted seeds).
    fn statistic(&self, a: u64) -> (f64, f64, f64) {
        let (mut o, mut e, mut v) = (0.0, 0.0, 0.0);
        for &(risk, events) in &self.sets {
            let n = f64::from(risk.count_ones());
            let d = f64::from(events.count_ones());
            let n_a = f64::from((risk & a).count_ones());
            o += f64::from((events & a).count_ones());
            e += d * n_a / n;
            if n > 1.0 {
                v += d * (n_a / n) * (1.0 - n_a / n) * (n - d) / (n - 1.0);
            }
        }
        (o, e, v)
    }

    fn chi2(&self, a: u64) -> f64 {
        let (o, e, v) = self.statistic(a);
        if v > 0.0 {
            (o - e).powi(2) / v
        } else if (o - e).abs() < 1e-12 {
            0.0
        } else {
            f64::INFINITY
        }
    }
}

fn low_bits(n: usize) -> u64 {
    if n >= 64 {
        !0
    } else {
        (1u64 << n) - 1
    }
}

/// The log-rank test of `a` against `b` (ties: the hypergeometric variance): the exact
/// permutation p-value over seed labels up to [`EXACT_LOG_RANK_LIMIT`] labellings, else the
/// χ² approximation; `None` when an arm is empty, there is no event (nothing to compare),
/// or more than 63 seeds.
pub fn log_rank(a: &[Observation], b: &[Observation]) -> Option<LogRank> {
    let n = a.len() + b.len();
    if a.is_empty() || b.is_empty() || n > 63 {
        return None;
    }
    // The pooled seeds in time order, each remembering its arm.
    let mut pooled: Vec<(Observation, bool)> = a
        .iter()
        .map(|&o| (o, true))
        .chain(b.iter().map(|&o| (o, false)))
        .collect();
    pooled.sort_by(|x, y| x.0.time.total_cmp(&y.0.time));
    let sorted: Vec<Observation> = pooled.iter().map(|p| p.0).collect();
    let risk = RiskSets::new(&sorted);
    let events = sorted.iter().filter(|o| o.event).count();
    let mask: u64 = pooled
        .iter()
        .enumerate()
        .filter(|(_, p)| p.1)
        .fold(0, |m, (i, _)| m | 1 << i);
    let (observed, expected, var) = risk.statistic(mask);
    if events == 0 || var <= 0.0 {
        return None;
    }
    let chi2 = (observed - expected).powi(2) / var;
    let labellings = binomial(n, a.len()).filter(|&c| c <= EXACT_LOG_RANK_LIMIT);
    let (p, exact, min_p) = match labellings {
        Some(_) => {
            let tolerance = 1e-9 * chi2.max(1.0);
            let (mut extreme, mut all) = (0u64, 0u64);
            let (mut max, mut at_max) = (f64::NEG_INFINITY, 0u64);
            let mut m: u64 = low_bits(a.len());
            while m < 1u64 << n {
                let x = risk.chi2(m);
                all += 1;
                if x >= chi2 - tolerance {
                    extreme += 1;
                }
                let same = 1e-9 * x.abs().max(1.0);
                if x > max + same {
                    (max, at_max) = (x, 1);
                } else if (x - max).abs() <= same {
                    at_max += 1;
                }
                // The next mask with as many bits (Gosper's hack).
                let c = m & m.wrapping_neg();
                let r = m + c;
                m = (((r ^ m) >> 2) / c) | r;
            }
            (
                extreme as f64 / all as f64,
                true,
                at_max as f64 / all as f64,
            )
        }
        // χ² with one degree of freedom: P(|Z| > √χ²).
        None => (
            2.0 * Normal::new(0.0, 1.0).expect("normal").sf(chi2.sqrt()),
            false,
            0.0,
        ),
    };
    Some(LogRank {
        chi2,
        p: p.clamp(0.0, 1.0),
        exact,
        min_p,
        observed,
        expected,
        events,
    })
}

/// The smallest hazard ratio (≥ 1) a log-rank test with `events` events between arms of
/// `n_a` and `n_b` seeds detects at 80 % power, two-sided α = 0.05 (Schoenfeld's formula:
/// events = (z₀.₉₇₅ + z₀.₈)² / (pa pb ln² HR)); `None` without events.
pub fn detectable_hazard_ratio(events: usize, n_a: usize, n_b: usize) -> Option<f64> {
    if events == 0 || n_a == 0 || n_b == 0 {
        return None;
    }
    let normal = Normal::new(0.0, 1.0).expect("normal");
    let zz = normal.inverse_cdf(1.0 - ALPHA / 2.0) + normal.inverse_cdf(super::stats::POWER);
    let (pa, pb) = (
        n_a as f64 / (n_a + n_b) as f64,
        n_b as f64 / (n_a + n_b) as f64,
    );
    Some((zz / (events as f64 * pa * pb).sqrt()).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(values: &[Option<f64>], follow_up: f64) -> Vec<Observation> {
        values
            .iter()
            .map(|&v| Observation::of(v, follow_up))
            .collect()
    }

    #[test]
    fn without_censoring_the_median_is_the_sample_median() {
        let km = kaplan_meier(&obs(&[Some(10.0), Some(9.0), Some(11.0)], 30.0)).unwrap();
        assert_eq!((km.n, km.events, km.follow_up), (3, 3, 11.0));
        assert_eq!(km.median, Some(10.0));
        // At 3 seeds the interval is the range (which covers a median 75 % of the time).
        assert_eq!((km.lo, km.hi), (Some(9.0), Some(11.0)));
        // Even: exactly one half between the middle two, the midpoint.
        let km = kaplan_meier(&obs(&[Some(1.0), Some(2.0), Some(3.0), Some(4.0)], 9.0)).unwrap();
        assert_eq!(km.median, Some(2.5));
    }

    #[test]
    fn censored_seeds_count_for_what_they_ran() {
        // 2 of 3 reached, the third censored after all of them: median 120 (as if +∞).
        let km = kaplan_meier(&obs(&[Some(60.0), Some(120.0), None], 120.0)).unwrap();
        assert_eq!(km.median, Some(120.0));
        assert_eq!(km.hi, None, "the upper end is beyond the follow-up");
        // Censored early (a seed stopped at 50): it leaves the risk set, 2 of 2 remaining
        // reached: one half from 100 to 200, the median their midpoint 150.
        let km = kaplan_meier(&[
            Observation {
                time: 50.0,
                event: false,
            },
            Observation {
                time: 100.0,
                event: true,
            },
            Observation {
                time: 200.0,
                event: true,
            },
        ])
        .unwrap();
        assert_eq!(km.median, Some(150.0));
        // Half censored at the end: exactly one half until the end, not determined.
        let km = kaplan_meier(&obs(&[Some(1.0), Some(3.0), None, None], 9.0)).unwrap();
        assert_eq!(km.median, None);
        let never = kaplan_meier(&obs(&[None, None, None], 30.0)).unwrap();
        assert_eq!(
            (never.events, never.median, never.lo, never.hi),
            (0, None, None, None)
        );
        assert!(kaplan_meier(&[]).is_none());
    }

    #[test]
    fn the_log_rank_test_matches_a_worked_example() {
        // Arm a reaches at 9, 10, 11; arm b never, censored at 30: at each event time
        // E = 3/6, 2/5, 1/4 and V = 1/4, 6/25, 3/16; χ² = (3 − 1.15)² / 0.6775 = 5.0517
        // (χ² approximation: p 0.025). Exactly, 2 of the 20 labellings are as extreme.
        let a = obs(&[Some(9.0), Some(10.0), Some(11.0)], 30.0);
        let b = obs(&[None, None, None], 30.0);
        let lr = log_rank(&a, &b).unwrap();
        assert!((lr.expected - 1.15).abs() < 1e-12, "{lr:?}");
        assert!((lr.chi2 - 3.4225 / 0.6775).abs() < 1e-9, "{lr:?}");
        assert!(lr.exact && (lr.p - 0.1).abs() < 1e-12, "{lr:?}");
        assert!((lr.min_p - 0.1).abs() < 1e-12, "{lr:?}");
        assert!(lr.sooner() > 0.0);
        let r = log_rank(&b, &a).unwrap();
        assert!((r.chi2 - lr.chi2).abs() < 1e-12 && r.sooner() < 0.0);
        // Identical arms: χ² = 0, p = 1.
        let same = log_rank(&a, &a).unwrap();
        assert!(same.chi2.abs() < 1e-12 && (same.p - 1.0).abs() < 1e-12);
        assert!(log_rank(&b, &b).is_none(), "no event");
    }

    #[test]
    fn many_seeds_use_the_chi_square_approximation() {
        // 10 against 10: C(20, 10) = 184,756 labellings, past the exact limit.
        let a: Vec<Observation> = (1..=10)
            .map(|t| Observation {
                time: f64::from(t),
                event: true,
            })
            .collect();
        let b: Vec<Observation> = (1..=10)
            .map(|t| Observation {
                time: f64::from(t) + 0.5,
                event: t % 2 == 0,
            })
            .collect();
        let lr = log_rank(&a, &b).unwrap();
        assert!(!lr.exact && lr.min_p == 0.0);
        let z = Normal::new(0.0, 1.0).unwrap();
        assert!((lr.p - 2.0 * z.sf(lr.chi2.sqrt())).abs() < 1e-12, "{lr:?}");
        assert_eq!(lr.events, 15);
        // 5 against 5 is exact: 252 labellings.
        let lr = log_rank(&a[..5], &b[..5]).unwrap();
        assert!(lr.exact && lr.min_p < 0.05, "{lr:?}");
    }

    #[test]
    fn detectable_hazard_ratios_shrink_with_events() {
        // 4 (z₀.₉₇₅ + z₀.₈)² = 31.4 events for a hazard ratio of e at equal arms.
        let hr = detectable_hazard_ratio(31, 5, 5).unwrap();
        assert!((hr.ln() - 1.0).abs() < 0.02, "{hr}");
        assert!(detectable_hazard_ratio(3, 3, 3).unwrap() > 20.0);
        assert!(detectable_hazard_ratio(0, 3, 3).is_none());
    }
}
