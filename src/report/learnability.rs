//! The learnability-ladder figures of a run, on its target (last) stage: environment steps
//! to the first solved evaluation episode (censored where a seed never had one), the recent
//! evaluation success rate at fixed budgets of target-stage environment steps, and the
//! target stage's wall time and throughput. Pure functions over the read logs.
//!
//! Target-stage environment steps are counted from the stage's start: a seed's `env_steps`
//! minus those of its last episode before the target stage (pre-training excluded); "total"
//! steps are the seed's `env_steps` as logged (pre-training included).

use super::read::{EpisodeRec, EvalRec, RunData, SeedData};
use super::stats::{self, Interval};
use super::summary::{target_episodes, MeanStd};
use super::survival::{self, KaplanMeier, Observation};

/// Evaluation rounds behind a budget's success rate: the last ones at or before it.
pub const RECENT_EVALS: usize = 10;

/// A seed holds its target when the last [`RECENT_EVALS`] evaluation rounds solved at least
/// this share of their episodes: 8 of the last 10 with one episode a round (issue #19's
/// "solved by every seed").
pub const HOLD_SHARE: f64 = 0.8;

/// One seed's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedLearnability {
    pub seed: u64,
    /// Environment steps before the target stage (pre-training).
    pub pre_steps: u64,
    /// Target-stage environment steps trained; `None` before the target stage started.
    pub target_steps: Option<u64>,
    /// Target-stage environment steps at the first solved evaluation episode of the target
    /// stage; `None`: censored (no solved evaluation episode).
    pub first_solved: Option<u64>,
    /// The same in the seed's total environment steps (pre-training included).
    pub first_solved_total: Option<u64>,
    /// Whether the seed has evaluations of the target stage.
    pub evaluated: bool,
    /// Per budget: the fraction of the evaluation episodes solved in the last
    /// [`RECENT_EVALS`] rounds at or before it; `None` when the seed did not train that many
    /// target-stage steps or had no evaluation by then.
    pub at_budget: Vec<Option<f64>>,
    /// Seconds of the target stage: `elapsed_s` of its last episode minus that of the last
    /// episode before it (0 for a one-stage run).
    pub wall_s: Option<f64>,
    /// Target-stage training steps per second: the episodes' `steps` summed over their
    /// `wall_s` summed (evaluations excluded).
    pub steps_per_s: Option<f64>,
    /// The seed's elapsed seconds (all stages) when its first solved evaluation ran.
    pub first_solved_wall: Option<f64>,
    /// Target-stage environment steps at the first evaluation round that ends a run of
    /// [`RECENT_EVALS`] rounds solving at least [`HOLD_SHARE`] of their episodes; `None`:
    /// censored (never held).
    pub first_held: Option<u64>,
    /// The same in the seed's total environment steps.
    pub first_held_total: Option<u64>,
    /// The seed's elapsed seconds (all stages) at that round.
    pub first_held_wall: Option<f64>,
    /// The share of the episodes solved in the seed's last [`RECENT_EVALS`] evaluation
    /// rounds (fewer when it ran fewer); `None` without target-stage evaluations.
    pub last_recent: Option<f64>,
    /// Whether those were a full [`RECENT_EVALS`] rounds solving at least [`HOLD_SHARE`].
    pub holds_at_end: bool,
    /// Of the seed's environment steps (all stages), those the learner did not choose:
    /// demonstrations and the script's part of scripted starts. They are in every total.
    pub scripted_steps: u64,
    /// The target stage's course, block by block.
    pub course: Course,
}

/// How a seed's target stage went: its evaluations and training episodes in blocks, so a
/// reader sees whether success came, stayed, or flickered.
#[derive(Debug, Clone, PartialEq)]
pub struct Course {
    /// Evaluation episodes of the target stage, and those solved.
    pub eval_episodes: usize,
    pub eval_solved: usize,
    /// The best evaluation episode's success (`None` without evaluations).
    pub best_eval: Option<f64>,
    /// Solved evaluation episodes per block of [`RECENT_EVALS`] rounds (the last block may
    /// be shorter).
    pub solved_per_block: Vec<usize>,
    /// The mean success of the evaluation episodes in the last [`RECENT_EVALS`] rounds.
    pub recent_mean_success: Option<f64>,
    /// The target stage's training episodes' mean success per block of
    /// [`TRAINING_BLOCK`] episodes (the last block may be shorter).
    pub training_per_block: Vec<f64>,
}

