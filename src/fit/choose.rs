//! Bands over similarity and the choice in each: per band, the observed values (length and
//! params set) ranked by the objective over their seeds, the best against the runner-up.

use super::read::{Observation, Sample};
use super::{Band, BandFit, Candidate, Comparison, Edge, Estimate, Evidence, FitError, Objective};
use super::{Transfer, BOUND_TOLERANCE};
use crate::num::Num;
use crate::report::{self, stats, Verdict};
use std::cmp::Ordering;

/// The shortest decimal (at least 2 places) strictly between `a` and `b`, near the middle.
pub fn between(a: f64, b: f64) -> Edge {
    let mid = (a + b) / 2.0;
    for places in 2..=15 {
        let text = trim(&format!("{mid:.places$}"));
        let v: f64 = text.parse().expect("a formatted number parses");
        if v > a + BOUND_TOLERANCE && v < b - BOUND_TOLERANCE {
            return Edge { value: v, text };
        }
    }
    Edge {
        value: mid,
        text: format!("{mid}"),
    }
}

/// `0.50` → `0.5`, `0.700` → `0.7` (a digit after the point is kept).
fn trim(text: &str) -> String {
    if !text.contains('.') {
        return text.to_string();
    }
    let t = text.trim_end_matches('0');
    if t.ends_with('.') {
        format!("{t}0")
    } else {
        t.to_string()
    }
}

/// `--edges`: each a number strictly inside (0, 1), increasing.
pub fn parse_edges(texts: &[String]) -> Result<Vec<Edge>, FitError> {
    let mut edges: Vec<Edge> = Vec::new();
    for t in texts {
        let n = Num::parse(t.trim())
            .ok_or_else(|| FitError::Usage(format!("--edges: `{t}` is not a number")))?;
        if !(n.value > 0.0 && n.value < 1.0) {
            return Err(FitError::Usage(format!(
                "--edges: {} is not strictly between 0 and 1 (the bands always start at 0 and \
                 end at 1)",
                n.text
            )));
        }
        if let Some(prev) = edges.last() {
            if n.value <= prev.value {
                return Err(FitError::Usage(format!(
                    "--edges must increase: {} after {}",
                    n.text, prev.text
                )));
            }
        }
        edges.push(Edge {
            value: n.value,
            text: n.text,
        });
    }
    Ok(edges)
}

/// The distinct similarities, ascending (values within the tolerance are one).
pub fn distinct_similarities(obs: &[Observation]) -> Vec<f64> {
    let mut sims: Vec<f64> = obs.iter().map(|o| o.similarity).collect();
    sims.sort_by(f64::total_cmp);
    sims.dedup_by(|b, a| (*b - *a).abs() <= BOUND_TOLERANCE);
    sims
}

/// Edges at the midpoints between consecutive observed similarities.
pub fn midpoint_edges(sims: &[f64]) -> Vec<Edge> {
    sims.windows(2).map(|w| between(w[0], w[1])).collect()
}

/// Band `k` of `edges`: [0, e1), [e1, e2), …, [e_last, 1].
fn in_band(edges: &[Edge], k: usize, s: f64) -> bool {
    let lo = if k == 0 { 0.0 } else { edges[k - 1].value };
    let above = k == 0 || s >= lo - BOUND_TOLERANCE;
    let below = k == edges.len() || s < edges[k].value - BOUND_TOLERANCE;
    above && below
}

