//! The paper's G: chains of candidate sub-tasks that end in a target, ranked by the
//! pre-training the rules would give them.
//!
//! A chain `c_1 → … → c_k → target` (k ≥ 1, at most `max_stages` stages in all, no task twice)
//! is valid when similarity to the target rises strictly at every step:
//! sim(c_1, T) < sim(c_2, T) < … < sim(c_k, T) < sim(T, T) = 1. Each chain's schedule is what
//! M gives it with the rules: stage c_i lasts the `after N episodes` of the arm holding
//! sim(c_i, c_{i+1}). Chains rank by total pre-training episodes (fewest first); ties go to the
//! higher similarity of the last transition (c_k → T), then to fewer stages, then to
//! declaration order.
//!
//! Search: candidates are sorted by similarity to the target, so a valid chain is an
//! increasing run through that order and only higher candidates are tried after each one.
//! A branch is cut when its episodes so far plus the shortest arm (the step into the target
//! is still to come) already exceed the worst of the `top` chains kept.

use super::similarity::{Metric, TaskVectors};
use crate::check::model::Rules;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::fmt;

/// Similarities to the target closer than this are equal (no rise).
const RISE_EPSILON: f64 = 1e-12;

#[derive(Debug, Clone)]
pub struct GenerateRequest<'a> {
    pub target: &'a str,
    /// Candidate sub-tasks (order does not matter); the target is skipped if listed.
    pub candidates: Vec<String>,
    pub rules: &'a Rules,
    /// Stages in a chain, the target included (≥ 2).
    pub max_stages: usize,
    /// How many of the best chains to keep (≥ 1).
    pub top: usize,
}

/// One ranked chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The stages' tasks; the last is the target.
    pub tasks: Vec<String>,
    /// sim(task_i, target) for every pre-training stage.
    pub to_target: Vec<f64>,
    /// sim(task_i, task_{i+1}) for every transition (what the rules read).
    pub steps: Vec<f64>,
    /// The rule arm (index) fired at each transition.
    pub arms: Vec<usize>,
    /// Episodes of each pre-training stage.
    pub episodes: Vec<u32>,
    pub total: u64,
}

impl Chain {
    fn final_similarity(&self) -> f64 {
        *self
            .steps
            .last()
            .expect("a chain has at least one transition")
    }
}

/// Why a candidate cannot start or sit in any chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    pub task: String,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// Best first, at most `top`.
    pub chains: Vec<Chain>,
    /// Valid chains met during the search (those cut early are not counted).
    pub chains_seen: u64,
    /// Branches cut because they could no longer rank in the top.
    pub pruned: u64,
    /// Candidates left out, with the reason.
    pub rejected: Vec<Rejection>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum GenerateError {
    UnknownTask(String),
    BadRequest(String),
    /// No chain is valid; one reason per candidate.
    NoChain {
        target: String,
        reasons: Vec<Rejection>,
    },
}