/// Training episodes per block of [`Course::training_per_block`].
pub const TRAINING_BLOCK: usize = 100;

/// A time-to-event figure over seeds, censored seeds (no event) included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Censored {
    /// Seeds with the event.
    pub reached: usize,
    pub seeds: usize,
    /// Mean over the seeds with the event.
    pub mean: Option<f64>,
    /// The Kaplan–Meier median over all seeds, each censored one at its follow-up (`None`:
    /// not reached, or not determined; with every censored seed followed past the events it
    /// is the median with censored seeds as +∞).
    pub median: Option<f64>,
    /// The Kaplan–Meier estimate with the median's Brookmeyer–Crowley interval.
    pub km: Option<KaplanMeier>,
}

impl Censored {
    /// Seeds' times, `None` censored after every event (as +∞).
    pub fn of(values: &[Option<f64>]) -> Censored {
        let last = values
            .iter()
            .flatten()
            .copied()
            .fold(
                f64::INFINITY,
                |m, v| if m.is_finite() { m.max(v) } else { v },
            );
        Censored::with_follow_up(&values.iter().map(|&v| (v, last)).collect::<Vec<_>>())
    }

    /// Seeds' (time, follow-up): `None` censored at its follow-up.
    pub fn with_follow_up(values: &[(Option<f64>, f64)]) -> Censored {
        let done: Vec<f64> = values.iter().filter_map(|v| v.0).collect();
        let obs: Vec<Observation> = values
            .iter()
            .map(|&(v, follow_up)| Observation::of(v, follow_up))
            .collect();
        let km = survival::kaplan_meier(&obs);
        Censored {
            reached: done.len(),
            seeds: values.len(),
            mean: MeanStd::of(&done).map(|m| m.mean),
            median: km.and_then(|k| k.median),
            km,
        }
    }
}

/// One run's figures over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Learnability {
    pub label: String,
    /// Target-stage environment steps of each budget.
    pub budgets: Vec<u64>,
    pub seeds: Vec<SeedLearnability>,
    /// Seeds with evaluations of the target stage.
    pub evaluated: usize,
    pub first_solved: Censored,
    pub first_solved_total: Censored,
    /// Target-stage steps to the first held round (censored at the steps trained).
    pub first_held: Censored,
    /// Seeds that hold at the end (their last [`RECENT_EVALS`] rounds).
    pub holding_at_end: usize,
    /// Per budget: the mean rate over the seeds that have one, with its Student's t interval
    /// clipped to [0, 1] (`n`: those seeds).
    pub at_budget: Vec<Option<Interval>>,
    pub wall_s: Option<MeanStd>,
    pub steps_per_s: Option<MeanStd>,
}

/// Environment steps of a seed before its target stage.
fn pre_steps(run: &RunData, seed: &SeedData) -> u64 {
    let n = run.stages.len();
    seed.episodes
        .iter()
        .filter(|e| e.stage < n)
        .map(|e| e.env_steps)
        .max()
        .unwrap_or(0)
}

/// Target-stage environment steps a seed trained (`None` before the target stage).
pub fn target_steps(run: &RunData, seed: &SeedData) -> Option<u64> {
    let last = target_episodes(run, seed).last()?.env_steps;
    Some(last.saturating_sub(pre_steps(run, seed)))
}

/// One evaluation round: its target-stage steps, solved and all episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Round {
    steps: u64,
    solved: usize,
    episodes: usize,
}

/// The target stage's evaluation rounds in order.
fn rounds(evals: &[&EvalRec], pre: u64, solved_above: f64) -> Vec<Round> {
    let mut out: Vec<(u32, Round)> = Vec::new();
    for e in evals {
        let solved = usize::from(e.success > solved_above);
        match out.last_mut() {
            Some((r, round)) if *r == e.eval => {
                round.solved += solved;
                round.episodes += 1;
            }
            _ => out.push((
                e.eval,
                Round {
                    steps: e.env_steps.saturating_sub(pre),
                    solved,
                    episodes: 1,
                },
            )),
        }
    }
    out.into_iter().map(|(_, r)| r).collect()
}

/// The fraction of the episodes solved in the last [`RECENT_EVALS`] rounds at or before
/// `budget` target-stage steps.
fn recent_rate(rounds: &[Round], budget: u64) -> Option<f64> {
    let upto = rounds.iter().take_while(|r| r.steps <= budget).count();
    share_solved(&rounds[upto.saturating_sub(RECENT_EVALS)..upto])
}

