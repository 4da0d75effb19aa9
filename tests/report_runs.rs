//! `report` over run directories written by the executor (with fakes): plots are written
//! and decodable, the tables hold the paper's accounting, and odd inputs are clear errors.
//! Over hand-written run directories with known success: the comparison between arms
//! (t and Welch intervals, Kaplan–Meier medians and log-rank tests of censored figures, claim
//! lines with Holm's correction and the power line, `comparison.csv`).

mod cli_support;
mod run_support;

use kcac::env::EnvError;
use kcac::plan::{Cmp, Plan, Task, Transition};
use kcac::report::{self, ReportError, ReportOptions};
use kcac::rl::SacConfig;
use kcac::run::{self, Agent, AgentError, RunOptions, TrainingEnv};
use run_support::*;
use std::fs;
use std::path::Path;

fn envs(_: &Plan, task: &Task) -> Result<Box<dyn TrainingEnv>, EnvError> {
    Ok(Box::new(FakeEnv::new(task)))
}

fn agents(_: usize, _: usize, c: &SacConfig, seed: u64) -> Result<Box<dyn Agent>, AgentError> {
    Ok(Box::new(FakeAgent::new(seed, c, None)))
}

/// Two stages (`reach` for 4, then `place` for 30) and a direct one-stage run of `place`.
fn make_runs(root: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let mut two = three_stage_plan(6);
    two.curriculum = "reach_place".into();
    two.stages.remove(1);
    set_transition(&mut two, 0, Transition::Episodes { episodes: 4 });
    set_transition(&mut two, 1, Transition::Episodes { episodes: 30 });
    two.seeds = vec![0, 1, 2];
    let mut direct = two.clone();
    direct.curriculum = "place_direct".into();
    direct.stages.remove(0);
    set_transition(&mut direct, 0, metric(Cmp::Ge, "0.9", 5, 30));
    let (a, b) = (root.join("two"), root.join("direct"));
    for (plan, dir) in [(&two, &a), (&direct, &b)] {
        let mut o = RunOptions::new(dir);
        o.jobs = 2;
        run::run(&runnable(plan), &agents, &envs, &o).unwrap();
    }
    (a, b)
}

