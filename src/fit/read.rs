//! Reading sweeps for a fit: every grid point's plan and runs, turned into observations of
//! one transfer each (the similarity of its two tasks, the earlier stage's length, the later
//! stage's params set) with one objective value per seed.

use super::{FitError, FitOptions, Objective};
use crate::plan::{load_plan, Plan, Transition};
use crate::report::{read_run, summarize, RunData, SeedSummary};
use crate::sweep::layout::SweepDir;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// One sweep as read.
#[derive(Debug, Clone)]
pub struct SweepRead {
    pub dir: PathBuf,
    pub sweep: String,
    /// The root `.kcac` file as the sweep recorded it (relative to where it was run).
    pub source: String,
    pub points: Vec<PointRead>,
}

/// One grid point: its plan, its runs and their per-seed accounting.
#[derive(Debug, Clone)]
pub struct PointRead {
    /// `grasp_r.episodes=10,reach_r.params=reduced` (the point directory's name).
    pub label: String,
    pub dir: PathBuf,
    pub plan: Plan,
    pub run: RunData,
    pub seeds: Vec<SeedSummary>,
}

/// One seed's objective value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub seed: u64,
    pub value: f64,
    /// For `total_to_threshold`: the seed reached the threshold (otherwise `value` is the
    /// episodes it ran, a lower bound). Always true for the other objectives.
    pub reached: bool,
}

/// One transfer of one grid point: the values the rules would set and the seeds' results.
#[derive(Debug, Clone)]
pub struct Observation {
    pub sweep: String,
    pub point: String,
    pub from: String,
    pub to: String,
    pub similarity: f64,
    /// The earlier stage's length (`after N episodes`).
    pub length: u32,
    /// The later stage's params set (`next P`); `default` is the built-in default.
    pub params: String,
    pub samples: Vec<Sample>,
}

/// What the fit reads: observations and the facts every run must agree on.
#[derive(Debug, Clone)]
pub struct Reading {
    pub sweeps: Vec<SweepRead>,
    pub observations: Vec<Observation>,
    pub target: String,
    pub metric: String,
    pub window: u32,
    pub budget: Option<u32>,
    pub warnings: Vec<String>,
}

fn not_a_sweep(dir: &Path, what: impl Into<String>) -> FitError {
    FitError::NotASweep {
        dir: dir.to_path_buf(),
        what: what.into(),
    }
}

/// Every grid point of one sweep directory with its plan and runs.
pub fn read_sweep(dir: &Path) -> Result<SweepRead, FitError> {
    let sweep = SweepDir::new(dir);
    if !dir.is_dir() {
        return Err(not_a_sweep(dir, "no such directory"));
    }
    if !sweep.manifest_path().is_file() {
        return Err(not_a_sweep(
            dir,
            "it has no sweep.json (is it a `kcacc sweep --local` or `--slurm` directory?)",
        ));
    }
    let manifest = sweep
        .read_manifest()
        .map_err(|e| not_a_sweep(dir, e.to_string()))?;
    let mut points = Vec::new();
    for p in &manifest.points {
        let pdir = dir.join(&p.dir);
        let plan = load_plan(&pdir.join("plan.json")).map_err(|e| FitError::Input {
            what: format!("sweep `{}`, point {}: {e}", manifest.sweep, pdir.display()),
        })?;
        let run = read_run(&pdir).map_err(|e| FitError::Input {
            what: format!("sweep `{}`: {e}", manifest.sweep),
        })?;
        let label = Path::new(&p.dir)
            .file_name()
            .map_or_else(|| p.dir.clone(), |n| n.to_string_lossy().into_owned());
        points.push(PointRead {
            label,
            dir: pdir,
            plan,
            run,
            seeds: Vec::new(),
        });
    }
    if points.is_empty() {
        return Err(not_a_sweep(dir, "its manifest lists no grid points"));
    }
    Ok(SweepRead {
        dir: dir.to_path_buf(),
        sweep: manifest.sweep,
        source: manifest.source.file,
        points,
    })
}

fn similarity(plan: &Plan, a: &str, b: &str) -> Option<f64> {
    let s = &plan.similarity;
    let i = s.tasks.iter().position(|t| t == a)?;
    let j = s.tasks.iter().position(|t| t == b)?;
    s.matrix.get(i)?.get(j).copied()
}

/// The first `budget` episodes of a seed (all stages, in order): the mean success of the
/// last `window` target-stage episodes among them, 0 when the target stage had not begun.
fn success_at_budget(run: &RunData, seed: u64, budget: u32, window: u32) -> Option<f64> {
    let data = run.seeds.iter().find(|s| s.seed == seed)?;
    if data.episodes.len() < budget as usize {
        return None;
    }
    let target = run.stages.len();
    let succ: Vec<f64> = data.episodes[..budget as usize]
        .iter()
        .filter(|e| e.stage == target)
        .map(|e| e.success)
        .collect();
    let from = succ.len().saturating_sub(window.max(1) as usize);
    let last = &succ[from..];
    Some(if last.is_empty() {
        0.0
    } else {
        last.iter().sum::<f64>() / last.len() as f64
    })
}