impl fmt::Display for GenerateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GenerateError::UnknownTask(t) => write!(f, "no task `{t}` is declared"),
            GenerateError::BadRequest(m) => f.write_str(m),
            GenerateError::NoChain { target, reasons } => {
                write!(f, "no valid chain ends in `{target}`")?;
                if reasons.is_empty() {
                    write!(f, ": there are no candidate sub-tasks")?;
                }
                for r in reasons {
                    write!(f, "\n  {}: {}", r.task, r.reason)?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for GenerateError {}

struct Search<'a> {
    tv: &'a TaskVectors,
    metric: Metric,
    rules: &'a Rules,
    target: usize,
    /// Candidate task indices sorted by similarity to the target (ascending).
    order: Vec<usize>,
    to_target: Vec<f64>,
    max_pre: usize,
    top: usize,
    min_after: u64,
    /// The best chains so far; the top of the heap is the worst of them.
    best: BinaryHeap<Ranked>,
    seen: u64,
    pruned: u64,
}

/// Arm index and episodes of the transition a → b, or None when the arm gives no length.
fn step(
    tv: &TaskVectors,
    metric: Metric,
    rules: &Rules,
    a: usize,
    b: usize,
) -> (f64, Option<(usize, u32)>) {
    let s = tv.sim(metric, a, b);
    let fired = rules
        .arm_for(s)
        .and_then(|arm| rules.arms[arm].after_episodes.map(|n| (arm, n)));
    (s, fired)
}

impl Search<'_> {
    fn worst_total(&self) -> Option<u64> {
        if self.best.len() < self.top {
            None
        } else {
            self.best.peek().map(|r| r.chain.total)
        }
    }

    /// Depth-first over increasing runs; `path` holds positions in `order`.
    fn extend(&mut self, path: &mut Vec<usize>, cost: u64, steps: &mut Vec<(f64, usize, u32)>) {
        let last_pos = *path.last().expect("extend is called with a non-empty path");
        let last = self.order[last_pos];
        // Close the chain into the target.
        let (s, fired) = step(self.tv, self.metric, self.rules, last, self.target);
        if let Some((arm, n)) = fired {
            steps.push((s, arm, n));
            self.offer(path, cost + u64::from(n), steps);
            steps.pop();
        }
        if path.len() >= self.max_pre {
            return;
        }
        for next_pos in last_pos + 1..self.order.len() {
            if self.to_target[next_pos] <= self.to_target[last_pos] + RISE_EPSILON {
                continue;
            }
            let next = self.order[next_pos];
            let (s, fired) = step(self.tv, self.metric, self.rules, last, next);
            let Some((arm, n)) = fired else { continue };
            let cost2 = cost + u64::from(n);
            if let Some(worst) = self.worst_total() {
                // The step into the target still costs at least the shortest arm.
                if cost2 + self.min_after > worst {
                    self.pruned += 1;
                    continue;
                }
            }
            path.push(next_pos);
            steps.push((s, arm, n));
            self.extend(path, cost2, steps);
            steps.pop();
            path.pop();
        }
    }

    fn offer(&mut self, path: &[usize], total: u64, steps: &[(f64, usize, u32)]) {
        self.seen += 1;
        if let Some(worst) = self.worst_total() {
            if total > worst {
                return;
            }
        }
        let tasks_idx: Vec<usize> = path.iter().map(|&p| self.order[p]).collect();
        let mut tasks: Vec<String> = tasks_idx
            .iter()
            .map(|&i| self.tv.tasks[i].clone())
            .collect();
        tasks.push(self.tv.tasks[self.target].clone());
        let chain = Chain {
            tasks,
            to_target: path.iter().map(|&p| self.to_target[p]).collect(),
            steps: steps.iter().map(|s| s.0).collect(),
            arms: steps.iter().map(|s| s.1).collect(),
            episodes: steps.iter().map(|s| s.2).collect(),
            total,
        };
        self.best.push(Ranked {
            chain,
            key: tasks_idx,
        });
        if self.best.len() > self.top {
            self.best.pop();
        }
    }
}

/// A kept chain, ordered by [`rank`] (greater = worse).
struct Ranked {
    chain: Chain,
    /// Declaration indices of its tasks, for the last tie-break.
    key: Vec<usize>,
}

impl PartialEq for Ranked {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> Ordering {
        rank(&self.chain, &self.key, &other.chain, &other.key)
    }
}

/// Order of two chains: fewer episodes, then a more similar last step, then fewer stages,
/// then earlier-declared tasks.
fn rank(a: &Chain, ak: &[usize], b: &Chain, bk: &[usize]) -> Ordering {
    a.total
        .cmp(&b.total)
        .then_with(|| b.final_similarity().total_cmp(&a.final_similarity()))
        .then_with(|| a.tasks.len().cmp(&b.tasks.len()))
        .then_with(|| ak.cmp(bk))
}