#[test]
fn report_writes_plots_and_the_episode_accounting() {
    let dir = tempfile::tempdir().unwrap();
    let (two, direct) = make_runs(dir.path());
    let out = dir.path().join("report");
    let mut opts = ReportOptions::new(&out);
    opts.window = Some(5);
    let r = report::report(&[two.clone(), direct.clone()], &opts).unwrap();
    // To look at the plots: KCAC_KEEP_REPORT=/some/dir cargo test --test report_runs
    if let Some(keep) = std::env::var_os("KCAC_KEEP_REPORT") {
        fs::create_dir_all(&keep).unwrap();
        for f in &r.files {
            fs::copy(f, Path::new(&keep).join(f.file_name().unwrap())).unwrap();
        }
    }
    for name in [
        "success.png",
        "success.svg",
        "eval_success.png",
        "stages_reach_place.png",
        "summary.md",
    ] {
        assert!(out.join(name).exists(), "{name} missing: {:?}", r.files);
    }
    let png = fs::read(out.join("success.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        png.len() > 20_000,
        "a plot with text and lines, not a blank image"
    );
    let svg = fs::read_to_string(out.join("success.svg")).unwrap();
    assert!(svg.contains("reach_place (n=3)") && svg.contains("place_direct (n=3)"));
    assert!(svg.contains("episode of the target stage"));

    let md = fs::read_to_string(out.join("summary.md")).unwrap();
    assert_eq!(md, r.markdown);
    assert!(md.contains("| reach_place | 3 | 4 |"), "{md}");
    assert!(md.contains("## place_direct"), "{md}");
    let s = &r.summaries[0];
    assert_eq!(s.seeds.len(), 3);
    assert!(s
        .seeds
        .iter()
        .all(|x| x.pre_episodes == vec![4] && x.target_episodes == 30 && x.finished));
    assert_eq!(s.pre_episodes[0].unwrap().mean, 4.0);
    // The accounting column reads "4 + T = 4+T" whenever the threshold was reached.
    if let Some(t) = s.to_threshold {
        assert!(
            md.contains(&format!("4 + {:.0} = {:.0}", t.mean, 4.0 + t.mean)),
            "{md}"
        );
    }
}

#[test]
fn threshold_accounting_follows_the_moving_mean() {
    let dir = tempfile::tempdir().unwrap();
    let (two, _) = make_runs(dir.path());
    let data = report::read_run(&two).unwrap();
    for seed in &data.seeds {
        let target: Vec<f64> = seed
            .episodes
            .iter()
            .filter(|e| e.stage == 2)
            .map(|e| e.success)
            .collect();
        let s = report::summarize(&data, "x", 3, 0.5);
        let mine = s.seeds.iter().find(|x| x.seed == seed.seed).unwrap();
        // The fraction of the last 3 episodes whose success is above `solved_above`.
        let solved = |e: usize| {
            target[e - 3..e]
                .iter()
                .filter(|&&v| v > data.solved_above)
                .count() as f64
                / 3.0
        };
        let expect = (3..=target.len()).find(|&e| solved(e) >= 0.5);
        assert_eq!(mine.to_threshold, expect.map(|e| e as u32));
        assert_eq!(mine.total_to_threshold, expect.map(|e| e as u32 + 4));
        assert_eq!(mine.total_episodes, 4 + target.len() as u32);
        let auc = target.iter().sum::<f64>() / target.len() as f64;
        assert!((mine.auc.unwrap() - auc).abs() < 1e-12);
        let last: f64 = target[target.len() - 3..].iter().sum::<f64>() / 3.0;
        assert!((mine.final_success.unwrap() - last).abs() < 1e-12);
        let returns: Vec<f64> = seed
            .episodes
            .iter()
            .filter(|e| e.stage == 2)
            .map(|e| e.episode_return)
            .collect();
        let last: f64 = returns[returns.len() - 3..].iter().sum::<f64>() / 3.0;
        assert!((mine.final_return.unwrap() - last).abs() < 1e-12);
    }
}

#[test]
fn a_run_in_progress_or_torn_by_a_crash_still_reports() {
    let dir = tempfile::tempdir().unwrap();
    let (two, _) = make_runs(dir.path());
    let eps = two.join("seed_1/episodes.csv");
    let mut text = fs::read_to_string(&eps).unwrap();
    text.push_str("1,2,place,31,3");
    fs::write(&eps, text).unwrap();
    fs::remove_dir_all(two.join("seed_2")).unwrap();
    let r = report::report(
        std::slice::from_ref(&two),
        &ReportOptions::new(two.join("report")),
    )
    .unwrap();
    assert_eq!(r.summaries[0].seeds.len(), 2);
    assert!(
        r.markdown.contains("Seeds without data yet: [2]"),
        "{}",
        r.markdown
    );
    assert!(two.join("report/success.png").exists());
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let err = report::report(
        &[dir.path().to_path_buf()],
        &ReportOptions::new(dir.path().join("r")),
    )
    .unwrap_err();
    assert!(matches!(err, ReportError::NotARun { .. }), "{err}");
    assert!(err.to_string().contains("plan.json"), "{err}");

    let (two, _) = make_runs(dir.path());
    let eps = two.join("seed_0/episodes.csv");
    let text = fs::read_to_string(&eps)
        .unwrap()
        .replacen("\n1,1,reach,1,", "\n1,1,reach,x,", 1);
    let text = text.replacen(",1,1,reach,1,", ",1,1,reach,x,", 0);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[2] = lines[2].replacen(",reach,2,", ",reach,two,", 1);
    fs::write(&eps, lines.join("\n") + "\n").unwrap();
    let err = report::report(&[two], &ReportOptions::new(dir.path().join("r"))).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("episodes.csv, line 3") && msg.contains("`two`"),
        "{msg}"
    );
}

/// A run directory written by hand: `pre` pre-training episodes of `reach` (success 0), then
/// per seed the target stage `place`'s success values; 6 steps and 0.5 s per episode,
/// episode e at `env_steps` 6e and `elapsed_s` e.
fn write_run(dir: &Path, curriculum: &str, pre: u32, target: &[Vec<f64>]) {
    let mut plan = three_stage_plan(6);
    plan.curriculum = curriculum.into();
    plan.stages.remove(1);
    plan.stages[0].transition = Transition::Episodes { episodes: pre };
    let n = target[0].len() as u32;
    plan.stages[1].transition = Transition::Episodes { episodes: n };
    plan.stages[1].max_episodes = n;
    plan.stages[0].max_episodes = pre;
    if pre == 0 {
        plan.stages.remove(0);
    }
    plan.seeds = (0..target.len() as u64).collect();
    fs::create_dir_all(dir).unwrap();
    fs::write(dir.join("plan.json"), kcac::plan::plan_to_json(&plan)).unwrap();
    let stages = plan.stages.len();
    for (seed, successes) in target.iter().enumerate() {
        let seed_dir = dir.join(format!("seed_{seed}"));
        fs::create_dir_all(&seed_dir).unwrap();
        let mut csv = run::episodes_header(&plan.basis).unwrap();
        let rows = (0..pre)
            .map(|_| (1, "reach", 0.0))
            .chain(successes.iter().map(|&v| (stages, "place", v)));
        let mut stage_episode = [0u32; 3];
        let mut episodes = 0;
        for (i, (stage, task, success)) in rows.enumerate() {
            stage_episode[stage] += 1;
            episodes = i as u64 + 1;
            let row = run::EpisodeRow {
                seed: seed as u64,
                stage,
                task: task.into(),
                stage_episode: stage_episode[stage],
                episode: episodes,
                env_steps: 6 * episodes,
                steps: 6,
                episode_return: success,
                success,
                ended: run::Ended::TimeLimit,
                components: vec![0.0; plan.basis.len()],
                updates: 0,
                critic_loss: f64::NAN,
                actor_loss: f64::NAN,
                alpha: f64::NAN,
                env_s: 0.0,
                act_s: 0.0,
                learn_s: 0.0,
                wall_s: 0.5,
                elapsed_s: episodes as f64,
                start_step: None,
            };
            csv.extend(row.record().unwrap());
        }
        fs::write(seed_dir.join("episodes.csv"), csv).unwrap();
        let finished = run::Record {
            seed: seed as u64,
            time: 0.0,
            elapsed_s: 1.5,
            event: run::Event::Finished {
                episodes,
                env_steps: 6 * episodes,
                wall_s: 1.5,
            },
        };
        fs::write(seed_dir.join("events.jsonl"), finished.to_line().unwrap()).unwrap();
    }
}

