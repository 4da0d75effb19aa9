//! The report's statistics by simulation (issue #22): at 3, 5 and 10 seeds, over normal and
//! bounded data (per-seed success fractions: a rate drawn from U(0.2, 0.6), then 20
//! binomial episodes), the 95 % intervals cover the truth 93-97 % of the time, identical
//! arms are called different at most 6 % of the time, and a large difference is found; the
//! censored figures' log-rank test keeps its level too; the paired t (`--paired`) does the
//! same over seeds whose outcomes go together across arms, and there resolves what Welch
//! cannot. A fixed-seed generator, 2000 trials
//! a cell: about ±1 % of Monte-Carlo error (one standard error 0.49 % at 95 %), so the bands
//! are about ±4 standard errors wide. `cargo test --test report_stats -- --nocapture` prints
//! the measured figures.

use kcac::report::stats::{self, Method, Verdict};
use kcac::report::survival::{self, Observation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Binomial, Distribution, Exp, Normal};

const TRIALS: usize = 2000;
const SEEDS: [usize; 3] = [3, 5, 10];

/// How per-seed values are drawn: an arm's true mean is `shift` above the base.
#[derive(Debug, Clone, Copy)]
enum Data {
    /// N(0.5 + shift, sd).
    Normal { sd: f64 },
    /// k/20 with k ~ Binomial(20, p), p ~ U(0.2 + shift, 0.6 + shift): mean 0.4 + shift.
    Bounded,
}

impl Data {
    fn draw(self, n: usize, shift: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
        match self {
            Data::Normal { sd } => {
                let d = Normal::new(0.5 + shift, sd).unwrap();
                (0..n).map(|_| d.sample(rng)).collect()
            }
            Data::Bounded => (0..n)
                .map(|_| {
                    let p: f64 = rng.random_range(0.2 + shift..0.6 + shift);
                    Binomial::new(20, p).unwrap().sample(rng) as f64 / 20.0
                })
                .collect(),
        }
    }

    fn mean(self, shift: f64) -> f64 {
        match self {
            Data::Normal { .. } => 0.5 + shift,
            Data::Bounded => 0.4 + shift,
        }
    }

    fn bounds(self, difference: bool) -> stats::Bounds {
        match (self, difference) {
            (Data::Normal { .. }, _) => None,
            (Data::Bounded, false) => stats::FRACTION,
            (Data::Bounded, true) => stats::FRACTION_DIFFERENCE,
        }
    }

    /// The per-seed standard deviation.
    fn sd(self) -> f64 {
        match self {
            Data::Normal { sd } => sd,
            // Var = Var(p) + E[p(1 − p)]/20 = 0.4²/12 + (0.4 − (0.4² + 0.4²/12))/20.
            Data::Bounded => {
                let var_p: f64 = 0.16 / 12.0;
                (var_p + (0.4 - (0.16 + var_p)) / 20.0).sqrt()
            }
        }
    }
}

const DATA: [(&str, Data); 2] = [
    ("normal", Data::Normal { sd: 0.1 }),
    ("bounded", Data::Bounded),
];

fn rng(tag: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(0x5eed_0000 + tag)
}

/// A rate over the trials, checked against a band, printed either way.
fn check(what: &str, hits: usize, lo: f64, hi: f64) -> f64 {
    let rate = hits as f64 / TRIALS as f64;
    println!("{what}: {:.1} %", 100.0 * rate);
    assert!(
        (lo..=hi).contains(&rate),
        "{what}: {:.1} % is outside [{:.0} %, {:.0} %]",
        100.0 * rate,
        100.0 * lo,
        100.0 * hi
    );
    rate
}

#[test]
fn a_means_t_interval_covers_the_truth() {
    for (tag, (name, data)) in DATA.iter().enumerate() {
        for n in SEEDS {
            let mut r = rng(tag as u64 * 100 + n as u64);
            let truth = data.mean(0.0);
            // All seeds equal gives no interval ("[no spread]"): counted as a miss.
            let covered = (0..TRIALS)
                .filter(|_| {
                    let ci = stats::mean_interval(&data.draw(n, 0.0, &mut r), data.bounds(false))
                        .unwrap();
                    ci.has_width() && ci.lo <= truth && truth <= ci.hi
                })
                .count();
            check(
                &format!("mean, {name}, n = {n}: coverage"),
                covered,
                0.93,
                0.97,
            );
        }
    }
}

