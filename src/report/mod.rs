//! Reports from run directories: the target stage's success vs episode over seeds (mean and
//! spread, one line per curriculum, as the paper's Figures 6–15), evaluation curves, a
//! whole-curriculum view with stage boundaries, and markdown tables with the paper's
//! "60 + 900 + 540 = 1500 episodes" accounting, and the comparison between curricula:
//! final success and area under the success curve (Student's t intervals over seeds), total
//! episodes to the threshold (Kaplan–Meier medians), and one claim line per curriculum
//! against a baseline (Welch's t, log-rank, Holm's correction, the power line); the
//! learnability figures (steps to the first solved evaluation, evaluation success at
//! fixed step budgets, wall time and throughput of the target stage); and a performance
//! profile of final success (docs/running.md, "Statistics").

mod compare;
mod learnability;
mod plot;
mod read;
pub mod stats;
mod summary;
pub mod survival;
mod table;

pub use crate::text::duration;
pub use compare::{
    arm_stats, claim, claims, difference, episodes_difference, mean_difference, paired_difference,
    time_to_event, ArmStats, Claim, Difference, Pairing, TimeToEvent,
};
pub use learnability::{
    default_budgets, learnability, target_steps, Censored, Course, Learnability, SeedLearnability,
    RECENT_EVALS, TRAINING_BLOCK,
};
pub use plot::{Curve, Figure};
pub use read::{read_run, EpisodeRec, EvalRec, RunData, SeedData, StageInfo};
pub use stats::{Interval, Method, Verdict};
pub use summary::{first_reaching, solved, summarize, CurriculumSummary, MeanStd, SeedSummary};
pub use survival::{KaplanMeier, LogRank, Observation};

pub use crate::plan::Metric;

use crate::text::file_stem;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{} is not a run directory: {what}", dir.display())]
    NotARun { dir: PathBuf, what: String },
    #[error("{}, line {line}: {message}", path.display())]
    Csv {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("plotting failed: {0}")]
    Plot(String),
    #[error("no run directories given")]
    NoRuns,
    #[error("the threshold {0} is not a fraction of episodes solved (0 to 1)")]
    BadThreshold(f64),
    #[error("a budget of target-stage environment steps must be positive")]
    BadBudget,
    #[error("no run labelled `{label}` to compare against; the runs are: {labels}")]
    UnknownBaseline { label: String, labels: String },
    #[error(
        "--paired sets seed against seed, but `{arm}` ran seeds {arm_seeds} and the baseline \
         `{baseline}` ran {baseline_seeds}; compare runs of the same seeds, or leave out --paired"
    )]
    UnpairedSeeds {
        arm: String,
        baseline: String,
        arm_seeds: String,
        baseline_seeds: String,
    },
    #[error("{} and {} cannot be one arm: {what}", a.display(), b.display())]
    CannotMerge {
        a: PathBuf,
        b: PathBuf,
        what: String,
    },
}

/// The default threshold: half of the last W target-stage episodes solved.
pub const DEFAULT_THRESHOLD: f64 = 0.5;

/// The spread drawn around each mean line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Band {
    /// Mean ± one standard deviation over seeds.
    Std,
    /// Minimum to maximum over seeds.
    MinMax,
}

#[derive(Debug, Clone)]
pub struct ReportOptions {
    pub out: PathBuf,
    /// Episodes of the moving mean behind "to threshold" and "final success"; default: the
    /// target stage's success window if it has one, else 10.
    pub window: Option<u32>,
    /// Episodes of the trailing moving average applied to plotted curves; default: the
    /// window.
    pub smooth: Option<u32>,
    pub band: Band,
    /// The fraction of the last `window` target-stage episodes solved (success above the
    /// target task's `solved_above`) that counts as reaching the threshold.
    pub threshold: f64,
    /// The label (or run directory) of the run the others are compared against; default:
    /// the first.
    pub baseline: Option<String>,
    /// Target-stage environment steps at which the `## Learnability` section gives the
    /// recent evaluation success rate; default: [`default_budgets`].
    pub budgets: Option<Vec<u64>>,
    /// Label runs by their directory's name instead of their curriculum's.
    pub label_by_dir: bool,
    /// Treat runs of the same curriculum (same stages) as one arm: their seeds pooled.
    pub merge_seeds: bool,
    /// How the claims set each arm's seeds against the baseline's; [`Pairing::BySeed`]
    /// needs every arm to have run the baseline's seeds.
    pub pairing: Pairing,
}