/// The distance from band `k` to similarity `s` (0 inside it).
fn distance(edges: &[Edge], k: usize, s: f64) -> f64 {
    let lo = if k == 0 { 0.0 } else { edges[k - 1].value };
    let hi = if k == edges.len() {
        1.0
    } else {
        edges[k].value
    };
    if s < lo {
        lo - s
    } else if s > hi {
        s - hi
    } else {
        0.0
    }
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Better first: for `total_to_threshold` more seeds reaching the threshold, then fewer
/// episodes; for `auc` and `final` a higher mean. Ties: the shorter length, then the name.
fn rank(objective: Objective, a: &Candidate, b: &Candidate) -> Ordering {
    let ma = mean(&a.values);
    let mb = mean(&b.values);
    let by_objective = match objective {
        Objective::TotalToThreshold => {
            let fa = a.reached as f64 / a.values.len() as f64;
            let fb = b.reached as f64 / b.values.len() as f64;
            fb.total_cmp(&fa).then(ma.total_cmp(&mb))
        }
        Objective::Auc | Objective::Final => mb.total_cmp(&ma),
    };
    by_objective
        .then(a.after_episodes.cmp(&b.after_episodes))
        .then(a.next.cmp(&b.next))
}

fn estimate(values: &[f64]) -> Option<Estimate> {
    stats::bootstrap_mean(values).map(|i| Estimate {
        mean: i.estimate,
        lo: i.lo,
        hi: i.hi,
        n: i.n,
    })
}

/// The best against another value (the runner-up, or `--against`'s): is the difference's
/// interval clear of 0 in the best's favour (with the censoring rule of the report's claims for totals)?
pub(super) fn compare(objective: Objective, best: &Candidate, runner: &Candidate) -> Comparison {
    let d = match objective {
        Objective::TotalToThreshold => report::episodes_difference(
            &best.values,
            &runner.values,
            best.reached < best.values.len(),
            runner.reached < runner.values.len(),
        ),
        Objective::Auc | Objective::Final => report::difference(
            stats::bootstrap_diff(&best.values, &runner.values),
            true,
            best.values.len(),
            runner.values.len(),
        ),
    };
    Comparison {
        distinguishable: d.verdict == Verdict::Supported,
        relative: objective == Objective::TotalToThreshold,
        difference: d.ci.map(|i| Estimate {
            mean: i.estimate,
            lo: i.lo,
            hi: i.hi,
            n: i.n,
        }),
        note: d.note.map(str::to_string).or_else(|| {
            (d.verdict == Verdict::Contradicted)
                .then(|| "the runner-up's interval is better; see the ranking rule".to_string())
        }),
    }
}

/// Fit one band from its observations.
fn fit_band(objective: Objective, obs: &[&Observation]) -> Option<BandFit> {
    let mut cands: Vec<Candidate> = Vec::new();
    for o in obs {
        if o.samples.is_empty() {
            continue;
        }
        let pos = cands
            .iter()
            .position(|c| c.after_episodes == o.length && c.next == o.params);
        let c = match pos {
            Some(i) => &mut cands[i],
            None => {
                cands.push(Candidate {
                    after_episodes: o.length,
                    next: o.params.clone(),
                    points: Vec::new(),
                    seeds: Vec::new(),
                    values: Vec::new(),
                    reached: 0,
                    objective: None,
                });
                cands.last_mut().expect("just pushed")
            }
        };
        c.points.push(format!("{}: {}", o.sweep, o.point));
        for Sample {
            seed,
            value,
            reached,
        } in &o.samples
        {
            c.seeds.push(*seed);
            c.values.push(*value);
            c.reached += usize::from(*reached);
        }
    }
    if cands.is_empty() {
        return None;
    }
    for c in &mut cands {
        c.objective = estimate(&c.values);
    }
    cands.sort_by(|a, b| rank(objective, a, b));
    let comparison = cands.get(1).map(|r| compare(objective, &cands[0], r));
    let mut transfers: Vec<Transfer> = Vec::new();
    for o in obs {
        if !transfers
            .iter()
            .any(|t| t.sweep == o.sweep && t.from == o.from && t.to == o.to)
        {
            transfers.push(Transfer {
                sweep: o.sweep.clone(),
                from: o.from.clone(),
                to: o.to.clone(),
                similarity: o.similarity,
            });
        }
    }
    Some(BandFit {
        transfers,
        runs: cands.iter().map(|c| c.points.len()).sum(),
        seeds: cands.iter().map(|c| c.values.len()).sum(),
        candidates: cands,
        comparison,
    })
}

/// The bands of `edges` and the arm of each. A band without runs takes the arm of the
/// nearest band that has some.
pub fn bands(
    objective: Objective,
    obs: &[Observation],
    edges: &[Edge],
) -> Result<Vec<Band>, FitError> {
    let n = edges.len() + 1;
    let fits: Vec<Option<BandFit>> = (0..n)
        .map(|k| {
            let mine: Vec<&Observation> = obs
                .iter()
                .filter(|o| in_band(edges, k, o.similarity))
                .collect();
            fit_band(objective, &mine)
        })
        .collect();
    if fits.iter().all(Option::is_none) {
        return Err(FitError::Input {
            what: "no grid point has a seed with a result to fit".into(),
        });
    }
    let sims: Vec<f64> = obs
        .iter()
        .filter(|o| !o.samples.is_empty())
        .map(|o| o.similarity)
        .collect();
    let lo_of = |k: usize| {
        if k == 0 {
            Edge {
                value: 0.0,
                text: "0".into(),
            }
        } else {
            edges[k - 1].clone()
        }
    };
    let hi_of = |k: usize| {
        if k == edges.len() {
            Edge {
                value: 1.0,
                text: "1".into(),
            }
        } else {
            edges[k].clone()
        }
    };
    let mut out = Vec::new();
    for (k, f) in fits.iter().enumerate() {
        let (after, next, evidence) = match f {
            Some(fit) => (
                fit.candidates[0].after_episodes,
                fit.candidates[0].next.clone(),
                Evidence::Fitted(fit.clone()),
            ),
            None => {
                // The nearest band with runs: by the distance from this band to its nearest
                // observed similarity; ties go to the lower band.
                let nearest = (0..n)
                    .filter(|&j| fits[j].is_some())
                    .min_by(|&i, &j| {
                        let di = sims
                            .iter()
                            .filter(|&&s| in_band(edges, i, s))
                            .map(|&s| distance(edges, k, s))
                            .fold(f64::INFINITY, f64::min);
                        let dj = sims
                            .iter()
                            .filter(|&&s| in_band(edges, j, s))
                            .map(|&s| distance(edges, k, s))
                            .fold(f64::INFINITY, f64::min);
                        di.total_cmp(&dj).then(i.cmp(&j))
                    })
                    .expect("some band has runs");
                let fit = fits[nearest].as_ref().expect("filtered");
                (
                    fit.candidates[0].after_episodes,
                    fit.candidates[0].next.clone(),
                    Evidence::Borrowed { band: nearest },
                )
            }
        };
        out.push(Band {
            lo: lo_of(k),
            hi: hi_of(k),
            after_episodes: after,
            next,
            evidence,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    // 0.7071.. here is a similarity in the data, not 1/√2.
    #[allow(clippy::approx_constant)]
    fn edges_fall_strictly_between_the_similarities_in_few_digits() {
        assert_eq!(
            between(0.408_248_290_463_863, 0.816_496_580_927_726).text,
            "0.61"
        );
        assert_eq!(between(0.5, 0.7).text, "0.6");
        // Too close for 2 places: more are taken until the edge separates them.
        let e = between(0.7071, 0.7072);
        assert_eq!(e.text, "0.70715");
        assert!(e.value > 0.7071 && e.value < 0.7072);
        assert_eq!(trim("0.500"), "0.5");
        assert_eq!(trim("0.00"), "0.0");
    }

    #[test]
    fn edges_must_lie_inside_the_unit_interval_and_increase() {
        let ok = parse_edges(&["0.3".into(), "0.65".into()]).unwrap();
        assert_eq!(ok[1].text, "0.65");
        for bad in [&["0"][..], &["1"], &["0.5", "0.5"], &["0.6", "0.4"], &["x"]] {
            let texts: Vec<String> = bad.iter().map(|s| s.to_string()).collect();
            assert!(
                matches!(parse_edges(&texts), Err(FitError::Usage(_))),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn bands_are_half_open_with_the_last_closed() {
        let edges = parse_edges(&["0.5".into()]).unwrap();
        assert!(in_band(&edges, 0, 0.0) && in_band(&edges, 0, 0.49));
        assert!(!in_band(&edges, 0, 0.5) && in_band(&edges, 1, 0.5));
        assert!(in_band(&edges, 1, 1.0));
        assert_eq!(distance(&edges, 0, 0.7), 0.7 - 0.5);
        assert_eq!(distance(&edges, 1, 0.7), 0.0);
    }
}