fn share_solved(rounds: &[Round]) -> Option<f64> {
    let episodes: usize = rounds.iter().map(|r| r.episodes).sum();
    let solved: usize = rounds.iter().map(|r| r.solved).sum();
    (episodes > 0).then(|| solved as f64 / episodes as f64)
}

/// Whether a full window of [`RECENT_EVALS`] rounds solved at least [`HOLD_SHARE`].
fn holds(window: &[Round]) -> bool {
    window.len() == RECENT_EVALS && share_solved(window).is_some_and(|s| s >= HOLD_SHARE - 1e-9)
}

/// `recent`: the last [`RECENT_EVALS`] of `rounds`, whose episodes end `evals`.
fn course(
    evals: &[&EvalRec],
    rounds: &[Round],
    recent: &[Round],
    episodes: &[EpisodeRec],
) -> Course {
    let success: Vec<f64> = evals.iter().map(|e| e.success).collect();
    let recent_episodes: usize = recent.iter().map(|r| r.episodes).sum();
    Course {
        eval_episodes: success.len(),
        eval_solved: rounds.iter().map(|r| r.solved).sum(),
        best_eval: success.iter().copied().reduce(f64::max),
        solved_per_block: rounds
            .chunks(RECENT_EVALS)
            .map(|b| b.iter().map(|r| r.solved).sum())
            .collect(),
        recent_mean_success: MeanStd::of(&success[success.len() - recent_episodes..])
            .map(|m| m.mean),
        training_per_block: episodes
            .chunks(TRAINING_BLOCK)
            .map(|b| b.iter().map(|e| e.success).sum::<f64>() / b.len() as f64)
            .collect(),
    }
}

/// The index of the first round that ends a held window.
fn first_held_round(rounds: &[Round]) -> Option<usize> {
    (RECENT_EVALS..=rounds.len())
        .find(|&end| holds(&rounds[end - RECENT_EVALS..end]))
        .map(|end| end - 1)
}

/// The seed's elapsed seconds at its first training episode ending at or after `env_steps`
/// (total steps).
fn elapsed_at(seed: &SeedData, env_steps: u64) -> Option<f64> {
    seed.episodes
        .iter()
        .find(|e| e.env_steps >= env_steps)
        .map(|e| e.elapsed_s)
}

fn seed_figures(run: &RunData, seed: &SeedData, budgets: &[u64]) -> SeedLearnability {
    let n = run.stages.len();
    let pre = pre_steps(run, seed);
    let episodes: Vec<EpisodeRec> = target_episodes(run, seed);
    let target_steps = episodes.last().map(|e| e.env_steps.saturating_sub(pre));
    let evals: Vec<&EvalRec> = seed.evals.iter().filter(|e| e.stage == n).collect();
    let first = evals
        .iter()
        .find(|e| e.success > run.solved_above)
        .map(|e| e.env_steps);
    let rounds = rounds(&evals, pre, run.solved_above);
    let held = first_held_round(&rounds).map(|i| rounds[i].steps);
    let recent = &rounds[rounds.len().saturating_sub(RECENT_EVALS)..];
    let at_budget = budgets
        .iter()
        .map(|&b| {
            target_steps
                .filter(|&t| t >= b)
                .and_then(|_| recent_rate(&rounds, b))
        })
        .collect();
    let pre_elapsed = seed
        .episodes
        .iter()
        .filter(|e| e.stage < n)
        .map(|e| e.elapsed_s)
        .next_back()
        .unwrap_or(0.0);
    let timed: Vec<&EpisodeRec> = episodes.iter().filter(|e| e.wall_s.is_finite()).collect();
    let wall: f64 = timed.iter().map(|e| e.wall_s).sum();
    let steps: u64 = timed.iter().map(|e| e.steps).sum();
    SeedLearnability {
        seed: seed.seed,
        pre_steps: pre,
        target_steps,
        first_solved: first.map(|s| s.saturating_sub(pre)),
        first_solved_total: first,
        evaluated: !evals.is_empty(),
        at_budget,
        wall_s: episodes
            .last()
            .map(|e| e.elapsed_s - pre_elapsed)
            .filter(|w| w.is_finite()),
        steps_per_s: (wall > 0.0).then(|| steps as f64 / wall),
        first_solved_wall: first.and_then(|f| elapsed_at(seed, f)),
        first_held: held,
        first_held_total: held.map(|h| h + pre),
        first_held_wall: held.and_then(|h| elapsed_at(seed, h + pre)),
        last_recent: share_solved(recent),
        holds_at_end: holds(recent),
        // The seed's steps counter holds every world step of training; its episodes' own
        // `steps` are the learner's. The rest is scripted.
        scripted_steps: seed.episodes.last().map_or(0, |last| {
            let own: u64 = seed.episodes.iter().map(|e| e.steps).sum();
            last.env_steps.saturating_sub(own)
        }),
        course: course(&evals, &rounds, recent, &episodes),
    }
}