/// Enumerate, filter and rank chains for `req.target` (the paper's G).
pub fn generate(tv: &TaskVectors, req: &GenerateRequest<'_>) -> Result<Generated, GenerateError> {
    let target = tv
        .index(req.target)
        .ok_or_else(|| GenerateError::UnknownTask(req.target.to_string()))?;
    if req.max_stages < 2 {
        return Err(GenerateError::BadRequest(format!(
            "at most {} stage(s) leaves no room for a sub-task before the target (need at least 2)",
            req.max_stages
        )));
    }
    if req.top == 0 {
        return Err(GenerateError::BadRequest(
            "asked for the top 0 chains".into(),
        ));
    }
    let metric = req.rules.metric;
    let mut rejected = Vec::new();
    let mut cands: Vec<(usize, f64)> = Vec::new();
    for name in &req.candidates {
        let i = tv
            .index(name)
            .ok_or_else(|| GenerateError::UnknownTask(name.clone()))?;
        if i == target || cands.iter().any(|(c, _)| *c == i) {
            continue;
        }
        let s = tv.sim(metric, i, target);
        let self_sim = tv.sim(metric, target, target);
        if s + RISE_EPSILON >= self_sim {
            rejected.push(Rejection {
                task: name.clone(),
                reason: format!(
                    "the step {name} → {} does not raise similarity to the target ({s:.3} → {self_sim:.3}): \
                     its reward uses the same components as the target's",
                    req.target
                ),
            });
            continue;
        }
        let (s_step, fired) = step(tv, metric, req.rules, i, target);
        if fired.is_none() {
            // It may still precede another candidate; note it only if it cannot close a chain.
            let arm = req.rules.arm_for(s_step);
            let why = match arm {
                None => format!(
                    "no arm of rules `{}` holds similarity {s_step:.3}",
                    req.rules.name
                ),
                Some(a) => format!(
                    "the arm `{}` gives no `after N episodes`",
                    req.rules.arms[a].text
                ),
            };
            rejected.push(Rejection {
                task: name.clone(),
                reason: format!("cannot be timed before {}: {why}", req.target),
            });
        }
        cands.push((i, s));
    }
    // Ascending similarity to the target; ties keep declaration order.
    cands.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let mut search = Search {
        tv,
        metric,
        rules: req.rules,
        target,
        order: cands.iter().map(|c| c.0).collect(),
        to_target: cands.iter().map(|c| c.1).collect(),
        max_pre: req.max_stages - 1,
        top: req.top,
        min_after: u64::from(req.rules.min_after().unwrap_or(0)),
        best: BinaryHeap::new(),
        seen: 0,
        pruned: 0,
    };
    for start in 0..search.order.len() {
        let mut path = vec![start];
        let mut steps = Vec::new();
        search.extend(&mut path, 0, &mut steps);
    }
    if search.best.is_empty() {
        return Err(GenerateError::NoChain {
            target: req.target.to_string(),
            reasons: rejected,
        });
    }
    Ok(Generated {
        chains: search
            .best
            .into_sorted_vec()
            .into_iter()
            .map(|r| r.chain)
            .collect(),
        chains_seen: search.seen,
        pruned: search.pruned,
        rejected,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::test_support::paper_rules;

    fn vectors(rows: &[(&str, &[u8])]) -> TaskVectors {
        let n = rows[0].1.len();
        TaskVectors::from_vectors(
            (0..n).map(|i| format!("c{i}")).collect(),
            rows.iter().map(|r| r.0.to_string()).collect(),
            rows.iter().map(|r| r.1.to_vec()).collect(),
            rows.iter()
                .map(|r| r.1.iter().map(|&x| f64::from(x)).collect())
                .collect(),
        )
    }

    fn paper() -> TaskVectors {
        vectors(&[
            ("grasp", &[1, 1, 0, 1, 0, 1, 0, 0]),
            ("pick", &[1, 0, 1, 1, 1, 0, 0, 0]),
            ("stack", &[1, 0, 1, 1, 1, 0, 1, 1]),
        ])
    }

    fn req<'a>(rules: &'a Rules, from: &[&str], max_stages: usize) -> GenerateRequest<'a> {
        GenerateRequest {
            target: "stack",
            candidates: from.iter().map(|s| s.to_string()).collect(),
            rules,
            max_stages,
            top: 10,
        }
    }

    #[test]
    fn paper_chains_ranked_by_pretraining() {
        let rules = paper_rules();
        let g = generate(&paper(), &req(&rules, &["pick", "grasp"], 3)).unwrap();
        let got: Vec<(Vec<String>, Vec<u32>, u64)> = g
            .chains
            .iter()
            .map(|c| (c.tasks.clone(), c.episodes.clone(), c.total))
            .collect();
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(
            got,
            vec![
                (s(&["grasp", "stack"]), vec![60], 60),
                (s(&["pick", "stack"]), vec![1200], 1200),
                (s(&["grasp", "pick", "stack"]), vec![300, 1200], 1500),
            ]
        );
        assert_eq!(g.chains_seen, 3);
        // At most 2 stages: no 3-stage chain.
        let g2 = generate(&paper(), &req(&rules, &["pick", "grasp"], 2)).unwrap();
        assert_eq!(g2.chains.len(), 2);
    }

    #[test]
    fn a_chain_never_lowers_similarity_to_the_target() {
        let rules = paper_rules();
        // b is less similar to t than a, so only a→t, b→t and b→a→t are valid.
        let tv = vectors(&[
            ("a", &[1, 1, 1, 0]),
            ("b", &[1, 0, 0, 1]),
            ("stack", &[1, 1, 1, 1]),
        ]);
        let g = generate(&tv, &req(&rules, &["a", "b"], 4)).unwrap();
        for c in &g.chains {
            assert!(c.to_target.windows(2).all(|w| w[0] < w[1]), "{:?}", c.tasks);
        }
        assert_eq!(g.chains.len(), 3);
        assert!(g.chains.iter().any(|c| c.tasks == ["b", "a", "stack"]));
    }

    #[test]
    fn ties_prefer_the_more_similar_last_step() {
        let rules = paper_rules();
        // x and y both fall in the low arm (60 episodes) but y is closer to the target.
        let tv = vectors(&[
            ("x", &[1, 0, 0, 0, 0, 1]),
            ("y", &[1, 0, 0, 0, 0, 0]),
            ("stack", &[1, 1, 1, 1, 1, 0]),
        ]);
        let g = generate(&tv, &req(&rules, &["x", "y"], 2)).unwrap();
        assert_eq!(g.chains[0].tasks, ["y", "stack"]);
        assert_eq!(g.chains[0].total, g.chains[1].total);
    }

    #[test]
    fn no_chain_says_why() {
        let rules = paper_rules();
        let tv = vectors(&[("clone", &[1, 1, 0]), ("stack", &[1, 1, 0])]);
        let err = generate(&tv, &req(&rules, &["clone", "stack"], 3)).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("no valid chain ends in `stack`"), "{text}");
        assert!(
            text.contains("clone → stack does not raise similarity"),
            "{text}"
        );
        assert!(matches!(
            generate(&tv, &req(&rules, &["nope"], 3)),
            Err(GenerateError::UnknownTask(_))
        ));
        assert!(matches!(
            generate(&tv, &req(&rules, &["clone"], 1)),
            Err(GenerateError::BadRequest(_))
        ));
    }

    /// Exhaustive search over all orderings gives the same top chains as the pruned one.
    #[test]
    fn pruning_keeps_the_best_chains() {
        let rules = paper_rules();
        let n = 8;
        let basis = 10;
        let mut rows: Vec<(String, Vec<u8>)> = Vec::new();
        let mut seed = 12345u64;
        for t in 0..n {
            let mut p = vec![0u8; basis];
            for bit in p.iter_mut() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *bit = u8::from((seed >> 33) % 3 != 0);
            }
            p[0] = 1;
            rows.push((format!("t{t}"), p));
        }
        rows.push(("stack".into(), vec![1; basis]));
        let refs: Vec<(&str, &[u8])> = rows
            .iter()
            .map(|(n, p)| (n.as_str(), p.as_slice()))
            .collect();
        let tv = vectors(&refs);
        let names: Vec<String> = (0..n).map(|t| format!("t{t}")).collect();
        let all = generate(
            &tv,
            &GenerateRequest {
                target: "stack",
                candidates: names.clone(),
                rules: &rules,
                max_stages: 5,
                top: 100_000,
            },
        )
        .unwrap();
        let top3 = generate(
            &tv,
            &GenerateRequest {
                target: "stack",
                candidates: names,
                rules: &rules,
                max_stages: 5,
                top: 3,
            },
        )
        .unwrap();
        assert_eq!(all.chains[..3], top3.chains[..]);
        assert!(top3.pruned > 0);
        // Brute force agrees on the number of valid chains.
        let sims: Vec<f64> = (0..n).map(|i| tv.sim(Metric::Cosine, i, n)).collect();
        let mut count = 0u64;
        for mask in 1u32..(1 << n) {
            if mask.count_ones() > 4 {
                continue;
            }
            let mut s: Vec<f64> = (0..n)
                .filter(|i| mask & (1 << i) != 0)
                .map(|i| sims[i])
                .collect();
            s.sort_by(f64::total_cmp);
            if s.windows(2).all(|w| w[0] < w[1]) && *s.last().unwrap() < 1.0 {
                count += 1;
            }
        }
        assert_eq!(all.chains_seen, count);
    }
}
