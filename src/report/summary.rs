//! The figures of a report: per seed and per curriculum, the paper's accounting of
//! pre-training episodes + target-stage episodes to the threshold = total, final success,
//! the area under the target stage's success curve and wall time.
//!
//! "The threshold" is reached at the first target-stage episode at which the fraction of the
//! last `window` episodes that were solved (success value above the target task's
//! `solved_above`) is at least `threshold`.

use super::read::{EpisodeRec, RunData, SeedData};

/// Mean and (population) standard deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanStd {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

impl MeanStd {
    pub fn of(xs: &[f64]) -> Option<MeanStd> {
        if xs.is_empty() {
            return None;
        }
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
        Some(MeanStd {
            mean,
            std: var.sqrt(),
            n: xs.len(),
        })
    }
}

/// One seed's accounting.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedSummary {
    pub seed: u64,
    /// Episodes of each stage before the target one.
    pub pre_episodes: Vec<u32>,
    /// Target-stage episodes so far.
    pub target_episodes: u32,
    /// The first target-stage episode at which the fraction of the last `window` episodes
    /// solved reached the threshold.
    pub to_threshold: Option<u32>,
    /// Episodes over all stages up to and including that one (pre-training included).
    pub total_to_threshold: Option<u32>,
    /// Episodes over all stages that the seed ran (the lower bound of the total to the
    /// threshold of a seed that never reached it).
    pub total_episodes: u32,
    /// Mean success over the last `window` target-stage episodes.
    pub final_success: Option<f64>,
    /// Mean success over all target-stage episodes: the area under the target stage's
    /// success curve, normalised by its length.
    pub auc: Option<f64>,
    /// Mean return over the same episodes (where curricula differ before any succeeds).
    pub final_return: Option<f64>,
    /// Mean success of the last evaluation round of the target stage.
    pub final_eval_success: Option<f64>,
    pub wall_s: f64,
    pub finished: bool,
}

/// A run directory's accounting over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct CurriculumSummary {
    pub label: String,
    pub target: String,
    /// The target stage's planned length in episodes (its cap, for a metric transition):
    /// AUC compares two runs like with like only when theirs are the same.
    pub target_max_episodes: u32,
    pub window: u32,
    /// The target task's "solved" threshold on an episode's success value.
    pub solved_above: f64,
    /// The fraction of the last `window` target-stage episodes solved that counts as
    /// reaching the threshold.
    pub threshold: f64,
    pub seeds: Vec<SeedSummary>,
    pub pre_episodes: Vec<Option<MeanStd>>,
    pub to_threshold: Option<MeanStd>,
    pub final_success: Option<MeanStd>,
    pub final_return: Option<MeanStd>,
    pub final_eval_success: Option<MeanStd>,
    pub wall_s: Option<MeanStd>,
}

impl CurriculumSummary {
    /// Seeds that reached the threshold.
    pub fn reached(&self) -> usize {
        self.seeds
            .iter()
            .filter(|s| s.to_threshold.is_some())
            .count()
    }
}

/// 1 for an episode whose success value is above `solved_above`, else 0.
pub fn solved(success: &[f64], solved_above: f64) -> Vec<f64> {
    success
        .iter()
        .map(|&v| if v > solved_above { 1.0 } else { 0.0 })
        .collect()
}

/// The target (last) stage's episodes of a seed, in order.
pub fn target_episodes(run: &RunData, seed: &SeedData) -> Vec<EpisodeRec> {
    let n = run.stages.len();
    seed.episodes
        .iter()
        .filter(|e| e.stage == n)
        .copied()
        .collect()
}

/// First 1-based index at which the mean of the last `window` values is >= `threshold`.
pub fn first_reaching(values: &[f64], window: usize, threshold: f64) -> Option<u32> {
    let w = window.max(1);
    if values.len() < w {
        return None;
    }
    let mut sum: f64 = values[..w].iter().sum();
    if sum / w as f64 >= threshold {
        return Some(w as u32);
    }
    for i in w..values.len() {
        sum += values[i] - values[i - w];
        if sum / w as f64 >= threshold {
            return Some(i as u32 + 1);
        }
    }
    None
}