/// A run's figures at `budgets` (target-stage environment steps).
pub fn learnability(run: &RunData, label: &str, budgets: &[u64]) -> Learnability {
    let seeds: Vec<SeedLearnability> = run
        .seeds
        .iter()
        .map(|s| seed_figures(run, s, budgets))
        .collect();
    // Seeds with evaluations of the target stage, censored at the target-stage steps they
    // trained (in total steps: plus pre-training).
    let steps = |f: fn(&SeedLearnability) -> Option<u64>, total: bool| {
        seeds
            .iter()
            .filter(|s| s.evaluated)
            .map(|s| {
                let follow_up = s.target_steps.unwrap_or(0) + if total { s.pre_steps } else { 0 };
                (f(s).map(|x| x as f64), follow_up as f64)
            })
            .collect::<Vec<_>>()
    };
    let mean = |f: fn(&SeedLearnability) -> Option<f64>| {
        MeanStd::of(&seeds.iter().filter_map(f).collect::<Vec<_>>())
    };
    Learnability {
        label: label.to_string(),
        budgets: budgets.to_vec(),
        evaluated: seeds.iter().filter(|s| s.evaluated).count(),
        first_solved: Censored::with_follow_up(&steps(|s| s.first_solved, false)),
        first_solved_total: Censored::with_follow_up(&steps(|s| s.first_solved_total, true)),
        first_held: Censored::with_follow_up(&steps(|s| s.first_held, false)),
        holding_at_end: seeds.iter().filter(|s| s.holds_at_end).count(),
        at_budget: (0..budgets.len())
            .map(|i| {
                stats::mean_interval(
                    &seeds
                        .iter()
                        .filter_map(|s| s.at_budget[i])
                        .collect::<Vec<_>>(),
                    stats::FRACTION,
                )
            })
            .collect(),
        wall_s: mean(|s| s.wall_s),
        steps_per_s: mean(|s| s.steps_per_s),
        seeds,
    }
}