/// Per seed, `evals.csv` of a run written by [`write_run`] with `pre` pre-training episodes:
/// one round of two episodes at the end of pre-training (solved: it must not count), then
/// one after every 5th target episode, the round's episodes solved as `solved` says.
fn write_evals(dir: &Path, pre: u32, solved: &[Vec<usize>]) {
    for (seed, rounds) in solved.iter().enumerate() {
        let mut csv = run::evals_header().unwrap();
        let pre_round = (pre > 0).then_some((1, "reach", pre, pre, 2));
        let target = rounds
            .iter()
            .enumerate()
            .map(|(k, &s)| (2, "place", 5 * (k as u32 + 1), pre + 5 * (k as u32 + 1), s));
        for (round, (stage, task, stage_episode, episode, s)) in
            pre_round.into_iter().chain(target).enumerate()
        {
            for j in 0..2 {
                let success = if j < s { 1.0 } else { 0.0 };
                let row = run::EvalRow {
                    seed: seed as u64,
                    stage,
                    task: task.into(),
                    stage_episode,
                    episode: u64::from(episode),
                    env_steps: 6 * u64::from(episode),
                    eval: round as u32 + 1,
                    eval_episode: j as u32,
                    steps: 6,
                    episode_return: success,
                    success,
                    wall_s: 0.1,
                };
                csv.extend(row.record().unwrap());
            }
        }
        fs::write(dir.join(format!("seed_{seed}/evals.csv")), csv).unwrap();
    }
}

