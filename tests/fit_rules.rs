//! `kcacc rules fit` on synthetic sweeps: real sweep directories (`kcacc sweep --slurm`)
//! whose run directories are written with known success curves, so that the best length and
//! params per similarity band are known. The fit recovers them; its intervals widen as the
//! seeds shrink; censored runs rank below runs that reach the threshold; bad input is a
//! clear error or warning; the emitted rules check clean, compile a plan, and `explain`
//! shows their evidence. The emitted text of one fixture is pinned in
//! `tests/golden/fit/near_far.kcac` (bless with `KCAC_BLESS=1 cargo test --test fit_rules`).

mod cli_support;
mod fit_support;

use cli_support::{kcacc, stderr, stdout, text};
use fit_support::{fixture, flat_curve, step_curve, write_run, write_sweep, JobRef};
use kcac::fit::{self, Evidence, FitOptions, Objective};
use std::path::{Path, PathBuf};

/// Per-seed noise of a curve's first solved episode: +1, −1, +1, …
fn noise(seed: u64) -> i64 {
    if seed % 2 == 0 {
        1
    } else {
        -1
    }
}

/// The target curve of 30 episodes solved from `from` (shifted by the seed's noise).
fn curve(from: i64, seed: u64) -> Vec<f64> {
    step_curve(30, (from + noise(seed)) as usize)
}

/// near → target: (5, fast) is best by far, (2, slow) never reaches the threshold.
fn near_curves(job: &JobRef) -> Vec<Vec<f64>> {
    let pre: usize = job.get("near.episodes").unwrap().parse().unwrap();
    let target = match (pre, job.get("target.params").unwrap()) {
        (2, "fast") => curve(15, job.seed),
        (2, _) => flat_curve(30),
        (5, "fast") => curve(8, job.seed),
        _ => curve(12, job.seed),
    };
    vec![vec![0.0; pre], target]
}

/// far → target: the short pre-training (2) is best.
fn far_curves(job: &JobRef) -> Vec<Vec<f64>> {
    let pre: usize = job.get("far.episodes").unwrap().parse().unwrap();
    let target = if pre == 2 {
        curve(6, job.seed)
    } else {
        curve(10, job.seed)
    };
    vec![vec![0.0; pre], target]
}

struct Fixture {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
    file: PathBuf,
}

fn setup(seeds: &[u64]) -> Fixture {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_path_buf();
    let file = fixture(&dir, seeds);
    Fixture {
        _tmp: tmp,
        dir,
        file,
    }
}

impl Fixture {
    /// Write sweep `name` into `sub` with every job's curves from `curves`.
    fn sweep(&self, name: &str, sub: &str, curves: impl Fn(&JobRef) -> Vec<Vec<f64>>) -> PathBuf {
        let out = self.dir.join(sub);
        for job in write_sweep(&self.file, name, &out) {
            write_run(&job, &curves(&job), true);
        }
        out
    }
}

fn opts(objective: Objective) -> FitOptions {
    FitOptions {
        objective,
        ..FitOptions::default()
    }
}

/// The evidence comments with their wrapped lines joined.
fn unwrapped(rules: &str) -> String {
    rules.replace("\n  /// ", " ")
}

fn fitted(f: &fit::Fit, k: usize) -> &fit::BandFit {
    match &f.bands[k].evidence {
        Evidence::Fitted(b) => b,
        other => panic!("band {k} is not fitted: {other:?}"),
    }
}