#[test]
fn welchs_interval_of_a_difference_covers_the_truth() {
    // Unequal spreads and a true difference of 0.1: arm a N(0.6, 0.1) against b N(0.5,
    // 0.2); bounded: rates U(0.3, 0.7) against U(0.2, 0.6).
    for n in SEEDS {
        let mut r = rng(1000 + n as u64);
        let (a, b) = (Data::Normal { sd: 0.1 }, Data::Normal { sd: 0.2 });
        let covered = (0..TRIALS)
            .filter(|_| {
                let d =
                    stats::welch(&a.draw(n, 0.1, &mut r), &b.draw(n, 0.0, &mut r), None).unwrap();
                d.ci.lo <= 0.1 && 0.1 <= d.ci.hi
            })
            .count();
        check(
            &format!("difference, normal, unequal spreads, n = {n}: coverage"),
            covered,
            0.93,
            0.97,
        );
        let data = Data::Bounded;
        let covered = (0..TRIALS)
            .filter(|_| {
                let d = stats::welch(
                    &data.draw(n, 0.1, &mut r),
                    &data.draw(n, 0.0, &mut r),
                    data.bounds(true),
                )
                .unwrap();
                d.ci.has_width() && d.ci.lo <= 0.1 && 0.1 <= d.ci.hi
            })
            .count();
        check(
            &format!("difference, bounded, n = {n}: coverage"),
            covered,
            0.93,
            0.97,
        );
    }
}

#[test]
fn identical_arms_are_rarely_called_different() {
    for (tag, (name, data)) in DATA.iter().enumerate() {
        for n in SEEDS {
            let mut r = rng(2000 + tag as u64 * 100 + n as u64);
            let called = (0..TRIALS)
                .filter(|_| {
                    let d = stats::welch(
                        &data.draw(n, 0.0, &mut r),
                        &data.draw(n, 0.0, &mut r),
                        data.bounds(true),
                    )
                    .unwrap();
                    Verdict::of_difference(&d, true) != Verdict::Inconclusive
                })
                .count();
            check(
                &format!("identical arms, {name}, n = {n}: called different"),
                called,
                0.0,
                0.06,
            );
        }
    }
}

#[test]
fn a_large_difference_is_found_and_the_power_line_is_honest() {
    // The power line's minimum detectable effect (pooled t: (t(0.975, 2n − 2) + t(0.8,
    // 2n − 2)) · sd · √(2/n)) at the true spread, and twice it. Welch's test, which the
    // verdicts use, spends some power on estimating two spreads: at the MDE it finds the
    // difference about 67 % of the time at 3 seeds, 77 % at 5 and 79 % at 10 (normal data),
    // which docs/running.md says. Bounded rates cannot shift past 0.4 (U(0.2 + s, 0.6 + s)
    // stays in [0, 1]); at 3 seeds their MDE (0.48) is beyond that, and 0.4 is found about
    // half of the time.
    for (tag, (name, data)) in DATA.iter().enumerate() {
        for n in SEEDS {
            let df = (2 * n - 2) as f64;
            let mde = (stats::t_quantile(0.975, df) + stats::t_quantile(0.8, df))
                * data.sd()
                * (2.0 / n as f64).sqrt();
            let mut r = rng(3000 + tag as u64 * 100 + n as u64);
            let mut found = |shift: f64| {
                (0..TRIALS)
                    .filter(|_| {
                        let d = stats::welch(
                            &data.draw(n, shift, &mut r),
                            &data.draw(n, 0.0, &mut r),
                            data.bounds(true),
                        )
                        .unwrap();
                        Verdict::of_difference(&d, true) == Verdict::Supported
                    })
                    .count()
            };
            let cap = match data {
                Data::Normal { .. } => f64::INFINITY,
                Data::Bounded => 0.4,
            };
            if mde <= cap {
                let (lo, hi) = if n == 3 { (0.60, 0.80) } else { (0.70, 0.86) };
                check(
                    &format!("{name}, n = {n}: power at the MDE {mde:.3}"),
                    found(mde),
                    lo,
                    hi,
                );
            }
            let large = (2.0 * mde).min(cap);
            let floor = if large == 2.0 * mde { 0.97 } else { 0.45 };
            check(
                &format!("{name}, n = {n}: power at {large:.3} (MDE {mde:.3})"),
                found(large),
                floor,
                1.0,
            );
        }
    }
}

/// Two arms that ran the same seeds, `shift` apart: what a seed does in both (its initial
/// weights, a shared first stage) and what differs per arm.
#[derive(Debug, Clone, Copy)]
enum Paired {
    /// Seed effect N(0, `seed_sd`), then each arm N(0.5 + e + shift, `arm_sd`).
    Normal { seed_sd: f64, arm_sd: f64 },
    /// Seed rate u ~ U(0.2, 0.6), each arm k/20 with k ~ Binomial(20, u + shift).
    Bounded,
}