#[test]
fn learnability_counts_target_stage_steps_censoring_and_budgets() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("ladder");
    // 4 pre-training episodes (24 steps), then 30, 30 and 20 target episodes of 6 steps.
    write_run(
        &run,
        "ladder",
        4,
        &[vec![0.0; 30], vec![0.0; 30], vec![0.0; 20]],
    );
    // Rounds at 30, 60, … target-stage steps. Seed 0 first solves at round 2 (60 target
    // steps, 84 in all), seed 1 at round 4 (120, 144); seed 2 never does.
    write_evals(
        &run,
        4,
        &[
            vec![0, 2, 2, 2, 2, 2],
            vec![0, 0, 0, 1, 1, 2],
            vec![0, 0, 0, 0],
        ],
    );
    let out = dir.path().join("report");
    let mut opts = ReportOptions::new(&out);
    opts.budgets = Some(vec![150, 60, 200]);
    let r = report::report(std::slice::from_ref(&run), &opts).unwrap();
    let l = &r.learnability[0];
    assert_eq!(l.budgets, vec![60, 150, 200]);
    let firsts: Vec<(Option<u64>, Option<u64>)> = l
        .seeds
        .iter()
        .map(|s| (s.first_solved, s.first_solved_total))
        .collect();
    assert_eq!(
        firsts,
        vec![(Some(60), Some(84)), (Some(120), Some(144)), (None, None)]
    );
    let f = l.first_solved;
    assert_eq!(
        (f.reached, f.seeds, f.mean, f.median),
        (2, 3, Some(90.0), Some(120.0))
    );
    // Kaplan–Meier, seed 2 censored at the 120 target-stage steps it trained: the median's
    // interval starts at the first event and ends beyond the follow-up.
    let km = f.km.unwrap();
    assert_eq!((km.lo, km.hi, km.follow_up), (Some(60.0), None, 120.0));
    let t = l.first_solved_total;
    assert_eq!((t.mean, t.median), (Some(114.0), Some(144.0)));
    // At 60: the rounds at 30 and 60 (2 of 4, 0, 0 solved). At 150: seed 2 trained only
    // 120 target-stage steps and is left out; 8 of 10 and 2 of 10. At 200: nobody.
    let rates: Vec<Vec<Option<f64>>> = l.seeds.iter().map(|s| s.at_budget.clone()).collect();
    assert_eq!(
        rates,
        vec![
            vec![Some(0.5), Some(0.8), None],
            vec![Some(0.0), Some(0.2), None],
            vec![Some(0.0), None, None]
        ]
    );
    let at60 = l.at_budget[0].unwrap();
    assert!(
        (at60.estimate - 1.0 / 6.0).abs() < 1e-12 && at60.n == 3,
        "{at60:?}"
    );
    // Student's t, 2 degrees of freedom, clipped to [0, 1]: 1/6 ± 4.303 · 0.2887 / √3.
    assert_eq!(at60.method, report::Method::StudentT { df: 2.0 });
    assert!(
        at60.lo == 0.0 && (at60.hi - (1.0 / 6.0 + 0.717_1)).abs() < 1e-3,
        "{at60:?}"
    );
    let at150 = l.at_budget[1].unwrap();
    assert!(
        (at150.estimate - 0.5).abs() < 1e-12 && at150.n == 2,
        "{at150:?}"
    );
    assert!(l.at_budget[2].is_none());
    // 6 steps per 0.5 s; 30, 30 and 20 s of target stage after 4 s of pre-training.
    let sps = l.steps_per_s.unwrap();
    assert_eq!((sps.mean, sps.n), (12.0, 3));
    assert!((l.wall_s.unwrap().mean - 80.0 / 3.0).abs() < 1e-12);

    let md = fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("\n## Learnability\n"), "{md}");
    assert!(
        md.contains(
            "| first solved eval (target-stage steps) | first solved eval (total steps) | held \
             (target-stage steps) | holding at the end | eval success @ 60 [95 % CI] | eval success @ 150 [95 % CI] | eval success @ 200 \
             [95 % CI] | target-stage wall time (elapsed) | steps/s (Σ steps / Σ wall_s) |"
        ),
        "{md}"
    );
    let row = md
        .lines()
        .find(|l| l.starts_with("| ladder | 3 | 2 of 3 seeds"))
        .unwrap_or_else(|| panic!("{md}"));
    assert!(
        row.starts_with(
            "| ladder | 3 | 2 of 3 seeds, mean 90, median 120 [60, ≥120] | 2 of 3 seeds, mean \
             114, median 144 [84, ≥144] | 0 of 3 seeds, mean —, median ≥180 | 0 of 3 | 0.17 \
             [0.00, 0.88] |"
        ),
        "{row}"
    );
    assert!(
        row.contains("| 0.50 [0.00, 1.00] (n=2) | — | 26.7s | 12 ± 0 |"),
        "{row}"
    );
    assert!(
        md.contains("| ladder | 2 | 120 | — | — | — | 0 % | 0.00 | — | — | 20.0s | 12 |"),
        "{md}"
    );
    // Six rounds: too few to hold; seed 0's solve 10 of their 12 episodes.
    assert!(
        md.contains("| ladder | 0 | 180 | 60 | 84 | — | 83 % | 0.50 | 0.80 | — | 30.0s | 12 |"),
        "{md}"
    );

    // The course: seed 0's six rounds are one block; its training episodes never succeed.
    assert!(
        md.contains("| ladder | 0 | 10 of 12 (1.00) | 10 | 0.83 | 0.00 |"),
        "{md}"
    );
    assert!(
        md.contains("| ladder | 2 | 0 of 8 (0.00) | 0 | 0.00 | 0.00 |"),
        "{md}"
    );

    // comparison.csv: the old columns first, the new ones appended.
    let mut rows = csv::Reader::from_path(out.join("comparison.csv")).unwrap();
    let headers = rows.headers().unwrap().clone();
    assert_eq!(headers.get(16), Some("dir"));
    assert_eq!(headers.get(17), Some("first_solved_reached"));
    assert_eq!(headers.iter().next_back(), Some("eval_success_at_200_n"));
    let rec = rows.records().next().unwrap().unwrap();
    let get = |col: &str| {
        rec.get(headers.iter().position(|h| h == col).unwrap())
            .unwrap()
    };
    assert_eq!(get("first_solved_reached"), "2");
    assert_eq!(get("first_solved_steps_mean"), "90.0");
    assert_eq!(get("first_solved_steps_median"), "120.0");
    assert_eq!(get("first_solved_total_steps_median"), "144.0");
    assert_eq!(get("target_steps_per_s_mean"), "12.0");
    assert_eq!(get("eval_success_at_150_mean"), "0.5");
    assert_eq!(get("eval_success_at_150_n"), "2");
    assert_eq!(get("eval_success_at_200_mean"), "");
    assert_eq!(get("eval_success_at_200_n"), "0");
    assert_eq!(get("first_solved_steps_km_lo"), "60.0");
    assert_eq!(get("first_solved_steps_km_hi"), "");
    assert_eq!(get("held_reached"), "0");
    assert_eq!(get("held_steps_mean"), "");
    assert_eq!(get("holding_at_end"), "0");

    // By default: quarters of the shortest seed's 120 target-stage steps.
    let r = report::report(&[run], &ReportOptions::new(&out)).unwrap();
    assert_eq!(r.learnability[0].budgets, vec![30, 60, 90, 120]);
    assert!(r.markdown.contains("eval success @ 120 [95 % CI]"));
}

