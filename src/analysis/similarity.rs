//! Presence vectors and task similarity (the paper's §4.2, Eq. 7).
//!
//! A task is represented by which components of the basis its reward uses. The basis is every
//! component that some task of the compilation uses, in declaration order. A component is
//! *present* in a task when some branch of the reward (one choice at every `when` gate) gives
//! it a non-zero total weight; so `1 a - 1 a` does not count, and a component that only
//! appears under one arm of a gate does.

use crate::reward::RewardItem;

/// The similarity measures live in the shared vocabulary (rules name one).
pub use crate::vocab::SimilarityMetric as Metric;

/// More distinct branch totals than this for one component and the component is simply
/// counted as present (a reward would need dozens of nested gates to get here).
const MAX_BRANCH_TOTALS: usize = 64;

/// The distinct totals a component's weight can take over the branches of `items`
/// (sorted, deduplicated); `None` when there are too many to track.
fn branch_totals(items: &[RewardItem], component: &str) -> Option<Vec<f64>> {
    let mut totals = vec![0.0_f64];
    for item in items {
        let choices = match item {
            RewardItem::Term {
                weight,
                component: c,
            } => {
                if c == component {
                    vec![weight.value]
                } else {
                    continue;
                }
            }
            RewardItem::Gate {
                then, otherwise, ..
            } => {
                let mut both = branch_totals(then, component)?;
                both.extend(branch_totals(otherwise, component)?);
                dedup_sorted(&mut both);
                if both == [0.0] {
                    continue;
                }
                both
            }
        };
        let mut next = Vec::with_capacity(totals.len() * choices.len());
        for t in &totals {
            for c in &choices {
                next.push(t + c);
            }
        }
        dedup_sorted(&mut next);
        if next.len() > MAX_BRANCH_TOTALS {
            return None;
        }
        totals = next;
    }
    Some(totals)
}

fn dedup_sorted(v: &mut Vec<f64>) {
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| a == b);
}

/// The largest |total weight| the reward gives `component` in any branch (0 = absent).
pub fn component_weight(items: &[RewardItem], component: &str) -> f64 {
    match branch_totals(items, component) {
        Some(totals) => totals.iter().fold(0.0_f64, |m, t| m.max(t.abs())),
        // Too many branches to enumerate: use the largest single |weight| written.
        None => max_written_weight(items, component),
    }
}

fn max_written_weight(items: &[RewardItem], component: &str) -> f64 {
    items.iter().fold(0.0_f64, |m, item| match item {
        RewardItem::Term {
            weight,
            component: c,
        } if c == component => m.max(weight.value.abs()),
        RewardItem::Term { .. } => m,
        RewardItem::Gate {
            then, otherwise, ..
        } => m
            .max(max_written_weight(then, component))
            .max(max_written_weight(otherwise, component)),
    })
}

/// Every component name a reward mentions (with any weight), in first-mention order.
pub fn mentioned_components(items: &[RewardItem], out: &mut Vec<String>) {
    for item in items {
        match item {
            RewardItem::Term { component, .. } => {
                if !out.iter().any(|c| c == component) {
                    out.push(component.clone());
                }
            }
            RewardItem::Gate {
                then, otherwise, ..
            } => {
                mentioned_components(then, out);
                mentioned_components(otherwise, out);
            }
        }
    }
}

/// The basis: the declared components (in declaration order) that some reward mentions.
pub fn basis<'a>(
    declared: &[String],
    rewards: impl IntoIterator<Item = &'a [RewardItem]>,
) -> Vec<String> {
    let mut used = Vec::new();
    for reward in rewards {
        mentioned_components(reward, &mut used);
    }
    let used: std::collections::HashSet<&str> = used.iter().map(String::as_str).collect();
    declared
        .iter()
        .filter(|c| used.contains(c.as_str()))
        .cloned()
        .collect()
}

/// |weight| per basis component (0 where absent).
pub fn weight_vector(items: &[RewardItem], basis: &[String]) -> Vec<f64> {
    basis.iter().map(|c| component_weight(items, c)).collect()
}

/// The binary presence vector over `basis`.
pub fn presence(items: &[RewardItem], basis: &[String]) -> Vec<u8> {
    weight_vector(items, basis)
        .into_iter()
        .map(|w| u8::from(w != 0.0))
        .collect()
}

/// Presence and weight vectors of a set of tasks over one basis, and the similarity of any
/// pair under a metric. Pairs are computed on demand (`sim`) or all at once (`matrix`).
#[derive(Debug, Clone)]
pub struct TaskVectors {
    pub basis: Vec<String>,
    pub tasks: Vec<String>,
    pub presence: Vec<Vec<u8>>,
    pub weights: Vec<Vec<f64>>,
    bits: Vec<Vec<u64>>,
    counts: Vec<u32>,
    norms: Vec<f64>,
}