impl ReportOptions {
    pub fn new(out: impl Into<PathBuf>) -> ReportOptions {
        ReportOptions {
            out: out.into(),
            window: None,
            smooth: None,
            band: Band::Std,
            threshold: DEFAULT_THRESHOLD,
            baseline: None,
            label_by_dir: false,
            merge_seeds: false,
            pairing: Pairing::Independent,
            budgets: None,
        }
    }
}

/// What a report wrote.
#[derive(Debug, Clone)]
pub struct Report {
    pub files: Vec<PathBuf>,
    pub markdown: String,
    pub summaries: Vec<CurriculumSummary>,
    /// Per run, in order.
    pub arms: Vec<ArmStats>,
    /// Every run but the baseline against it (empty for one run).
    pub claims: Vec<Claim>,
    /// Per run, in order: the `## Learnability` figures.
    pub learnability: Vec<Learnability>,
}

/// The default report directory: `RUN_DIR/report` for one run, `./report` for several.
pub fn default_out(dirs: &[PathBuf]) -> PathBuf {
    match dirs {
        [one] => crate::rundir::RunDir::new(one).report_dir(),
        _ => PathBuf::from("report"),
    }
}

/// The performance profile of an arm's final success (rliable, Agarwal et al. 2021): at
/// each τ in [0, 1] (steps of 0.002), the fraction of its seeds with final success above τ.
pub fn profile(s: &CurriculumSummary) -> Curve {
    let finals: Vec<f64> = s.seeds.iter().filter_map(|x| x.final_success).collect();
    let x: Vec<f64> = (0..=500).map(|i| f64::from(i) / 500.0).collect();
    let mean: Vec<f64> = x
        .iter()
        .map(|&t| {
            let above = finals.iter().filter(|&&v| v > t).count();
            if finals.is_empty() {
                0.0
            } else {
                above as f64 / finals.len() as f64
            }
        })
        .collect();
    Curve {
        label: format!("{} (n={})", s.label, finals.len()),
        lo: mean.clone(),
        hi: mean.clone(),
        x,
        mean,
    }
}