/// Arm `fast`: 4 pre-training episodes, then 30 target episodes that fail 2, 3, 4 times
/// (seeds 0, 1, 2) and then always succeed. Arm `never`: 30 target episodes, never solved.
fn two_arms(root: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let fast_seeds: Vec<Vec<f64>> = (0..3)
        .map(|s| (0..30).map(|i| if i < 2 + s { 0.0 } else { 1.0 }).collect())
        .collect();
    let never_seeds = vec![vec![0.0; 30], vec![0.0; 30], vec![0.3; 30]];
    let (fast, never) = (root.join("fast"), root.join("never"));
    write_run(&fast, "fast", 4, &fast_seeds);
    write_run(&never, "never", 0, &never_seeds);
    (fast, never)
}

#[test]
fn comparing_two_arms_gives_intervals_censoring_and_a_claim() {
    let dir = tempfile::tempdir().unwrap();
    let (fast, never) = two_arms(dir.path());
    let out = dir.path().join("report");
    let mut opts = ReportOptions::new(&out);
    opts.window = Some(5);
    opts.baseline = Some("never".into());
    let r = report::report(&[fast.clone(), never.clone()], &opts).unwrap();

    // Per seed: with 5 episodes and threshold 0.5, 3 of the last 5 solved, i.e. the
    // target episodes 5, 6, 7, after 4 pre-training episodes.
    let f = &r.summaries[0];
    let totals: Vec<Option<u32>> = f.seeds.iter().map(|s| s.total_to_threshold).collect();
    assert_eq!(totals, vec![Some(9), Some(10), Some(11)]);
    let (a, b) = (&r.arms[0], &r.arms[1]);
    let fin = a.final_success.unwrap();
    assert_eq!((fin.estimate, fin.lo, fin.hi), (1.0, 1.0, 1.0));
    assert_eq!(fin.method, report::Method::NoSpread);
    let auc = a.auc.unwrap();
    assert!((auc.estimate - 0.9).abs() < 1e-12, "{auc:?}");
    assert!(auc.lo < auc.estimate && auc.estimate < auc.hi, "{auc:?}");
    assert_eq!((a.reached, a.censored), (3, false));
    assert_eq!(a.total.unwrap().estimate, 10.0);
    let km = a.total_km.unwrap();
    assert_eq!(
        (km.median, km.lo, km.hi),
        (Some(10.0), Some(9.0), Some(11.0))
    );
    assert_eq!(b.total_km.unwrap().median, None);
    assert!((b.final_success.unwrap().estimate - 0.1).abs() < 1e-12);
    assert_eq!((b.reached, b.seeds, b.censored), (0, 3, true));
    // Censored: the 30 episodes each ran, a lower bound.
    let t = b.total.unwrap();
    assert_eq!((t.estimate, t.lo, t.hi), (30.0, 30.0, 30.0));

    assert_eq!(r.claims.len(), 1);
    let c = &r.claims[0];
    assert_eq!((c.arm.as_str(), c.baseline.as_str()), ("fast", "never"));
    for d in [&c.final_success, &c.auc] {
        assert_eq!(d.verdict, report::Verdict::Supported, "{d:?}");
        assert!(d.holm.unwrap() >= d.p.unwrap(), "{d:?}");
    }
    // Every seed of fast reached the threshold before any of never: 2 of the 20 labellings
    // of 3 against 3 seeds are as extreme, p 0.1: no test of so few seeds reaches 5 %.
    assert_eq!(c.episodes.verdict, report::Verdict::Inconclusive);
    assert!((c.episodes.test.unwrap().p - 0.1).abs() < 1e-12);
    assert!(c.first_solved.is_none(), "no evaluations");
    let line = c.line();
    println!("{line}");
    assert!(
        line.starts_with(
            "claim: fast vs never: final success +0.90 (95 % CI of the difference [+0.47, +1.00], \
             Welch t, df 2.0; p 0.012, Holm 0.036) — supported; AUC +0.80"
        ),
        "{line}"
    );
    assert!(
        line.ends_with(
            "total episodes to threshold: median 10 [9, 11] vs ≥30 (Kaplan–Meier; reached by 3 \
             of 3 vs 0 of 3 seeds; log-rank, exact over seed labels: p 0.100, Holm 0.100) — \
             inconclusive (no ordering of so few seeds reaches 5 %)"
        ),
        "{line}"
    );
    let power = c.power_line();
    assert!(
        power.starts_with("power: at the spread these seeds show, 3 vs 3 seeds resolve 0."),
        "{power}"
    );

    let md = fs::read_to_string(out.join("summary.md")).unwrap();
    // To read the whole report: KCAC_KEEP_REPORT=/some/dir cargo test --test report_runs
    if let Some(keep) = std::env::var_os("KCAC_KEEP_REPORT") {
        fs::create_dir_all(&keep).unwrap();
        fs::write(Path::new(&keep).join("comparison_summary.md"), &md).unwrap();
    }
    assert!(md.contains("## Claims"), "{md}");
    assert!(md.contains("these lines hold 3 tests"), "{md}");
    assert!(md.contains(&format!("\n{line}\n\n{power}\n")), "{md}");
    assert!(
        md.contains("| fast | 3 | 1.00 [no spread] | 0.90 ["),
        "{md}"
    );
    assert!(
        md.contains(
            "| never | 3 | 0.10 [0.00, 0.53] | 0.10 [0.00, 0.53] | 0 of 3 seeds | — | ≥30 |"
        ),
        "{md}"
    );
    assert!(out.join("profile.png").exists());
    assert!(md.contains("| fast | 3 | 4 | 6 ± 1 | 4 + 6 = 10 |"), "{md}");
    assert!(md.contains("| 2 | 4 | 30 | 7 | 11 |"), "{md}");
    assert!(md.contains("| 0 | 0 | 30 | — | ≥30 (censored) |"), "{md}");

    let mut rows = csv::Reader::from_path(out.join("comparison.csv")).unwrap();
    let headers = rows.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
    let get = |row: usize, col: &str| {
        rows[row]
            .get(headers.iter().position(|h| h == col).unwrap())
            .unwrap()
            .to_string()
    };
    assert_eq!(rows.len(), 2);
    assert_eq!(get(0, "label"), "fast");
    assert_eq!(get(0, "seeds"), "3");
    assert_eq!(get(0, "final_mean"), "1.0");
    assert_eq!(get(0, "reached"), "3");
    assert_eq!(get(0, "episodes_reached_mean"), "10.0");
    assert_eq!(get(0, "episodes_lower_bound"), "false");
    assert_eq!(get(1, "label"), "never");
    assert_eq!(get(1, "reached"), "0");
    assert_eq!(get(1, "episodes_reached_mean"), "");
    assert_eq!(get(1, "episodes_mean"), "30.0");
    assert_eq!(get(1, "episodes_lower_bound"), "true");

    // Deterministic: the same report again, byte for byte.
    let again = report::report(&[fast, never], &opts).unwrap();
    assert_eq!(again.markdown, r.markdown);
}