impl TaskVectors {
    /// `tasks`: (name, reward) in declaration order.
    pub fn new<'a>(
        basis: Vec<String>,
        tasks: impl IntoIterator<Item = (&'a str, &'a [RewardItem])>,
    ) -> TaskVectors {
        let (mut names, mut presence, mut weights) = (Vec::new(), Vec::new(), Vec::new());
        for (name, reward) in tasks {
            let w = weight_vector(reward, &basis);
            presence.push(w.iter().map(|w| u8::from(*w != 0.0)).collect());
            names.push(name.to_string());
            weights.push(w);
        }
        TaskVectors::from_vectors(basis, names, presence, weights)
    }

    /// From vectors already computed (e.g. read from a plan).
    pub fn from_vectors(
        basis: Vec<String>,
        tasks: Vec<String>,
        presence: Vec<Vec<u8>>,
        weights: Vec<Vec<f64>>,
    ) -> TaskVectors {
        let words = basis.len().div_ceil(64);
        let mut tv = TaskVectors {
            basis,
            tasks: Vec::new(),
            presence: Vec::new(),
            weights: Vec::new(),
            bits: Vec::new(),
            counts: Vec::new(),
            norms: Vec::new(),
        };
        for ((name, p), w) in tasks.into_iter().zip(presence).zip(weights) {
            tv.push(name, p, w, words);
        }
        tv
    }

    fn push(&mut self, name: String, presence: Vec<u8>, weights: Vec<f64>, words: usize) {
        let mut bits = vec![0u64; words];
        for (i, p) in presence.iter().enumerate() {
            if *p != 0 {
                bits[i / 64] |= 1 << (i % 64);
            }
        }
        self.counts.push(bits.iter().map(|w| w.count_ones()).sum());
        self.norms
            .push(weights.iter().map(|w| w * w).sum::<f64>().sqrt());
        self.bits.push(bits);
        self.tasks.push(name);
        self.presence.push(presence);
        self.weights.push(weights);
    }

    pub fn len(&self) -> usize {
        self.tasks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tasks.is_empty()
    }

    pub fn index(&self, task: &str) -> Option<usize> {
        self.tasks.iter().position(|t| t == task)
    }

    /// Similarity of tasks `a` and `b` (indices). A task without any present component has
    /// similarity 0 with everything, itself included.
    pub fn sim(&self, metric: Metric, a: usize, b: usize) -> f64 {
        let shared: u32 = self.bits[a]
            .iter()
            .zip(&self.bits[b])
            .map(|(x, y)| (x & y).count_ones())
            .sum();
        let (na, nb) = (self.counts[a], self.counts[b]);
        match metric {
            Metric::Cosine => {
                if na == 0 || nb == 0 {
                    0.0
                } else {
                    // sqrt of the integer product: exact for perfect squares, so 9 shared of
                    // 20 and 20 gives exactly the double nearest 0.45.
                    f64::from(shared) / ((u64::from(na) * u64::from(nb)) as f64).sqrt()
                }
            }
            Metric::Jaccard => {
                let union = na + nb - shared;
                if union == 0 {
                    0.0
                } else {
                    f64::from(shared) / f64::from(union)
                }
            }
            Metric::WeightedCosine => {
                let (wa, wb) = (&self.weights[a], &self.weights[b]);
                if self.norms[a] == 0.0 || self.norms[b] == 0.0 {
                    0.0
                } else if a == b || wa == wb {
                    1.0
                } else {
                    let dot: f64 = wa.iter().zip(wb).map(|(x, y)| x * y).sum();
                    (dot / (self.norms[a] * self.norms[b])).clamp(0.0, 1.0)
                }
            }
        }
    }

    /// The full symmetric matrix, rows and columns in task order.
    pub fn matrix(&self, metric: Metric) -> Vec<Vec<f64>> {
        let n = self.len();
        let mut m = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in i..n {
                let s = self.sim(metric, i, j);
                m[i][j] = s;
                m[j][i] = s;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::Num;
    use crate::reward::Expr;

    fn term(w: &str, c: &str) -> RewardItem {
        RewardItem::Term {
            weight: Num::parse(w).unwrap(),
            component: c.into(),
        }
    }

    fn gate(then: Vec<RewardItem>, otherwise: Vec<RewardItem>) -> RewardItem {
        RewardItem::Gate {
            when: Expr::Num {
                value: Num::parse("1").unwrap(),
            },
            then,
            otherwise,
        }
    }

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// The paper's three tasks over Eq. (6)'s basis.
    fn paper() -> TaskVectors {
        let declared = names(&[
            "end", "move", "vert", "goal1", "goal2", "dist", "hori", "vel",
        ]);
        let grasp = vec![
            term("-750", "end"),
            term("-250", "move"),
            term("0.5", "goal1"),
            term("1", "dist"),
        ];
        let pick = vec![
            term("-750", "end"),
            term("-250", "vert"),
            term("0.5", "goal1"),
            term("1", "goal2"),
        ];
        let stack = vec![
            term("-750", "end"),
            term("-250", "vert"),
            term("-125", "hori"),
            term("0.5", "goal1"),
            term("1", "goal2"),
            term("0.005", "vel"),
        ];
        let rewards = [grasp, pick, stack];
        let b = basis(&declared, rewards.iter().map(Vec::as_slice));
        TaskVectors::new(
            b,
            ["grasp", "pick", "stack"]
                .into_iter()
                .zip(rewards.iter().map(Vec::as_slice)),
        )
    }

    #[test]
    fn paper_vectors_and_similarities() {
        let tv = paper();
        assert_eq!(tv.presence[0], vec![1, 1, 0, 1, 0, 1, 0, 0]);
        assert_eq!(tv.presence[1], vec![1, 0, 1, 1, 1, 0, 0, 0]);
        assert_eq!(tv.presence[2], vec![1, 0, 1, 1, 1, 0, 1, 1]);
        let m = tv.matrix(Metric::Cosine);
        assert_eq!(format!("{:.3}", m[0][2]), "0.408");
        assert_eq!(format!("{:.3}", m[0][1]), "0.500");
        assert_eq!(format!("{:.3}", m[1][2]), "0.816");
        assert_eq!(m[1][1], 1.0);
        assert_eq!(m[2][0], m[0][2]);
        // Jaccard: grasp∩pick = {end, goal1}, union 6.
        assert_eq!(tv.sim(Metric::Jaccard, 0, 1), 2.0 / 6.0);
    }

    #[test]
    fn boundary_cosines_are_the_decimal_doubles() {
        // 9 shared of 20 and 20 → 9/20; 13 of 20 and 20 → 13/20.
        for (shared, want) in [(9usize, 0.45), (13, 0.65)] {
            let n = 40 - shared;
            let basis: Vec<String> = (0..n).map(|i| format!("c{i}")).collect();
            let a: Vec<u8> = (0..n).map(|i| u8::from(i < 20)).collect();
            let b: Vec<u8> = (0..n).map(|i| u8::from(i >= 20 - shared)).collect();
            let w = |p: &Vec<u8>| p.iter().map(|x| f64::from(*x)).collect();
            let tv = TaskVectors::from_vectors(
                basis,
                names(&["a", "b"]),
                vec![a.clone(), b.clone()],
                vec![w(&a), w(&b)],
            );
            assert_eq!(tv.sim(Metric::Cosine, 0, 1), want);
        }
    }

    #[test]
    fn presence_follows_branches_and_cancellation() {
        let basis = names(&["a", "b", "c", "d"]);
        // a cancels in the only branch; b lives in one arm of a gate; c cancels across a gate
        // arm in one branch but not the other; d has weight 0.
        let reward = vec![
            term("1", "a"),
            term("-1", "a"),
            gate(vec![term("2", "b"), term("-1", "c")], vec![]),
            term("1", "c"),
            term("0", "d"),
        ];
        assert_eq!(presence(&reward, &basis), vec![0, 1, 1, 0]);
        assert_eq!(weight_vector(&reward, &basis), vec![0.0, 2.0, 1.0, 0.0]);
        // A negated gate is lowered to negated weights; presence does not care about sign.
        let neg = vec![gate(vec![term("-125", "a")], vec![term("-5", "b")])];
        assert_eq!(presence(&neg, &basis), vec![1, 1, 0, 0]);
    }

    #[test]
    fn basis_keeps_declaration_order_of_used_components() {
        let declared = names(&["z", "unused", "a", "m"]);
        let r1 = vec![term("1", "m"), term("1", "z")];
        let r2 = vec![gate(vec![term("1", "a")], vec![])];
        assert_eq!(
            basis(&declared, [r1.as_slice(), r2.as_slice()]),
            names(&["z", "a", "m"])
        );
    }

    #[test]
    fn empty_presence_has_zero_similarity() {
        let basis = names(&["a"]);
        let tv = TaskVectors::new(basis, [("e", &[][..]), ("f", &[term("1", "a")][..])]);
        for m in Metric::ALL {
            assert_eq!(tv.sim(m, 0, 0), 0.0);
            assert_eq!(tv.sim(m, 0, 1), 0.0);
            assert_eq!(tv.sim(m, 1, 1), 1.0);
        }
    }

    #[test]
    fn weighted_cosine_uses_magnitudes() {
        let basis = names(&["a", "b"]);
        let r1 = vec![term("-3", "a")];
        let r2 = vec![term("3", "a"), term("4", "b")];
        let tv = TaskVectors::new(basis, [("x", r1.as_slice()), ("y", r2.as_slice())]);
        assert!((tv.sim(Metric::WeightedCosine, 0, 1) - 0.6).abs() < 1e-15);
        assert_eq!(format!("{:.3}", tv.sim(Metric::Cosine, 0, 1)), "0.707");
    }
}
