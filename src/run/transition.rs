//! When a stage ends, exactly as the plan says: checked at episode ends; a metric condition
//! uses the mean over the last `window` episodes and never fires before `window` episodes;
//! `at_most` caps the stage.

use crate::plan::{Cmp, Metric, Reduce, Transition};
use crate::rundir::Fired;
use std::collections::VecDeque;

fn holds(cmp: Cmp, value: f64, threshold: f64) -> bool {
    match cmp {
        Cmp::Ge => value >= threshold,
        Cmp::Gt => value > threshold,
        Cmp::Le => value <= threshold,
        Cmp::Lt => value < threshold,
    }
}

/// One episode's return and success as a task's success metric reduces it over the episode's
/// steps (`last`, `mean`, `max`): what [`TransitionTracker::record`] is given, for `kcacc
/// run` and for any learner following a plan (the Python bindings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeTally {
    pub steps: u32,
    pub episode_return: f64,
    success_last: f64,
    success_sum: f64,
    success_max: f64,
}

impl Default for EpisodeTally {
    fn default() -> Self {
        EpisodeTally {
            steps: 0,
            episode_return: 0.0,
            success_last: 0.0,
            success_sum: 0.0,
            success_max: f64::NEG_INFINITY,
        }
    }
}

impl EpisodeTally {
    /// Count one control step's reward and success value.
    pub fn add_step(&mut self, reward: f64, success: f64) {
        self.steps += 1;
        self.episode_return += reward;
        self.success_last = success;
        self.success_sum += success;
        self.success_max = self.success_max.max(success);
    }

    /// The episode's success (0 before any step).
    pub fn success(&self, reduce: Reduce) -> f64 {
        if self.steps == 0 {
            return 0.0;
        }
        match reduce {
            Reduce::Last => self.success_last,
            Reduce::Mean => self.success_sum / self.steps as f64,
            Reduce::Max => self.success_max,
        }
    }
}

/// Follows one stage's episodes and says when its transition fires.
#[derive(Debug, Clone)]
pub struct TransitionTracker {
    transition: Transition,
    episodes: u32,
    /// The metric of the last `window` episodes (metric transitions only).
    recent: VecDeque<f64>,
}

impl TransitionTracker {
    pub fn new(transition: &Transition) -> TransitionTracker {
        TransitionTracker::restore(transition, 0, Vec::new())
    }

    /// Continue a stage from a checkpoint: `episodes` done, `recent` the metric window.
    pub fn restore(transition: &Transition, episodes: u32, recent: Vec<f64>) -> TransitionTracker {
        let mut recent: VecDeque<f64> = recent.into();
        let window = Self::window_of(transition);
        while recent.len() > window {
            recent.pop_front();
        }
        TransitionTracker {
            transition: transition.clone(),
            episodes,
            recent,
        }
    }

    fn window_of(transition: &Transition) -> usize {
        match transition {
            Transition::Episodes { .. } => 0,
            // A window of 0 cannot be meant literally; it behaves as 1 (the last episode).
            Transition::Metric { window, .. } => (*window).max(1) as usize,
        }
    }

    /// Episodes this stage has completed.
    pub fn episodes(&self) -> u32 {
        self.episodes
    }

    /// The metric window (oldest first), for checkpoints.
    pub fn recent(&self) -> Vec<f64> {
        self.recent.iter().copied().collect()
    }

    /// The most episodes this stage can last.
    pub fn max_episodes(&self) -> u32 {
        match &self.transition {
            Transition::Episodes { episodes } => *episodes,
            Transition::Metric { at_most, .. } => *at_most,
        }
    }