/// A run's accounting: `window` episodes behind the moving means, `threshold` the fraction
/// of them solved that counts as reaching the threshold.
pub fn summarize(run: &RunData, label: &str, window: u32, threshold: f64) -> CurriculumSummary {
    let n = run.stages.len();
    let seeds: Vec<SeedSummary> = run
        .seeds
        .iter()
        .map(|s| {
            let pre_episodes: Vec<u32> = (1..n)
                .map(|k| s.episodes.iter().filter(|e| e.stage == k).count() as u32)
                .collect();
            let pre_total: u32 = pre_episodes.iter().sum();
            let episodes = target_episodes(run, s);
            let target: Vec<f64> = episodes.iter().map(|e| e.success).collect();
            let from = target.len().saturating_sub(window.max(1) as usize);
            let last = &target[from..];
            let last_returns: Vec<f64> =
                episodes[from..].iter().map(|e| e.episode_return).collect();
            let last_eval = s
                .evals
                .iter()
                .filter(|e| e.stage == n)
                .map(|e| e.eval)
                .max();
            let final_eval_success = last_eval.and_then(|round| {
                let xs: Vec<f64> = s
                    .evals
                    .iter()
                    .filter(|e| e.eval == round)
                    .map(|e| e.success)
                    .collect();
                MeanStd::of(&xs).map(|m| m.mean)
            });
            let to_threshold = first_reaching(
                &solved(&target, run.solved_above),
                window as usize,
                threshold,
            );
            SeedSummary {
                seed: s.seed,
                pre_episodes,
                target_episodes: target.len() as u32,
                to_threshold,
                total_to_threshold: to_threshold.map(|t| pre_total + t),
                total_episodes: pre_total + target.len() as u32,
                final_success: MeanStd::of(last).map(|m| m.mean),
                auc: MeanStd::of(&target).map(|m| m.mean),
                final_return: MeanStd::of(&last_returns).map(|m| m.mean),
                final_eval_success,
                wall_s: s.wall_s,
                finished: s.finished,
            }
        })
        .collect();
    let collect = |f: &dyn Fn(&SeedSummary) -> Option<f64>| -> Option<MeanStd> {
        MeanStd::of(&seeds.iter().filter_map(f).collect::<Vec<_>>())
    };
    CurriculumSummary {
        label: label.to_string(),
        target: run.stages[n - 1].task.clone(),
        target_max_episodes: run.stages[n - 1].max_episodes,
        window,
        solved_above: run.solved_above,
        threshold,
        pre_episodes: (0..n - 1)
            .map(|k| collect(&|s| Some(s.pre_episodes[k] as f64)))
            .collect(),
        to_threshold: collect(&|s| s.to_threshold.map(f64::from)),
        final_success: collect(&|s| s.final_success),
        final_return: collect(&|s| s.final_return),
        final_eval_success: collect(&|s| s.final_eval_success),
        wall_s: collect(&|s| Some(s.wall_s)),
        seeds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_needs_a_full_window() {
        assert_eq!(first_reaching(&[1.0, 1.0, 1.0], 3, 0.9), Some(3));
        assert_eq!(first_reaching(&[1.0, 1.0], 3, 0.9), None);
        assert_eq!(first_reaching(&[0.0, 0.5, 1.0, 1.0, 0.8], 2, 0.9), Some(4));
        assert_eq!(first_reaching(&[0.0, 0.95], 1, 0.9), Some(2));
    }

    #[test]
    fn solved_means_strictly_above() {
        assert_eq!(
            solved(&[0.0, 0.9, 0.91, 1.0, f64::NAN], 0.9),
            vec![0.0, 0.0, 1.0, 1.0, 0.0]
        );
    }

    #[test]
    fn mean_and_std() {
        let m = MeanStd::of(&[1.0, 3.0]).unwrap();
        assert_eq!((m.mean, m.std, m.n), (2.0, 1.0, 2));
        assert!(MeanStd::of(&[]).is_none());
    }
}