#[test]
fn the_fit_recovers_the_best_length_and_params_per_band() {
    let fx = setup(&[0, 1, 2, 3]);
    let near = fx.sweep("near_grid", "near", near_curves);
    let far = fx.sweep("far_grid", "far", far_curves);
    for objective in [
        Objective::TotalToThreshold,
        Objective::Auc,
        Objective::Final,
    ] {
        // `final` at 20 episodes in all: (5, fast) has solved 8 of its last 10 target
        // episodes, (2, fast) 4 (at the default budget, 32, both have solved all 10).
        let o = FitOptions {
            budget: (objective == Objective::Final).then_some(20),
            ..opts(objective)
        };
        let f = fit::fit(&[near.clone(), far.clone()], &o).unwrap();
        assert_eq!(f.target, "target");
        assert_eq!(f.metric, "cosine");
        assert_eq!(f.bands.len(), 2, "{objective:?}");
        // cosine 0.408 (far) and 0.816 (near): the edge between them.
        assert_eq!(f.bands[0].hi.text, "0.61");
        assert_eq!(
            (f.bands[0].after_episodes, f.bands[0].next.as_str()),
            (2, "fast"),
            "{objective:?}: far band"
        );
        assert_eq!(
            (f.bands[1].after_episodes, f.bands[1].next.as_str()),
            (5, "fast"),
            "{objective:?}: near band"
        );
        let near_band = fitted(&f, 1);
        assert_eq!(near_band.candidates.len(), 4);
        assert_eq!(near_band.runs, 4);
        assert_eq!(near_band.seeds, 16);
        assert!(
            near_band.comparison.as_ref().unwrap().distinguishable,
            "{objective:?}: 4 seeds tell 21 from 25 episodes apart"
        );
    }
    // The totals themselves: (5, fast) reaches 9 of the last 10 solved at its 8 ± 1 + 8th
    // episode, after 5 of pre-training.
    let f = fit::fit(&[near, far], &opts(Objective::TotalToThreshold)).unwrap();
    let best = &fitted(&f, 1).candidates[0];
    assert_eq!(best.values.iter().sum::<f64>() / 4.0, 21.0);
    assert_eq!(best.reached, 4);
    assert!(f.warnings.is_empty(), "{:?}", f.warnings);
}

#[test]
fn intervals_widen_as_seeds_shrink() {
    let width = |seeds: &[u64]| {
        let fx = setup(seeds);
        let near = fx.sweep("near_grid", "near", near_curves);
        let f = fit::fit(&[near], &opts(Objective::TotalToThreshold)).unwrap();
        let e = fitted(&f, 0).candidates[0].objective.unwrap();
        assert_eq!(e.n, seeds.len());
        e.hi - e.lo
    };
    let (six, two) = (width(&[0, 1, 2, 3, 4, 5]), width(&[0, 1]));
    assert!(two > six, "2 seeds: {two}, 6 seeds: {six}");
}

#[test]
fn censored_runs_rank_below_runs_that_reach_the_threshold() {
    let fx = setup(&[0, 1, 2]);
    // After 2 episodes of pre-training the target is never solved: 32 episodes run, fewer
    // than the 5 + 20 + 8 = 33 of the longer pre-training, which does get there.
    let far = fx.sweep("far_grid", "far", |job| {
        let pre: usize = job.get("far.episodes").unwrap().parse().unwrap();
        let target = if pre == 2 {
            flat_curve(30)
        } else {
            step_curve(30, 20)
        };
        vec![vec![0.0; pre], target]
    });
    let f = fit::fit(&[far], &opts(Objective::TotalToThreshold)).unwrap();
    let band = fitted(&f, 0);
    assert_eq!(f.bands[0].after_episodes, 5);
    let (best, runner) = (&band.candidates[0], &band.candidates[1]);
    assert_eq!((best.reached, runner.reached), (3, 0));
    assert!(
        runner.values.iter().sum::<f64>() < best.values.iter().sum::<f64>(),
        "the censored lower bound is the smaller number"
    );
    let c = band.comparison.as_ref().unwrap();
    assert!(!c.distinguishable);
    let rules = unwrapped(&fit::emit::rules_kcac(&f));
    assert!(
        rules.contains("runner-up: after 2 episodes, next fast: ≥ 32 [32, 32] episodes, 0 of 3 seeds reached (censored)"),
        "{rules}"
    );
    assert!(rules.contains("distinguishable at 3 seeds: no"), "{rules}");
}