    /// Record a finished episode; `Some` when the stage ends after it.
    pub fn record(&mut self, success: f64, episode_return: f64) -> Option<Fired> {
        self.episodes += 1;
        match &self.transition {
            Transition::Episodes { episodes } => {
                (self.episodes >= *episodes).then_some(Fired::Episodes {
                    episodes: *episodes,
                })
            }
            Transition::Metric {
                metric,
                cmp,
                threshold,
                window,
                at_most,
            } => {
                let value = match metric {
                    Metric::Success => success,
                    Metric::Return => episode_return,
                };
                let w = Self::window_of(&self.transition);
                self.recent.push_back(value);
                if self.recent.len() > w {
                    self.recent.pop_front();
                }
                let mean =
                    (self.recent.len() == w).then(|| self.recent.iter().sum::<f64>() / w as f64);
                if let Some(mean) = mean {
                    if holds(*cmp, mean, threshold.value) {
                        return Some(Fired::Metric {
                            metric: *metric,
                            cmp: *cmp,
                            threshold: threshold.value,
                            window: *window,
                            mean,
                        });
                    }
                }
                (self.episodes >= *at_most).then_some(Fired::AtMost {
                    at_most: *at_most,
                    mean,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::Num;

    fn metric(cmp: Cmp, threshold: &str, window: u32, at_most: u32) -> Transition {
        Transition::Metric {
            metric: Metric::Success,
            cmp,
            threshold: Num::parse(threshold).unwrap(),
            window,
            at_most,
        }
    }

    #[test]
    fn fixed_length_fires_at_its_count() {
        let mut t = TransitionTracker::new(&Transition::Episodes { episodes: 3 });
        assert_eq!(t.record(1.0, 0.0), None);
        assert_eq!(t.record(1.0, 0.0), None);
        assert_eq!(t.record(0.0, 0.0), Some(Fired::Episodes { episodes: 3 }));
    }

    #[test]
    fn metric_never_fires_before_the_window_is_full() {
        let mut t = TransitionTracker::new(&metric(Cmp::Ge, "0.9", 3, 100));
        assert_eq!(t.record(1.0, 0.0), None);
        assert_eq!(t.record(1.0, 0.0), None);
        match t.record(1.0, 0.0) {
            Some(Fired::Metric {
                mean, window: 3, ..
            }) => assert_eq!(mean, 1.0),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn metric_uses_the_mean_of_the_last_window_episodes() {
        let mut t = TransitionTracker::new(&metric(Cmp::Ge, "0.5", 2, 100));
        for s in [0.0, 0.0, 0.0, 0.6] {
            assert_eq!(t.record(s, 0.0), None, "{:?}", t.recent());
        }
        // (0.6 + 0.4) / 2 = 0.5 >= 0.5
        assert!(matches!(t.record(0.4, 0.0), Some(Fired::Metric { .. })));
        assert_eq!(t.episodes(), 5);
    }

    #[test]
    fn strict_comparisons_and_return_metric() {
        let mut t = TransitionTracker::new(&Transition::Metric {
            metric: Metric::Return,
            cmp: Cmp::Gt,
            threshold: Num::parse("10").unwrap(),
            window: 1,
            at_most: 10,
        });
        assert_eq!(t.record(1.0, 10.0), None);
        assert!(matches!(t.record(0.0, 10.5), Some(Fired::Metric { .. })));
        let mut t = TransitionTracker::new(&metric(Cmp::Lt, "0.2", 1, 10));
        assert_eq!(t.record(0.2, 0.0), None);
        assert!(t.record(0.1, 0.0).is_some());
    }

    #[test]
    fn at_most_caps_the_stage() {
        let mut t = TransitionTracker::new(&metric(Cmp::Ge, "0.9", 2, 3));
        assert_eq!(t.record(0.0, 0.0), None);
        assert_eq!(t.record(0.0, 0.0), None);
        assert_eq!(
            t.record(0.0, 0.0),
            Some(Fired::AtMost {
                at_most: 3,
                mean: Some(0.0)
            })
        );
        // A cap below the window fires without a mean.
        let mut t = TransitionTracker::new(&metric(Cmp::Ge, "0.9", 5, 1));
        assert_eq!(
            t.record(1.0, 0.0),
            Some(Fired::AtMost {
                at_most: 1,
                mean: None
            })
        );
    }

    #[test]
    fn restored_tracker_continues_where_it_stopped() {
        let tr = metric(Cmp::Ge, "0.5", 3, 100);
        let mut a = TransitionTracker::new(&tr);
        let values = [0.1, 0.9, 0.2, 0.3, 0.8, 0.9];
        let mut fired_a = None;
        for (i, v) in values.iter().enumerate() {
            if let Some(f) = a.record(*v, 0.0) {
                fired_a = Some((i, f));
                break;
            }
        }
        let mut b = TransitionTracker::new(&tr);
        b.record(values[0], 0.0);
        b.record(values[1], 0.0);
        let mut b = TransitionTracker::restore(&tr, b.episodes(), b.recent());
        let mut fired_b = None;
        for (i, v) in values.iter().enumerate().skip(2) {
            if let Some(f) = b.record(*v, 0.0) {
                fired_b = Some((i, f));
                break;
            }
        }
        assert_eq!(fired_a, fired_b);
        assert!(fired_a.is_some());
    }
}
