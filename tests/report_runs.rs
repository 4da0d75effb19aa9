//! `report` over run directories written by the executor (with fakes): plots are written
//! and decodable, the tables hold the paper's accounting, and odd inputs are clear errors.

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
    two.stages[0].transition = Transition::Episodes { episodes: 4 };
    two.stages[1].transition = Transition::Episodes { episodes: 30 };
    two.seeds = vec![0, 1, 2];
    let mut direct = two.clone();
    direct.curriculum = "place_direct".into();
    direct.stages.remove(0);
    direct.stages[0].transition = metric(Cmp::Ge, "0.9", 5, 30);
    let (a, b) = (root.join("two"), root.join("direct"));
    for (plan, dir) in [(&two, &a), (&direct, &b)] {
        let mut o = RunOptions::new(dir);
        o.jobs = 2;
        run::run(plan, &agents, &envs, &o).unwrap();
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
        let s = report::summarize(&data, "x", 3);
        let mine = s.seeds.iter().find(|x| x.seed == seed.seed).unwrap();
        let expect = (3..=target.len())
            .find(|&e| target[e - 3..e].iter().sum::<f64>() / 3.0 >= data.solved_above);
        assert_eq!(mine.to_threshold, expect.map(|e| e as u32));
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
    let r = report::report(&[two.clone()], &ReportOptions::new(two.join("report"))).unwrap();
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