impl Paired {
    fn draw(self, n: usize, shift: f64, r: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
        (0..n)
            .map(|_| match self {
                Paired::Normal { seed_sd, arm_sd } => {
                    let e = Normal::new(0.0, seed_sd).unwrap().sample(r);
                    let arm = Normal::new(0.0, arm_sd).unwrap();
                    (0.5 + e + shift + arm.sample(r), 0.5 + e + arm.sample(r))
                }
                Paired::Bounded => {
                    let u: f64 = r.random_range(0.2..0.6);
                    let k = |p: f64, r: &mut ChaCha8Rng| {
                        Binomial::new(20, p).unwrap().sample(r) as f64 / 20.0
                    };
                    (k(u + shift, r), k(u, r))
                }
            })
            .unzip()
    }

    fn bounds(self) -> stats::Bounds {
        match self {
            Paired::Normal { .. } => None,
            Paired::Bounded => stats::FRACTION_DIFFERENCE,
        }
    }
}

const PAIRED: [(&str, Paired); 2] = [
    (
        "normal",
        Paired::Normal {
            seed_sd: 0.2,
            arm_sd: 0.05,
        },
    ),
    ("bounded", Paired::Bounded),
];

#[test]
fn the_paired_interval_covers_the_truth_and_keeps_its_level() {
    for (tag, (name, data)) in PAIRED.iter().enumerate() {
        for n in SEEDS {
            let mut r = rng(6000 + tag as u64 * 100 + n as u64);
            // Every seed's difference the same gives no interval: counted as a miss.
            let covered = (0..TRIALS)
                .filter(|_| {
                    let (a, b) = data.draw(n, 0.1, &mut r);
                    let d = stats::paired(&a, &b, data.bounds()).unwrap();
                    d.ci.has_width() && d.ci.lo <= 0.1 && 0.1 <= d.ci.hi
                })
                .count();
            check(
                &format!("paired difference, {name}, n = {n}: coverage"),
                covered,
                0.93,
                0.97,
            );
            let called = (0..TRIALS)
                .filter(|_| {
                    let (a, b) = data.draw(n, 0.0, &mut r);
                    let d = stats::paired(&a, &b, data.bounds()).unwrap();
                    Verdict::of_difference(&d, true) != Verdict::Inconclusive
                })
                .count();
            check(
                &format!("paired, identical arms, {name}, n = {n}: called different"),
                called,
                0.0,
                0.06,
            );
        }
    }
}

#[test]
fn pairing_resolves_what_welch_cannot_when_seeds_go_together() {
    // A seed effect four times the arms' own noise (a shared first stage): at 5 seeds a
    // difference of 0.15 is all but invisible to Welch and plain to the paired test, and the
    // paired power line is honest about it.
    let data = PAIRED[0].1;
    let n = 5;
    let mut r = rng(6500);
    let (mut welch, mut paired) = (0, 0);
    let mut mde = Vec::new();
    for _ in 0..TRIALS {
        let (a, b) = data.draw(n, 0.15, &mut r);
        let supported =
            |d: stats::MeanDifference| Verdict::of_difference(&d, true) == Verdict::Supported;
        welch += usize::from(supported(stats::welch(&a, &b, None).unwrap()));
        paired += usize::from(supported(stats::paired(&a, &b, None).unwrap()));
        mde.push(stats::paired_power(&a, &b).unwrap().mde);
    }
    check("shift 0.15, n = 5: found by Welch", welch, 0.0, 0.3);
    check("shift 0.15, n = 5: found paired", paired, 0.85, 1.0);
    // The line's MDE at the true spread of the differences (0.05 √2): about 0.12.
    let sd = 0.05 * 2f64.sqrt();
    let truth = (stats::t_quantile(0.975, 4.0) + stats::t_quantile(0.8, 4.0)) * sd / 5f64.sqrt();
    let found = (0..TRIALS)
        .filter(|_| {
            let (a, b) = data.draw(n, truth, &mut r);
            Verdict::of_difference(&stats::paired(&a, &b, None).unwrap(), true)
                == Verdict::Supported
        })
        .count();
    check(
        &format!("paired, n = 5: power at the MDE {truth:.3}"),
        found,
        0.70,
        0.86,
    );
    mde.sort_by(f64::total_cmp);
    let median = mde[TRIALS / 2];
    println!("paired MDE, n = 5: median of the lines {median:.3}, at the true spread {truth:.3}");
    assert!((median / truth - 1.0).abs() < 0.15, "{median} vs {truth}");
}