fn golden(name: &str, actual: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden/fit")
        .join(name);
    let bless =
        std::env::var_os("KCAC_BLESS").is_some() && std::env::var("CI").as_deref() != Ok("true");
    if bless {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, actual).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with KCAC_BLESS=1)", path.display()));
    assert!(
        expected == actual,
        "{} differs (bless with KCAC_BLESS=1):\n{actual}",
        path.display()
    );
}

#[test]
fn the_emitted_rules_are_pinned_for_a_fixed_fixture() {
    let fx = setup(&[0, 1, 2]);
    let near = fx.sweep("near_grid", "near", near_curves);
    let far = fx.sweep("far_grid", "far", far_curves);
    let f = fit::fit(&[near, far], &opts(Objective::TotalToThreshold)).unwrap();
    golden("near_far.kcac", &fit::emit::rules_kcac(&f));
}

#[test]
fn fit_to_a_file_checks_clean_compiles_a_plan_and_explain_shows_the_evidence() {
    let fx = setup(&[0, 1, 2]);
    let near = fx.sweep("near_grid", "near", near_curves);
    let far = fx.sweep("far_grid", "far", far_curves);
    let out = fx.dir.join("rules").join("fitted.kcac");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let o = kcacc(&[
        "rules",
        "fit",
        near.to_str().unwrap(),
        far.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        stderr(&o).contains("wrote rules `fitted` (2 arms)"),
        "{}",
        text(&o)
    );
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.starts_with("import \"../fit.kcac\"\n"), "{written}");
    let o = kcacc(&["check", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));

    // A curriculum that leaves the pre-training length and the target's params to them.
    let cur = fx.dir.join("rules").join("use.kcac");
    std::fs::write(
        &cur,
        "import \"fitted.kcac\"\n\ncurriculum by_fit {\n  rules fitted\n  default slow\n  \
         stage near\n  stage target for 30 episodes\n}\n",
    )
    .unwrap();
    let o = kcacc(&["plan", cur.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let plan: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(plan["stages"][0]["max_episodes"], 5);
    assert_eq!(plan["stages"][1]["params"]["name"], "fast");
    let doc = plan["stages"][0]["provenance"][0]["origin"]["doc"]
        .as_str()
        .unwrap();
    assert!(
        doc.starts_with("evidence: sim 0.816 (near → target, sweep near_grid)"),
        "{doc}"
    );

    let o = kcacc(&["explain", cur.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let e = stdout(&o);
    assert!(
        e.contains("fires `similarity >= 0.61 => after 5 episodes, next fast`"),
        "{e}"
    );
    assert!(
        e.contains("          /// evidence: sim 0.816 (near → target, sweep near_grid)"),
        "{e}"
    );
    assert!(
        e.contains("          /// chosen: after 5 episodes, next fast: 21 ["),
        "{e}"
    );
    assert!(
        e.contains("          /// distinguishable at 3 seeds: "),
        "{e}"
    );

    // JSON: the same as data.
    let o = kcacc(&[
        "rules",
        "fit",
        near.to_str().unwrap(),
        far.to_str().unwrap(),
        "--format",
        "json",
        "--objective",
        "total_to_threshold",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["bands"][1]["after_episodes"], 5);
    assert_eq!(j["bands"][1]["evidence"]["kind"], "fitted");
    assert_eq!(j["bands"][1]["evidence"]["candidates"][0]["reached"], 3);
}

#[test]
fn edges_leave_empty_bands_to_the_nearest_band_and_say_so() {
    let fx = setup(&[0, 1]);
    let near = fx.sweep("near_grid", "near", near_curves);
    let far = fx.sweep("far_grid", "far", far_curves);
    let f = fit::fit(
        &[near, far],
        &FitOptions {
            edges: Some(vec!["0.3".into(), "0.5".into(), "0.7".into()]),
            ..FitOptions::default()
        },
    )
    .unwrap();
    let arms: Vec<(u32, &str)> = f
        .bands
        .iter()
        .map(|b| (b.after_episodes, b.next.as_str()))
        .collect();
    assert_eq!(arms, [(2, "fast"), (2, "fast"), (2, "fast"), (5, "fast")]);
    // [0, 0.3) and [0.5, 0.7) have no runs: 0.408 is nearer to both than 0.816.
    assert_eq!(f.bands[0].evidence, Evidence::Borrowed { band: 1 });
    assert_eq!(f.bands[2].evidence, Evidence::Borrowed { band: 1 });
    let rules = fit::emit::rules_kcac(&f);
    assert_eq!(
        rules
            .matches(
                "/// no runs in this band: it takes the arm of the nearest band with runs (band 2,"
            )
            .count(),
        2,
        "{rules}"
    );
    assert!(
        rules.contains("  similarity in 0.5..0.7  => after 2 episodes, next fast\n"),
        "{rules}"
    );
}

#[test]
fn bad_input_is_a_clear_error_or_a_warning_naming_the_runs() {
    let fx = setup(&[0, 1]);
    let near = fx.sweep("near_grid", "near", near_curves);
    let run = |args: &[&str]| {
        let mut all = vec!["rules", "fit"];
        all.extend_from_slice(args);
        kcacc(&all)
    };

    // Not a sweep directory.
    let empty = fx.dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = run(&[empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        stderr(&o).contains("is not a sweep directory: it has no sweep.json"),
        "{}",
        text(&o)
    );

    // A sweep that varies nothing.
    let flat = fx.sweep("flat_grid", "flat", |job| {
        vec![vec![0.0; 2], curve(10, job.seed)]
    });
    let o = run(&[flat.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        stderr(&o).contains("nothing to fit: `flat_grid`"),
        "{}",
        text(&o)
    );
    // ... next to one that does: a warning.
    let o = run(&[near.to_str().unwrap(), flat.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        stderr(&o).contains(
            "sweep `flat_grid` varies neither a pre-training length nor the next stage's params"
        ),
        "{}",
        text(&o)
    );

    // Runs of different target tasks.
    let other = fx.sweep("other_target", "other", |job| {
        let n: usize = job.get("far.episodes").unwrap().parse().unwrap();
        vec![flat_curve(n)]
    });
    let o = run(&[near.to_str().unwrap(), other.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let e = stderr(&o);
    assert!(e.contains("the runs have different target tasks"), "{e}");
    assert!(e.contains("`far`: ") && e.contains("`target`: "), "{e}");
    assert!(e.contains("far.episodes=10"), "{e}");

    // Unfinished runs only.
    let fx2 = setup(&[0, 1]);
    let out = fx2.dir.join("running");
    for job in write_sweep(&fx2.file, "near_grid", &out) {
        write_run(&job, &[vec![0.0; 2], flat_curve(3)], false);
    }
    let o = run(&[out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        stderr(&o).contains("no run has a result to fit yet"),
        "{}",
        text(&o)
    );
    assert!(
        stderr(&o).contains("seeds 0, 1 are unfinished (left out)"),
        "{}",
        text(&o)
    );

    // Partly finished: the unfinished seeds are named and left out.
    let fx3 = setup(&[0, 1]);
    let out = fx3.dir.join("partly");
    for job in write_sweep(&fx3.file, "near_grid", &out) {
        let finished = job.seed == 0;
        write_run(&job, &near_curves(&job), finished);
    }
    let o = run(&[out.to_str().unwrap(), "--objective", "auc"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        stderr(&o).contains("seed 1 is unfinished (left out)"),
        "{}",
        text(&o)
    );
    assert!(
        stderr(&o).contains("one seed per value, so no two values can be told apart"),
        "{}",
        text(&o)
    );
    assert!(
        stdout(&o).contains("distinguishable at 1 seed: no"),
        "{}",
        text(&o)
    );

    // Bad options.
    let o = run(&[near.to_str().unwrap(), "--edges", "0.5,0.3"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        stderr(&o).contains("--edges must increase: 0.3 after 0.5"),
        "{}",
        text(&o)
    );
    let o = run(&[near.to_str().unwrap(), "--edges", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = run(&[near.to_str().unwrap(), "--name", "9x"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));

    // --out may not replace the sweeps' source file.
    let before = std::fs::read_to_string(&fx.file).unwrap();
    let o = run(&[near.to_str().unwrap(), "--out", fx.file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        stderr(&o).contains("that is the sweeps' source file"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read_to_string(&fx.file).unwrap(), before);

    // A failed fit writes nothing.
    let target = fx.dir.join("never.kcac");
    let o = run(&[flat.to_str().unwrap(), "--out", target.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!target.exists());
}

#[test]
fn against_reads_the_grid_through_written_rules() {
    let fx = setup(&[0, 1, 2, 3]);
    let near = fx.sweep("near_grid", "near", near_curves);
    let far = fx.sweep("far_grid", "far", far_curves);
    let dirs = [near.clone(), far.clone()];
    let with = |name: &str| FitOptions {
        against: Some(name.into()),
        ..opts(Objective::TotalToThreshold)
    };

    // `guess` says (5, fast) at both similarities: the fit's choice at 0.816, the runner-up
    // at 0.408, where (2, fast) is best and clearly so.
    let f = fit::fit(&dirs, &with("guess")).unwrap();
    let a = f.against.as_ref().unwrap();
    assert_eq!(a.rules, "guess");
    assert!(a.at.ends_with("fit.kcac:28"), "{}", a.at);
    assert_eq!(a.transfers.len(), 2);
    let far_t = a.transfers.iter().find(|t| t.from == "far").unwrap();
    let near_t = a.transfers.iter().find(|t| t.from == "near").unwrap();
    assert_eq!(far_t.band, 0);
    assert_eq!(far_t.arm, "similarity < 0.6 => after 5 episodes, next fast");
    assert_eq!((far_t.rank, far_t.values, far_t.matching), (Some(2), 2, 1));
    let c = far_t.comparison.as_ref().unwrap();
    assert!(c.distinguishable, "{c:?}");
    assert_eq!((near_t.rank, near_t.values), (Some(1), 4));
    assert!(near_t.comparison.is_none());

    // A length no sweep ran: nothing to rank; an arm without `next` allows every params set.
    let f = fit::fit(&dirs, &with("off_grid")).unwrap();
    let a = f.against.unwrap();
    assert!(a
        .transfers
        .iter()
        .all(|t| t.rank.is_none() && t.matching == 0));

    // The CLI prints it as each arm's evidence; an unknown name lists the rules there are.
    let o = kcacc(&[
        "rules",
        "fit",
        near.to_str().unwrap(),
        far.to_str().unwrap(),
        "--against",
        "guess",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let rules = unwrapped(&stdout(&o));
    assert!(
        rules.contains(
            "against `guess` (" 
        ) && rules.contains(
            "sim 0.408 (far → target) fires `similarity < 0.6 => after 5 episodes, next fast`: \
             after 5 episodes, next fast, ranked 2 of 2: "
        ),
        "{rules}"
    );
    assert!(
        rules.contains("the chosen value against it: distinguishable at 4 seeds: yes"),
        "{rules}"
    );
    assert!(
        rules.contains(
            "fires `similarity >= 0.6 => after 5 episodes, next fast`: that is the chosen value"
        ),
        "{rules}"
    );
    let o = kcacc(&["rules", "fit", near.to_str().unwrap(), "--against", "nope"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        stderr(&o).contains("no `rules nope` in the sweeps' source files or their imports (their rules: guess, off_grid)"),
        "{}",
        text(&o)
    );
}