/// Read every sweep, check that they agree (one target task, one similarity metric) and
/// turn every varied transfer of every grid point into an observation.
pub fn read_all(dirs: &[PathBuf], opts: &FitOptions) -> Result<Reading, FitError> {
    if dirs.is_empty() {
        return Err(FitError::Usage("no sweep directories given".into()));
    }
    let mut sweeps: Vec<SweepRead> = dirs
        .iter()
        .map(|d| read_sweep(d))
        .collect::<Result<_, _>>()?;
    let mut warnings = Vec::new();

    // One target task, one metric.
    let mut targets: BTreeSet<(String, String)> = BTreeSet::new();
    let mut metrics: BTreeSet<(String, String)> = BTreeSet::new();
    for s in &sweeps {
        for p in &s.points {
            let target = p.plan.stages.last().map_or("", |st| st.task.as_str());
            targets.insert((target.to_string(), p.dir.display().to_string()));
            metrics.insert((
                p.plan.similarity.metric.clone(),
                p.dir.display().to_string(),
            ));
        }
    }
    let distinct = |set: &BTreeSet<(String, String)>| {
        set.iter()
            .map(|(k, _)| k.clone())
            .collect::<BTreeSet<String>>()
    };
    let list = |set: &BTreeSet<(String, String)>| {
        let mut lines = Vec::new();
        for key in distinct(set) {
            let runs: Vec<&str> = set
                .iter()
                .filter(|(k, _)| *k == key)
                .map(|(_, d)| d.as_str())
                .collect();
            lines.push(format!("`{key}`: {}", runs.join(", ")));
        }
        lines.join("; ")
    };
    if distinct(&targets).len() > 1 {
        return Err(FitError::Input {
            what: format!(
                "the runs have different target tasks, and a fit is for one target (fit each \
                 target's sweeps separately): {}",
                list(&targets)
            ),
        });
    }
    if distinct(&metrics).len() > 1 {
        return Err(FitError::Input {
            what: format!(
                "the runs' similarities are of different metrics, and rules have one: {}",
                list(&metrics)
            ),
        });
    }
    let target = distinct(&targets).into_iter().next().unwrap_or_default();
    let metric = distinct(&metrics).into_iter().next().unwrap_or_default();
    let window = opts
        .window
        .or_else(|| {
            sweeps[0].points[0]
                .run
                .stages
                .last()
                .and_then(|s| s.success_window)
        })
        .unwrap_or(10)
        .max(1);

    // Per-seed accounting, and what is not there yet.
    for s in &mut sweeps {
        for p in &mut s.points {
            p.seeds = summarize(&p.run, &p.label, window, opts.threshold).seeds;
            if !p.run.missing_seeds.is_empty() {
                let seeds: Vec<String> = p.run.missing_seeds.iter().map(u64::to_string).collect();
                let (which, has) = seeds_phrase(&seeds, "has", "have");
                warnings.push(format!(
                    "{}: {which} {has} no results yet (left out)",
                    p.dir.display()
                ));
            }
        }
    }

    // The budget of `final`: the shortest finished seed's total episodes.
    let budget = match opts.objective {
        Objective::Final => match opts.budget {
            Some(b) => Some(b),
            None => {
                let shortest = sweeps
                    .iter()
                    .flat_map(|s| &s.points)
                    .flat_map(|p| &p.seeds)
                    .filter(|x| x.finished)
                    .map(|x| x.total_episodes)
                    .min();
                match shortest {
                    Some(b) => Some(b),
                    None => return Err(no_finished(&sweeps)),
                }
            }
        },
        _ => None,
    };

    let mut observations = Vec::new();
    for s in &sweeps {
        let n_stages = s.points[0].plan.stages.len();
        let mut varied = 0;
        for i in 0..n_stages.saturating_sub(1) {
            let values: BTreeSet<(u32, String)> = s
                .points
                .iter()
                .filter_map(|p| pair_values(&p.plan, i))
                .collect();
            if values.len() < 2 {
                continue;
            }
            varied += 1;
            for p in &s.points {
                let (from, to) = (&p.plan.stages[i].task, &p.plan.stages[i + 1].task);
                let Some((length, params)) = pair_values(&p.plan, i) else {
                    warnings.push(format!(
                        "{}: stage {} (`{from}`) ends on a metric, so its length is not a \
                         value the rules set (left out)",
                        p.dir.display(),
                        i + 1
                    ));
                    continue;
                };
                let Some(sim) = similarity(&p.plan, from, to) else {
                    return Err(FitError::Input {
                        what: format!(
                            "{}: the plan has no similarity of `{from}` and `{to}`",
                            p.dir.display()
                        ),
                    });
                };
                let samples = samples(p, opts, window, budget, &mut warnings);
                observations.push(Observation {
                    sweep: s.sweep.clone(),
                    point: p.label.clone(),
                    from: from.clone(),
                    to: to.clone(),
                    similarity: sim,
                    length,
                    params,
                    samples,
                });
            }
        }
        if varied == 0 {
            warnings.push(format!(
                "{}: sweep `{}` varies neither a pre-training length nor the next stage's \
                 params (a `stage T for [..]` or `stage T with [..]` axis), so it has nothing \
                 to choose between (left out)",
                s.dir.display(),
                s.sweep
            ));
        } else if varied > 1 {
            warnings.push(format!(
                "{}: sweep `{}` varies {varied} transfers; each is fitted with the others' \
                 values pooled",
                s.dir.display(),
                s.sweep
            ));
        }
    }
    if observations.is_empty() {
        return Err(FitError::Input {
            what: format!(
                "no sweep varies a pre-training length or the next stage's params, so there \
                 is nothing to fit: {}",
                sweeps
                    .iter()
                    .map(|s| format!("`{}` ({})", s.sweep, s.dir.display()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    if observations.iter().all(|o| o.samples.is_empty()) {
        let FitError::Input { what } = no_finished(&sweeps) else {
            unreachable!("no_finished is an input error")
        };
        let mut seen = BTreeSet::new();
        let lines: Vec<String> = warnings
            .iter()
            .filter(|w| seen.insert(w.as_str()))
            .map(|w| format!("\n  {w}"))
            .collect();
        return Err(FitError::Input {
            what: format!("{what}{}", lines.concat()),
        });
    }
    Ok(Reading {
        sweeps,
        observations,
        target,
        metric,
        window,
        budget,
        warnings,
    })
}

fn no_finished(sweeps: &[SweepRead]) -> FitError {
    FitError::Input {
        what: format!(
            "no run has a result to fit yet (every seed is unfinished or not started): {}",
            sweeps
                .iter()
                .map(|s| format!("`{}` ({})", s.sweep, s.dir.display()))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Stage `i`'s written length and stage `i + 1`'s params set: what an arm for the pair sets.
/// `None` for a stage that ends on a metric.
fn pair_values(plan: &Plan, i: usize) -> Option<(u32, String)> {
    let st = plan.stages.get(i)?;
    let next = plan.stages.get(i + 1)?;
    match st.transition {
        Transition::Episodes { episodes } => Some((episodes, next.params.name.clone())),
        Transition::Metric { .. } => None,
    }
}

/// A grid point's per-seed objective values; seeds whose value is not known yet are left
/// out with a warning.
fn samples(
    p: &PointRead,
    opts: &FitOptions,
    window: u32,
    budget: Option<u32>,
    warnings: &mut Vec<String>,
) -> Vec<Sample> {
    let mut out = Vec::new();
    let mut pending = Vec::new();
    for s in &p.seeds {
        let sample = match opts.objective {
            Objective::TotalToThreshold => match s.total_to_threshold {
                Some(t) => Some(Sample {
                    seed: s.seed,
                    value: f64::from(t),
                    reached: true,
                }),
                None if s.finished => Some(Sample {
                    seed: s.seed,
                    value: f64::from(s.total_episodes),
                    reached: false,
                }),
                None => None,
            },
            Objective::Auc => match (s.finished, s.auc) {
                (true, Some(auc)) if s.total_episodes > 0 => Some(Sample {
                    seed: s.seed,
                    value: auc * f64::from(s.target_episodes) / f64::from(s.total_episodes),
                    reached: true,
                }),
                (true, None) => Some(Sample {
                    seed: s.seed,
                    value: 0.0,
                    reached: true,
                }),
                _ => None,
            },
            Objective::Final => {
                let b = budget.expect("final has a budget");
                success_at_budget(&p.run, s.seed, b, window).map(|v| Sample {
                    seed: s.seed,
                    value: v,
                    reached: true,
                })
            }
        };
        match sample {
            Some(x) if x.value.is_finite() => out.push(x),
            _ => pending.push(s.seed.to_string()),
        }
    }
    if !pending.is_empty() {
        let why = match opts.objective {
            Objective::Final => {
                let (which, has) = seeds_phrase(&pending, "has", "have");
                format!(
                    "{which} {has} run fewer than the budget of {} episodes",
                    budget.unwrap_or(0)
                )
            }
            _ => {
                let (which, is) = seeds_phrase(&pending, "is", "are");
                format!("{which} {is} unfinished")
            }
        };
        warnings.push(format!("{}: {why} (left out)", p.dir.display()));
    }
    out
}

/// `("seed 3", "is")` or `("seeds 3, 4", "are")`.
fn seeds_phrase(seeds: &[String], one: &'static str, many: &'static str) -> (String, &'static str) {
    match seeds {
        [one_seed] => (format!("seed {one_seed}"), one),
        _ => (format!("seeds {}", seeds.join(", ")), many),
    }
}