/// Times to an event ~ Exp(rate), censored at `follow_up`.
fn times(n: usize, rate: f64, follow_up: f64, r: &mut ChaCha8Rng) -> Vec<Observation> {
    let d = Exp::new(rate).unwrap();
    (0..n)
        .map(|_| {
            let t: f64 = d.sample(r);
            if t <= follow_up {
                Observation {
                    time: t,
                    event: true,
                }
            } else {
                Observation {
                    time: follow_up,
                    event: false,
                }
            }
        })
        .collect()
}

#[test]
fn the_log_rank_test_keeps_its_level_and_finds_large_differences() {
    // Rate 1, follow-up 1.5: about 22 % of the seeds censored.
    for n in SEEDS {
        let mut r = rng(4000 + n as u64);
        let called = (0..TRIALS)
            .filter(|_| {
                let (a, b) = (times(n, 1.0, 1.5, &mut r), times(n, 1.0, 1.5, &mut r));
                survival::log_rank(&a, &b).is_some_and(|t| t.p < stats::ALPHA)
            })
            .count();
        check(
            &format!("log-rank, identical arms, n = {n}: called different"),
            called,
            0.0,
            0.06,
        );
    }
    // Hazard ratio 8 at 5 seeds, 4 at 10 (3 seeds can never reach 5 % exactly).
    for (n, ratio, floor) in [(5, 8.0, 0.5), (10, 4.0, 0.6)] {
        let mut r = rng(4100 + n as u64);
        let found = (0..TRIALS)
            .filter(|_| {
                let (a, b) = (times(n, ratio, 1.5, &mut r), times(n, 1.0, 1.5, &mut r));
                survival::log_rank(&a, &b).is_some_and(|t| t.p < stats::ALPHA && t.sooner() > 0.0)
            })
            .count();
        check(
            &format!("log-rank, hazard ratio {ratio}, n = {n}: found"),
            found,
            floor,
            1.0,
        );
    }
}

#[test]
fn the_kaplan_meier_median_interval_at_ten_seeds() {
    // Exp(1), median ln 2, follow-up 3 (5 % censored): Brookmeyer–Crowley on the log(−log)
    // band. Discrete (the ends are event times), so only roughly 95 %.
    let truth = std::f64::consts::LN_2;
    let mut r = rng(5000);
    let covered = (0..TRIALS)
        .filter(|_| {
            let km = survival::kaplan_meier(&times(10, 1.0, 3.0, &mut r)).unwrap();
            km.lo.is_some_and(|lo| lo <= truth) && km.hi.is_none_or(|hi| truth <= hi)
        })
        .count();
    check("Kaplan–Meier median, n = 10: coverage", covered, 0.90, 0.99);
}

#[test]
fn no_nan_reaches_a_figure() {
    // Degenerate inputs give a stated point or nothing, never NaN.
    for xs in [&[][..], &[0.5], &[0.5, 0.5], &[0.0, 1.0]] {
        if let Some(ci) = stats::mean_interval(xs, stats::FRACTION) {
            assert!(ci.lo.is_finite() && ci.hi.is_finite(), "{xs:?}: {ci:?}");
        }
        for ys in [&[][..], &[0.5], &[0.5, 0.5], &[1.0, 1.0, 1.0]] {
            if let Some(d) = stats::welch(xs, ys, stats::FRACTION_DIFFERENCE) {
                assert!(d.ci.lo.is_finite() && d.ci.hi.is_finite(), "{xs:?} {ys:?}");
                assert!(d.p.is_none_or(|p| (0.0..=1.0).contains(&p)), "{d:?}");
                if d.ci.method == Method::Single {
                    assert_eq!(Verdict::of_difference(&d, true), Verdict::Inconclusive);
                }
            }
            if let Some(p) = stats::power(xs, ys) {
                assert!(p.mde.is_finite(), "{p:?}");
            }
            if let Some(d) = stats::paired(xs, ys, stats::FRACTION_DIFFERENCE) {
                assert!(d.ci.lo.is_finite() && d.ci.hi.is_finite(), "{xs:?} {ys:?}");
                assert!(d.p.is_none_or(|p| (0.0..=1.0).contains(&p)), "{d:?}");
            }
            if let Some(p) = stats::paired_power(xs, ys) {
                assert!(p.mde.is_finite(), "{p:?}");
            }
        }
    }
}