/// The default budgets: 1/4, 1/2, 3/4 and all of the shortest seed's target-stage steps
/// (over every run), each rounded to a multiple of 1000 (of 100, 10 or 1 when a quarter is
/// less than that) and never above those steps, so the shortest seed counts at each.
pub fn default_budgets(runs: &[RunData]) -> Vec<u64> {
    let shortest = runs
        .iter()
        .flat_map(|r| r.seeds.iter().filter_map(|s| target_steps(r, s)))
        .min();
    let Some(s) = shortest.filter(|&s| s > 0) else {
        return Vec::new();
    };
    let unit = [1000, 100, 10]
        .into_iter()
        .find(|&u| s / 4 >= u)
        .unwrap_or(1);
    let cap = s / unit * unit;
    let mut out: Vec<u64> = (1..=4)
        .map(|q| ((s * q) as f64 / 4.0 / unit as f64).round() as u64 * unit)
        .map(|b| b.min(cap))
        .filter(|&b| b > 0)
        .collect();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::read::StageInfo;

    fn stage(task: &str) -> StageInfo {
        StageInfo {
            task: task.into(),
            transition: String::new(),
            success_window: None,
            max_episodes: 0,
            params: String::new(),
        }
    }

    fn episode(stage: usize, env_steps: u64, elapsed_s: f64) -> EpisodeRec {
        EpisodeRec {
            stage,
            stage_episode: 0,
            episode: 0,
            env_steps,
            steps: 100,
            episode_return: 0.0,
            success: 0.0,
            wall_s: 0.5,
            elapsed_s,
        }
    }

    fn eval(stage: usize, env_steps: u64, round: u32, success: f64) -> EvalRec {
        EvalRec {
            stage,
            stage_episode: 0,
            env_steps,
            eval: round,
            success,
            episode_return: 0.0,
        }
    }

    /// 5 pre-training episodes of 100 steps (500 steps, 10 s), then `target` target-stage
    /// episodes of 100 steps (0.5 s each, elapsed 1 s each); one evaluation round of two
    /// episodes after every 10th target episode with these solved counts.
    fn seed(seed: u64, target: u64, solved: &[usize]) -> SeedData {
        let mut episodes: Vec<EpisodeRec> = (1..=5)
            .map(|i| episode(1, 100 * i, 2.0 * i as f64))
            .collect();
        episodes.extend((1..=target).map(|i| episode(2, 500 + 100 * i, 10.0 + i as f64)));
        let mut evals = vec![eval(1, 500, 1, 1.0)];
        for (k, &s) in solved.iter().enumerate() {
            let steps = 500 + 1000 * (k as u64 + 1);
            for j in 0..2 {
                evals.push(eval(2, steps, k as u32 + 2, if j < s { 1.0 } else { 0.3 }));
            }
        }
        SeedData {
            seed,
            episodes,
            evals,
            finished: true,
            wall_s: 0.0,
        }
    }

    fn run(seeds: Vec<SeedData>) -> RunData {
        RunData {
            dir: "r".into(),
            curriculum: "c".into(),
            stages: vec![stage("pre"), stage("t")],
            solved_above: 0.9,
            reduce: "last".into(),
            seeds,
            missing_seeds: vec![],
        }
    }

    #[test]
    fn first_solved_evaluation_in_target_and_total_steps() {
        // Seed 0: rounds at 1000, 2000, 3000 target steps solve 0, 1, 2 episodes; the
        // pre-training evaluation (solved) does not count. Seed 1: never solved.
        let r = run(vec![seed(0, 30, &[0, 1, 2]), seed(1, 30, &[0, 0, 0])]);
        let l = learnability(&r, "c", &[]);
        let (a, b) = (&l.seeds[0], &l.seeds[1]);
        assert_eq!((a.pre_steps, a.target_steps), (500, Some(3000)));
        assert_eq!(
            (a.first_solved, a.first_solved_total),
            (Some(2000), Some(2500))
        );
        assert_eq!((b.first_solved, b.first_solved_total), (None, None));
        assert!(a.evaluated && b.evaluated);
        let f = l.first_solved;
        assert_eq!((f.reached, f.seeds, f.mean), (1, 2, Some(2000.0)));
        // One of two is not more than half: no median.
        assert_eq!(f.median, None);
        assert_eq!(l.first_solved_total.mean, Some(2500.0));
        // Throughput: 100 steps per 0.5 s; wall time: 30 s after the 10 s of pre-training.
        assert_eq!(a.steps_per_s, Some(200.0));
        assert_eq!(a.wall_s, Some(30.0));
        assert_eq!(l.wall_s.unwrap().mean, 30.0);
    }

    #[test]
    fn the_median_is_kaplan_meiers() {
        let c = Censored::of(&[Some(3.0), None, Some(1.0)]);
        assert_eq!(
            (c.reached, c.seeds, c.mean, c.median),
            (2, 3, Some(2.0), Some(3.0))
        );
        let c = Censored::of(&[Some(3.0), None, Some(1.0), Some(2.0)]);
        assert_eq!(c.median, Some(2.5));
        assert_eq!(
            Censored::of(&[Some(3.0), None, None, Some(1.0)]).median,
            None
        );
        assert_eq!(Censored::of(&[]).median, None);
    }

    #[test]
    fn budget_rates_use_the_last_rounds_at_or_before_the_budget() {
        // 12 rounds at 1000 … 12000 target steps: rounds 1-2 solve nothing, the rest both
        // episodes. Seed 1 trained only 5000 target steps.
        let mut solved = vec![0, 0];
        solved.extend([2; 10]);
        let r = run(vec![seed(0, 120, &solved), seed(1, 50, &[2, 2, 2, 2, 2])]);
        let l = learnability(&r, "c", &[500, 2500, 5000, 12000]);
        let a = &l.seeds[0].at_budget;
        // Before the first round: no rate. At 2500: rounds 1-2, nothing solved. At 5000:
        // rounds 1-5, 6 of 10 episodes. At 12000: the last 10 rounds (3-12), all solved.
        assert_eq!(a, &vec![None, Some(0.0), Some(0.6), Some(1.0)]);
        assert_eq!(l.seeds[1].at_budget, vec![None, Some(1.0), Some(1.0), None]);
        let at = |i: usize| l.at_budget[i].map(|c| (c.estimate, c.n));
        assert_eq!(at(0), None);
        assert_eq!(at(1), Some((0.5, 2)));
        assert_eq!(at(2), Some((0.8, 2)));
        // The seed that did not train 12000 steps is left out.
        assert_eq!(at(3), Some((1.0, 1)));
    }

    #[test]
    fn a_seed_holds_from_the_round_that_ends_ten_rounds_solving_eight_in_ten() {
        // Two episodes a round, rounds at 1000 … 12000 target steps. Seed 0: rounds 1-10
        // solve 16 of 20 episodes, so it holds from round 10; its last 10 solve 18 of 20.
        // Seed 1: 15 of 20 in every window, never held. Seed 2: five rounds, all solved,
        // too few to hold.
        let r = run(vec![
            seed(0, 120, &[0, 0, 2, 2, 2, 2, 2, 2, 2, 2, 1, 1]),
            seed(1, 100, &[2, 1, 2, 1, 2, 1, 2, 1, 2, 1]),
            seed(2, 50, &[2, 2, 2, 2, 2]),
        ]);
        let l = learnability(&r, "c", &[]);
        let (a, b, c) = (&l.seeds[0], &l.seeds[1], &l.seeds[2]);
        assert_eq!(
            (a.first_held, a.first_held_total),
            (Some(10000), Some(10500))
        );
        // Elapsed: 10 s of pre-training, then 1 s a target episode (100 steps).
        assert_eq!(a.first_held_wall, Some(110.0));
        assert_eq!((a.last_recent, a.holds_at_end), (Some(0.9), true));
        assert_eq!(
            (b.first_held, b.last_recent, b.holds_at_end),
            (None, Some(0.75), false)
        );
        assert_eq!(
            (c.first_held, c.last_recent, c.holds_at_end),
            (None, Some(1.0), false)
        );
        assert_eq!(l.holding_at_end, 1);
        let h = l.first_held;
        assert_eq!((h.reached, h.seeds, h.mean), (1, 3, Some(10000.0)));
    }

    #[test]
    fn the_course_counts_solved_episodes_per_block_and_training_success_per_hundred() {
        // 12 rounds of two episodes (unsolved ones score 0.3): blocks of 10 and 2 rounds.
        let mut s = seed(0, 250, &[0, 1, 2, 2, 2, 2, 2, 2, 2, 2, 1, 0]);
        // Target-stage training: the first 100 episodes fail, the next 150 succeed.
        for (i, e) in s.episodes.iter_mut().filter(|e| e.stage == 2).enumerate() {
            e.success = if i < 100 { 0.0 } else { 1.0 };
        }
        let l = learnability(&run(vec![s]), "c", &[]);
        let c = &l.seeds[0].course;
        assert_eq!((c.eval_solved, c.eval_episodes), (18, 24));
        assert_eq!(c.best_eval, Some(1.0));
        assert_eq!(c.solved_per_block, vec![17, 1]);
        // The last 10 rounds (3-12): 17 of 20 solved at 1.0, 3 unsolved at 0.3.
        let m = c.recent_mean_success.unwrap();
        assert!((m - (17.0 + 3.0 * 0.3) / 20.0).abs() < 1e-12, "{m}");
        // 250 episodes: blocks of 100, 100 and 50; pre-training episodes are not in them.
        assert_eq!(c.training_per_block, vec![0.0, 1.0, 1.0]);
        // A seed without target-stage evaluations has an empty course.
        let none = learnability(&run(vec![seed(1, 5, &[])]), "c", &[]);
        let c = &none.seeds[0].course;
        assert_eq!(
            (c.eval_episodes, c.best_eval, c.recent_mean_success),
            (0, None, None)
        );
        assert!(c.solved_per_block.is_empty());
    }

    #[test]
    fn default_budgets_are_quarters_of_the_shortest_seed() {
        let r = run(vec![seed(0, 300, &[]), seed(1, 290, &[])]);
        // 29000 target steps: 7250, 14500, 21750, 29000.
        assert_eq!(default_budgets(&[r]), vec![7000, 15000, 22000, 29000]);
        let short = run(vec![seed(0, 3, &[])]);
        assert_eq!(default_budgets(&[short]), vec![80, 150, 230, 300]);
        assert!(default_budgets(&[run(vec![])]).is_empty());
    }
}