/// Trailing moving average over `w` values (fewer at the start).
pub fn smooth(values: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    let mut out = Vec::with_capacity(values.len());
    let mut sum = 0.0;
    for i in 0..values.len() {
        sum += values[i];
        if i >= w {
            sum -= values[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

/// Mean and band at each x over the series that have a value there.
fn aggregate(label: String, xs: Vec<f64>, per_x: Vec<Vec<f64>>, band: Band) -> Curve {
    let mut c = Curve {
        label,
        x: Vec::new(),
        mean: Vec::new(),
        lo: Vec::new(),
        hi: Vec::new(),
    };
    for (x, vals) in xs.into_iter().zip(per_x) {
        let Some(m) = MeanStd::of(&vals) else {
            continue;
        };
        let (lo, hi) = match band {
            Band::Std => (m.mean - m.std, m.mean + m.std),
            Band::MinMax => (
                vals.iter().copied().fold(f64::INFINITY, f64::min),
                vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ),
        };
        c.x.push(x);
        c.mean.push(m.mean);
        c.lo.push(lo);
        c.hi.push(hi);
    }
    c
}

/// A metric vs target-stage episode, each seed smoothed, aggregated over seeds.
pub fn target_curve(
    run: &RunData,
    label: &str,
    smooth_w: u32,
    band: Band,
    metric: Metric,
) -> Curve {
    let series: Vec<Vec<f64>> = run
        .seeds
        .iter()
        .map(|s| {
            smooth(
                &summary::target_episodes(run, s)
                    .iter()
                    .map(|e| metric_of(metric, e))
                    .collect::<Vec<_>>(),
                smooth_w as usize,
            )
        })
        .collect();
    let len = series.iter().map(Vec::len).max().unwrap_or(0);
    let per_x = (0..len)
        .map(|i| series.iter().filter_map(|s| s.get(i).copied()).collect())
        .collect();
    aggregate(
        format!("{label} (n={})", series.len()),
        (1..=len).map(|i| i as f64).collect(),
        per_x,
        band,
    )
}

/// Evaluation success vs target-stage episode (mean over each round's episodes).
pub fn eval_curve(run: &RunData, label: &str, band: Band) -> Curve {
    let n = run.stages.len();
    let mut xs: Vec<u32> = Vec::new();
    let per_seed: Vec<Vec<(u32, f64)>> = run
        .seeds
        .iter()
        .map(|s| {
            let mut rounds: Vec<u32> = s
                .evals
                .iter()
                .filter(|e| e.stage == n)
                .map(|e| e.eval)
                .collect();
            rounds.dedup();
            rounds
                .into_iter()
                .filter_map(|r| {
                    let eps: Vec<&EvalRec> = s.evals.iter().filter(|e| e.eval == r).collect();
                    let m = MeanStd::of(&eps.iter().map(|e| e.success).collect::<Vec<_>>())?;
                    Some((eps[0].stage_episode, m.mean))
                })
                .collect()
        })
        .collect();
    for s in &per_seed {
        xs.extend(s.iter().map(|(x, _)| *x));
    }
    xs.sort_unstable();
    xs.dedup();
    let per_x = xs
        .iter()
        .map(|x| {
            per_seed
                .iter()
                .filter_map(|s| s.iter().find(|(e, _)| e == x).map(|(_, v)| *v))
                .collect()
        })
        .collect();
    aggregate(
        format!("{label} (n={})", per_seed.len()),
        xs.iter().map(|&x| x as f64).collect(),
        per_x,
        band,
    )
}

/// A per-episode value of a run's logs.
fn metric_of(metric: Metric, e: &EpisodeRec) -> f64 {
    match metric {
        Metric::Success => e.success,
        // The episode return: the figure in which early learning shows before any success.
        Metric::Return => e.episode_return,
    }
}

/// A metric over the whole curriculum (each stage's own task), with stage boundaries.
pub fn stages_figure(
    run: &RunData,
    label: &str,
    smooth_w: u32,
    band: Band,
    metric: Metric,
) -> Figure {
    let series: Vec<Vec<f64>> = run
        .seeds
        .iter()
        .map(|s| {
            let mut out = Vec::new();
            for k in 1..=run.stages.len() {
                let vals: Vec<f64> = s
                    .episodes
                    .iter()
                    .filter(|e| e.stage == k)
                    .map(|e| metric_of(metric, e))
                    .collect();
                out.extend(smooth(&vals, smooth_w as usize));
            }
            out
        })
        .collect();
    let len = series.iter().map(Vec::len).max().unwrap_or(0);
    let per_x = (0..len)
        .map(|i| series.iter().filter_map(|s| s.get(i).copied()).collect())
        .collect();
    let curve = aggregate(
        format!("{label} (n={})", series.len()),
        (1..=len).map(|i| i as f64).collect(),
        per_x,
        band,
    );
    let markers = run
        .stages
        .iter()
        .enumerate()
        .filter_map(|(k, st)| {
            let starts: Vec<f64> = run
                .seeds
                .iter()
                .filter_map(|s| {
                    s.episodes
                        .iter()
                        .find(|e| e.stage == k + 1)
                        .map(|e| e.episode as f64)
                })
                .collect();
            MeanStd::of(&starts).map(|m| (m.mean, format!(" {}", st.task)))
        })
        .collect();
    let what = metric.as_str();
    Figure {
        title: format!("{label}: every stage, {what}"),
        x_label: "episode (all stages)".into(),
        y_label: format!("{what} of the stage's task (moving mean over {smooth_w})"),
        curves: vec![curve],
        markers,
        unit_y: metric == Metric::Success,
    }
}

fn labels(runs: &[RunData], by_dir: bool) -> Vec<String> {
    let dir_name = |r: &RunData| {
        r.dir
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default()
    };
    runs.iter()
        .map(|r| {
            if by_dir {
                return dir_name(r);
            }
            let dup = runs.iter().filter(|o| o.curriculum == r.curriculum).count() > 1;
            if dup {
                let name = r
                    .dir
                    .file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default();
                format!("{} ({name})", r.curriculum)
            } else {
                r.curriculum.clone()
            }
        })
        .collect()
}

/// Read `dirs`, write plots and `summary.md` into `opts.out`.
pub fn report(dirs: &[PathBuf], opts: &ReportOptions) -> Result<Report, ReportError> {
    if dirs.is_empty() {
        return Err(ReportError::NoRuns);
    }
    if !(0.0..=1.0).contains(&opts.threshold) {
        return Err(ReportError::BadThreshold(opts.threshold));
    }
    if opts.budgets.as_ref().is_some_and(|b| b.contains(&0)) {
        return Err(ReportError::BadBudget);
    }
    let runs: Vec<RunData> = dirs.iter().map(|d| read_run(d)).collect::<Result<_, _>>()?;
    let runs = if opts.merge_seeds {
        merge_arms(runs)?
    } else {
        runs
    };
    let labels = labels(&runs, opts.label_by_dir);
    let baseline = match &opts.baseline {
        None => 0,
        Some(b) => baseline_index(&runs, &labels, b)?,
    };
    if opts.pairing == Pairing::BySeed {
        same_seeds(&runs, &labels, baseline)?;
    }
    std::fs::create_dir_all(&opts.out).map_err(|source| ReportError::Io {
        path: opts.out.clone(),
        source,
    })?;
    let window = opts
        .window
        .or_else(|| runs[0].stages.last().and_then(|s| s.success_window))
        .unwrap_or(10)
        .max(1);
    let smooth_w = opts.smooth.unwrap_or(window).max(1);
    let target = runs[0]
        .stages
        .last()
        .map(|s| s.task.clone())
        .unwrap_or_default();
    let mut files = Vec::new();
    let mut plot_names = Vec::new();
    let band_name = match opts.band {
        Band::Std => "band: ± 1 std over seeds",
        Band::MinMax => "band: min–max over seeds",
    };

    // success.png and return.png: the metric's name is the file's name.
    for metric in [Metric::Success, Metric::Return] {
        let what = metric.as_str();
        let fig = Figure {
            title: format!("Target task {target}: training {what}"),
            x_label: format!("episode of the target stage ({band_name})"),
            y_label: format!("{what} (moving mean over {smooth_w} episodes)"),
            curves: runs
                .iter()
                .zip(&labels)
                .map(|(r, l)| target_curve(r, l, smooth_w, opts.band, metric))
                .collect(),
            markers: vec![],
            unit_y: metric == Metric::Success,
        };
        files.extend(plot::save(&fig, &opts.out, what)?);
        plot_names.push(format!("{what}.png"));
    }

    if runs.iter().any(|r| {
        r.seeds
            .iter()
            .any(|s| s.evals.iter().any(|e| e.stage == r.stages.len()))
    }) {
        let fig = Figure {
            title: format!("Target task {target}: deterministic evaluation"),
            x_label: format!("episode of the target stage ({band_name})"),
            y_label: "success (mean of the evaluation episodes)".into(),
            curves: runs
                .iter()
                .zip(&labels)
                .map(|(r, l)| eval_curve(r, l, opts.band))
                .collect(),
            markers: vec![],
            unit_y: true,
        };
        files.extend(plot::save(&fig, &opts.out, "eval_success")?);
        plot_names.push("eval_success.png".to_string());
    }
    for (r, l) in runs.iter().zip(&labels) {
        let mut figures = vec![("returns", Metric::Return)];
        if r.stages.len() > 1 {
            figures.push(("stages", Metric::Success));
        }
        for (prefix, metric) in figures {
            let stem = format!("{prefix}_{}", file_stem(l));
            files.extend(plot::save(
                &stages_figure(r, l, smooth_w, opts.band, metric),
                &opts.out,
                &stem,
            )?);
            plot_names.push(format!("{stem}.png"));
        }
    }

    let summaries: Vec<CurriculumSummary> = runs
        .iter()
        .zip(&labels)
        .map(|(r, l)| summarize(r, l, window, opts.threshold))
        .collect();
    let arms: Vec<ArmStats> = summaries.iter().map(arm_stats).collect();
    let mut budgets = opts
        .budgets
        .clone()
        .unwrap_or_else(|| default_budgets(&runs));
    budgets.sort_unstable();
    budgets.dedup();
    let learn: Vec<Learnability> = runs
        .iter()
        .zip(&labels)
        .map(|(r, l)| learnability(r, l, &budgets))
        .collect();
    let claims = claims(&summaries, &learn, baseline, opts.pairing);
    if summaries.len() > 1 {
        // rliable's performance profile: the fraction of each arm's seeds above τ.
        let fig = Figure {
            title: format!("Target task {target}: performance profile of final success"),
            x_label: "τ (final success: mean success of the last window of target episodes)".into(),
            y_label: "fraction of seeds with final success > τ".into(),
            curves: summaries.iter().map(profile).collect(),
            markers: vec![],
            unit_y: true,
        };
        files.extend(plot::save(&fig, &opts.out, "profile")?);
        plot_names.push("profile.png".to_string());
    }
    let csv_path = opts.out.join("comparison.csv");
    compare::write_csv(
        &csv_path,
        &arms
            .iter()
            .zip(&summaries)
            .zip(&runs)
            .zip(&learn)
            .map(|(((a, s), r), l)| (a.clone(), s, r.dir.clone(), l))
            .collect::<Vec<_>>(),
    )?;
    files.push(csv_path);
    let pairs: Vec<(RunData, CurriculumSummary)> =
        runs.into_iter().zip(summaries.iter().cloned()).collect();
    let markdown = table::markdown(&pairs, &arms, &claims, &learn, &plot_names);
    let md_path = opts.out.join("summary.md");
    crate::atomic::write(&md_path, markdown.as_bytes()).map_err(|source| ReportError::Io {
        path: md_path.clone(),
        source,
    })?;
    files.push(md_path);
    Ok(Report {
        files,
        markdown,
        summaries,
        arms,
        claims,
        learnability: learn,
    })
}

/// The run `name` stands for: its label, else its directory as given (or its last part).
/// Pool the seeds of runs of one curriculum (the first of them stands for the arm): the
/// seeds of an arm run in several directories, on several machines or at several times.
/// Their stages must be the same and no seed may appear twice.
fn merge_arms(runs: Vec<RunData>) -> Result<Vec<RunData>, ReportError> {
    let mut arms: Vec<RunData> = Vec::new();
    for run in runs {
        let Some(arm) = arms.iter_mut().find(|a| a.curriculum == run.curriculum) else {
            arms.push(run);
            continue;
        };
        let cannot = |what: String| ReportError::CannotMerge {
            a: arm.dir.clone(),
            b: run.dir.clone(),
            what,
        };
        if arm.stages != run.stages || arm.solved_above != run.solved_above {
            return Err(cannot("their stages differ".into()));
        }
        if let Some(s) = run
            .seeds
            .iter()
            .find(|s| arm.seeds.iter().any(|t| t.seed == s.seed))
        {
            return Err(cannot(format!("both hold seed {}", s.seed)));
        }
        arm.seeds.extend(run.seeds);
        arm.seeds.sort_by_key(|s| s.seed);
        arm.missing_seeds.extend(run.missing_seeds);
    }
    Ok(arms)
}

/// Paired claims need every run to have run exactly the baseline's seeds.
fn same_seeds(runs: &[RunData], labels: &[String], baseline: usize) -> Result<(), ReportError> {
    let seeds = |r: &RunData| {
        let mut s: Vec<u64> = r.seeds.iter().map(|s| s.seed).collect();
        s.sort_unstable();
        s
    };
    let list = |s: &[u64]| s.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
    let base = seeds(&runs[baseline]);
    for (i, r) in runs.iter().enumerate() {
        let own = seeds(r);
        if own != base {
            return Err(ReportError::UnpairedSeeds {
                arm: labels[i].clone(),
                baseline: labels[baseline].clone(),
                arm_seeds: list(&own),
                baseline_seeds: list(&base),
            });
        }
    }
    Ok(())
}

fn baseline_index(runs: &[RunData], labels: &[String], name: &str) -> Result<usize, ReportError> {
    labels
        .iter()
        .position(|l| l == name)
        .or_else(|| {
            runs.iter()
                .position(|r| r.dir == std::path::Path::new(name))
        })
        .or_else(|| {
            let by_dir: Vec<usize> = (0..runs.len())
                .filter(|&i| runs[i].dir.file_name().is_some_and(|n| n == name))
                .collect();
            match by_dir[..] {
                [one] => Some(one),
                _ => None,
            }
        })
        .ok_or_else(|| ReportError::UnknownBaseline {
            label: name.to_string(),
            labels: labels
                .iter()
                .map(|l| format!("`{l}`"))
                .collect::<Vec<_>>()
                .join(", "),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothing_is_trailing() {
        assert_eq!(smooth(&[1.0, 3.0, 5.0, 7.0], 2), vec![1.0, 2.0, 4.0, 6.0]);
        assert_eq!(smooth(&[2.0], 10), vec![2.0]);
    }
}