#[test]
fn the_cli_prints_claims_against_the_chosen_baseline() {
    use cli_support::{kcacc, stdout, text};
    let dir = tempfile::tempdir().unwrap();
    let (fast, never) = two_arms(dir.path());
    let out = dir.path().join("rep");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "report",
            fast.to_str().unwrap(),
            never.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--window",
            "5",
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        kcacc(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    // By default the first run is the baseline.
    let o = run(&[]);
    assert!(o.status.success(), "{}", text(&o));
    let claim = stdout(&o)
        .lines()
        .find(|l| l.starts_with("claim: "))
        .map(String::from);
    let claim = claim.unwrap_or_else(|| panic!("a claim line: {}", text(&o)));
    assert!(
        claim.starts_with("claim: never vs fast: final success −0.90"),
        "{claim}"
    );
    assert!(claim.contains("— contradicted"), "{claim}");
    assert!(out.join("comparison.csv").exists());

    let o = run(&["--compare", "never", "--threshold", "0.9"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        stdout(&o).contains("\nclaim: fast vs never: final success +0.90"),
        "{}",
        text(&o)
    );
    // 5 of the last 5 solved: target episodes 7, 8, 9.
    assert!(
        stdout(&o).contains("| fast | 3 | 4 | 8 ± 1 | 4 + 8 = 12 |"),
        "{}",
        text(&o)
    );

    let o = run(&["--budgets", "60,120"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        stdout(&o).contains("\n## Learnability\n")
            && stdout(&o).contains("eval success @ 120 [95 % CI] |"),
        "{}",
        text(&o)
    );
    let o = run(&["--budgets", "60,0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("positive"), "{}", text(&o));

    let o = run(&["--compare", "nobody"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("`fast`, `never`"), "{}", text(&o));
    let o = run(&["--threshold", "1.5"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("fraction"), "{}", text(&o));
}

#[test]
fn runs_can_be_labelled_by_their_directories() {
    let dir = tempfile::tempdir().unwrap();
    let (fast, never) = two_arms(dir.path());
    // Two arms of one curriculum, told apart by where they were run.
    let (a, b) = (dir.path().join("arm_a"), dir.path().join("arm_b"));
    std::fs::rename(&fast, &a).unwrap();
    std::fs::rename(&never, &b).unwrap();
    let mut opts = ReportOptions::new(dir.path().join("report"));
    opts.window = Some(5);
    opts.label_by_dir = true;
    opts.baseline = Some("arm_b".into());
    let r = report::report(&[a, b], &opts).unwrap();
    let summary = std::fs::read_to_string(dir.path().join("report/summary.md")).unwrap();
    assert!(summary.contains("claim: arm_a vs arm_b"), "{summary}");
    assert!(!summary.contains("claim: fast"), "{summary}");
    assert_eq!(r.arms.len(), 2);
}

#[test]
fn the_seeds_of_one_arm_run_in_two_directories_are_pooled() {
    let dir = tempfile::tempdir().unwrap();
    let seeds = |n: usize, v: f64| vec![vec![v; 30]; n];
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    write_run(&a, "arm", 0, &seeds(2, 1.0));
    write_run(&b, "arm", 0, &seeds(2, 0.0));
    // b's seeds are 0 and 1 too: pooling them would count a seed twice.
    let mut opts = ReportOptions::new(dir.path().join("r1"));
    opts.merge_seeds = true;
    let e = report::report(&[a.clone(), b.clone()], &opts).unwrap_err();
    assert!(e.to_string().contains("both hold seed 0"), "{e}");
    // Renumber b's seeds to 2 and 3: one arm of 4 seeds, mean final success 0.5.
    for (from, to) in [(1, 3), (0, 2)] {
        std::fs::rename(b.join(format!("seed_{from}")), b.join(format!("seed_{to}"))).unwrap();
        let csv = b.join(format!("seed_{to}/episodes.csv"));
        let text = std::fs::read_to_string(&csv).unwrap();
        let fixed: String = text
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == 0 {
                    format!("{l}\n")
                } else {
                    format!("{to}{}\n", &l[l.find(',').unwrap()..])
                }
            })
            .collect();
        std::fs::write(&csv, fixed).unwrap();
    }
    let plan = std::fs::read_to_string(b.join("plan.json")).unwrap();
    assert!(plan.contains("\"seeds\": [0, 1]"), "{plan}");
    std::fs::write(
        b.join("plan.json"),
        plan.replace("\"seeds\": [0, 1]", "\"seeds\": [2, 3]"),
    )
    .unwrap();
    let r = report::report(&[a, b], &opts).unwrap();
    assert_eq!(r.arms.len(), 1);
    let fin = r.arms[0].final_success.unwrap();
    assert!((fin.estimate - 0.5).abs() < 1e-9, "{fin:?}");
    assert_eq!(r.summaries[0].seeds.len(), 4);
}

#[test]
fn first_solved_evaluations_are_compared_with_the_log_rank_test() {
    let dir = tempfile::tempdir().unwrap();
    let (early, late) = (dir.path().join("early"), dir.path().join("late"));
    // 4 seeds each, 4 pre-training and 30 target episodes, an evaluation round every 5 target
    // episodes (30 target-stage steps): early solves at round
    // 1 or 2 (30 or 60 target-stage steps), late at round 5 or never.
    write_run(&early, "early", 4, &vec![vec![0.0; 30]; 4]);
    write_run(&late, "late", 4, &vec![vec![0.0; 30]; 4]);
    write_evals(&early, 4, &[vec![2, 2], vec![0, 2], vec![2, 2], vec![0, 1]]);
    write_evals(
        &late,
        4,
        &[
            vec![0, 0, 0, 0, 1],
            vec![0; 6],
            vec![0, 0, 0, 0, 2],
            vec![0; 6],
        ],
    );
    let mut opts = ReportOptions::new(dir.path().join("report"));
    opts.baseline = Some("late".into());
    let r = report::report(&[early, late], &opts).unwrap();
    let c = &r.claims[0];
    let f = c.first_solved.as_ref().expect("both arms have evaluations");
    // Every early seed solved before any late one: 2 of the 70 labellings, p 0.029.
    let lr = f.test.unwrap();
    assert!(lr.exact && (lr.p - 2.0 / 70.0).abs() < 1e-12, "{lr:?}");
    assert_eq!(f.verdict, report::Verdict::Supported);
    // Final success and AUC are all 0 in both arms: the permutation test, p 1.
    assert_eq!(c.final_success.p, Some(1.0));
    assert_eq!(c.final_success.verdict, report::Verdict::Inconclusive);
    let line = c.line();
    assert!(
        line.contains(
            "final success +0.00 (no spread in either arm: no interval; exact permutation test \
             over seed labels, p 1.000, Holm 1.000) — inconclusive"
        ),
        "{line}"
    );
    assert!(
        line.contains(
            "; target-stage steps to the first solved evaluation: median 45 [30, 60] vs ≥180 \
             [150, ≥180] (Kaplan–Meier; log-rank, exact over seed labels: p 0.029, Holm 0.086) \
             — supported"
        ),
        "{line}"
    );
    // Neither arm reached the training threshold: no events, no test; the family is the
    // other 3, and Holm multiplies the smallest p by 3.
    assert!(c.episodes.test.is_none());
    assert!(
        r.markdown.contains("these lines hold 3 tests"),
        "{}",
        r.markdown
    );
}

#[test]
fn paired_claims_set_seed_against_seed() {
    use cli_support::{kcacc, text};
    let dir = tempfile::tempdir().unwrap();
    // Five seeds that differ far more from each other than the arms do: every seed of
    // `tuned` solves 0.15-0.25 more than the same seed of `plain`.
    let plain: [f64; 5] = [0.1, 0.5, 0.3, 0.75, 0.2];
    let gain = [0.2, 0.25, 0.15, 0.2, 0.22];
    let (a, b) = (dir.path().join("tuned"), dir.path().join("plain"));
    write_run(
        &a,
        "tuned",
        0,
        &plain
            .iter()
            .zip(gain)
            .map(|(p, g)| vec![p + g; 30])
            .collect::<Vec<_>>(),
    );
    write_run(&b, "plain", 0, &plain.map(|p| vec![p; 30]));
    let mut opts = ReportOptions::new(dir.path().join("welch"));
    opts.window = Some(5);
    opts.baseline = Some("plain".into());
    let welch = report::report(&[a.clone(), b.clone()], &opts).unwrap();
    assert_eq!(
        welch.claims[0].final_success.verdict,
        report::Verdict::Inconclusive,
        "{}",
        welch.claims[0].line()
    );
    opts.out = dir.path().join("paired");
    opts.pairing = report::Pairing::BySeed;
    let r = report::report(&[a.clone(), b.clone()], &opts).unwrap();
    let c = &r.claims[0];
    // Differences 0.2, 0.25, 0.15, 0.2, 0.22: mean 0.204, sd 0.0365, ± 2.776 × 0.0163.
    let ci = c.final_success.ci.unwrap();
    assert_eq!(ci.method, report::Method::Paired { df: 4.0 });
    assert!((ci.estimate - 0.204).abs() < 1e-9 && (ci.lo - 0.1587).abs() < 1e-3);
    assert_eq!(c.final_success.verdict, report::Verdict::Supported);
    assert_eq!(c.auc.verdict, report::Verdict::Supported);
    let line = c.line();
    assert!(
        line.starts_with(
            "claim: tuned vs plain: final success +0.20 (95 % CI of the difference [+0.16, \
             +0.25], paired t over 5 seeds, df 4; p < 0.001, Holm"
        ),
        "{line}"
    );
    let power = c.power_line();
    assert!(
        power.starts_with(
            "power: at the spread of the seeds' differences, 5 seeds paired resolve 0.06 in \
             final success (SD of the seeds' differences 0.04)"
        ),
        "{power}"
    );
    let md = fs::read_to_string(dir.path().join("paired/summary.md")).unwrap();
    assert!(md.contains("95 % paired t interval"), "{md}");
    assert!(md.contains(&format!("\n{line}\n")), "{md}");

    // The CLI: the same claim; arms of other seeds are refused, naming both seed lists.
    let o = kcacc(&[
        "report",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--compare",
        "plain",
        "--window",
        "5",
        "--paired",
        "--no-render",
        "--out",
        dir.path().join("cli").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains(&line), "{}", text(&o));
    let short = dir.path().join("short");
    write_run(
        &short,
        "short",
        0,
        &plain[..4].iter().map(|&p| vec![p; 30]).collect::<Vec<_>>(),
    );
    let o = kcacc(&[
        "report",
        short.to_str().unwrap(),
        b.to_str().unwrap(),
        "--compare",
        "plain",
        "--paired",
        "--no-render",
        "--out",
        dir.path().join("cli2").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains(
            "--paired sets seed against seed, but `short` ran seeds 0, 1, 2, 3 and the \
             baseline `plain` ran 0, 1, 2, 3, 4"
        ),
        "{}",
        text(&o)
    );
}

#[test]
fn auc_between_target_stages_of_different_lengths_is_not_a_verdict() {
    let dir = tempfile::tempdir().unwrap();
    // `long` trains its target stage 40 episodes, `short` 30: final success compares the
    // last 5 of each, AUC would average different spans of training.
    let (long, short) = (dir.path().join("long"), dir.path().join("short"));
    let good = |n: usize, s: usize| (0..n).map(|i| if i < 2 + s { 0.0 } else { 1.0 }).collect();
    write_run(
        &long,
        "long",
        0,
        &(0..3).map(|s| good(40, s)).collect::<Vec<_>>(),
    );
    write_run(
        &short,
        "short",
        0,
        &[vec![0.0; 30], vec![0.0; 30], vec![0.3; 30]],
    );
    let mut opts = ReportOptions::new(dir.path().join("report"));
    opts.window = Some(5);
    opts.baseline = Some("short".into());
    let r = report::report(&[long, short], &opts).unwrap();
    let c = &r.claims[0];
    assert_eq!(c.final_success.verdict, report::Verdict::Supported);
    assert!(c.auc.ci.unwrap().above_zero(), "{:?}", c.auc);
    assert_eq!(c.auc.verdict, report::Verdict::Inconclusive);
    assert!(
        c.line()
            .contains("— inconclusive (target stages of different lengths: not like for like)"),
        "{}",
        c.line()
    );
}
