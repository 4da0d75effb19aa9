//! Expansion: a sweep's grid to jobs, each a full plan and one seed.
//!
//! Each grid point is compiled from the base curriculum with the point's axis values
//! applied *before* M runs (see [`PlanCompiler`]), so that values M derives from them
//! (the next stage's params, a stage's rule-given length) stay consistent. Every point is
//! compiled before anything runs; a value that makes an invalid curriculum fails the whole
//! expansion, naming the jobs it came from.

use super::id::{job_id, JobId};
use super::spec::{settings_text, GridPoint, Setting};
use crate::check::model::Sweep;
use crate::plan::{Plan, Source};
use std::fmt;

/// Compiles the base curriculum with one grid point's values applied.
pub trait PlanCompiler {
    /// The plan of `point` (with every seed the job should run), or why it is invalid
    /// (one message per problem).
    fn compile(&self, spec: &Sweep, point: &GridPoint) -> Result<Plan, Vec<String>>;
}

impl<F> PlanCompiler for F
where
    F: Fn(&Sweep, &GridPoint) -> Result<Plan, Vec<String>>,
{
    fn compile(&self, spec: &Sweep, point: &GridPoint) -> Result<Plan, Vec<String>> {
        self(spec, point)
    }
}

/// One job: one grid point, one seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Position in the job list (the Slurm array index).
    pub index: usize,
    pub id: JobId,
    /// The grid point it belongs to.
    pub point: usize,
    pub seed: u64,
    pub settings: Vec<Setting>,
    /// The plan this job runs; its `seeds` is `[seed]`.
    pub plan: Plan,
}

/// An axis as listed in the manifest.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AxisSummary {
    pub key: String,
    pub values: Vec<String>,
}

/// A sweep, expanded.
#[derive(Debug, Clone, PartialEq)]
pub struct Expansion {
    pub sweep: String,
    pub curriculum: String,
    pub source: Source,
    pub axes: Vec<AxisSummary>,
    pub seeds: Vec<u64>,
    /// Point-major, seed-minor.
    pub jobs: Vec<Job>,
}

/// A grid point whose plan could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct PointFailure {
    pub point: usize,
    pub settings: Vec<Setting>,
    /// The job indices this point would have had.
    pub jobs: std::ops::Range<usize>,
    pub errors: Vec<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ExpandError {
    /// An axis has no values (the checker reports this first; here for hand-built specs).
    EmptyGrid { sweep: String },
    /// Some grid points make invalid curricula.
    Invalid {
        sweep: String,
        failures: Vec<PointFailure>,
        points: usize,
    },
    /// Neither the sweep nor its base curriculum names a seed.
    NoSeeds { sweep: String },
    /// Two jobs would run exactly the same thing.
    Duplicate {
        sweep: String,
        id: JobId,
        first: String,
        second: String,
    },
}

impl fmt::Display for ExpandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExpandError::EmptyGrid { sweep } => write!(f, "sweep `{sweep}` has an axis without values: no jobs"),
            ExpandError::Invalid { sweep, failures, points } => {
                write!(
                    f,
                    "sweep `{sweep}`: {} of {points} grid point{} make{} an invalid curriculum; nothing was run",
                    failures.len(),
                    if *points == 1 { "" } else { "s" },
                    if failures.len() == 1 { "s" } else { "" },
                )?;
                for fl in failures {
                    let jobs = if fl.jobs.len() == 1 {
                        format!("job #{}", fl.jobs.start)
                    } else {
                        format!("jobs #{}–#{}", fl.jobs.start, fl.jobs.end - 1)
                    };
                    let settings = if fl.settings.is_empty() { "the base curriculum".into() } else { settings_text(&fl.settings) };
                    write!(f, "\n  {jobs} ({settings}):")?;
                    for e in &fl.errors {
                        write!(f, "\n    {e}")?;
                    }
                }
                Ok(())
            }
            ExpandError::NoSeeds { sweep } => {
                write!(f, "sweep `{sweep}` has no seeds: add `seeds N` to the sweep or to its curriculum")
            }
            ExpandError::Duplicate { sweep, id, first, second } => write!(
                f,
                "sweep `{sweep}`: `{first}` and `{second}` give the same job ({id}); drop one of the values"
            ),
        }
    }
}

impl std::error::Error for ExpandError {}

/// Every job of a sweep, or every grid point that cannot be compiled.
pub fn expand(spec: &Sweep, compiler: &dyn PlanCompiler) -> Result<Expansion, ExpandError> {
    let points = spec.points();
    if points.is_empty() {
        return Err(ExpandError::EmptyGrid {
            sweep: spec.name.clone(),
        });
    }
    let mut plans = Vec::with_capacity(points.len());
    let mut failures = Vec::new();
    // Job indices are known only once seeds are; a failed point still gets the range it
    // would have had, assuming every point has as many seeds as the first good one.
    for point in &points {
        match compiler.compile(spec, point) {
            Ok(plan) => plans.push(Some(plan)),
            Err(errors) => {
                plans.push(None);
                failures.push(PointFailure {
                    point: point.index,
                    settings: spec.settings(point),
                    jobs: 0..0,
                    errors,
                });
            }
        }
    }
    let seeds: Vec<u64> = match (&spec.seeds, plans.iter().flatten().next()) {
        (Some(s), _) => s.clone(),
        (None, Some(plan)) => plan.seeds.clone(),
        (None, None) => Vec::new(),
    };
    if !failures.is_empty() {
        let per_point = seeds.len().max(1);
        for fl in &mut failures {
            fl.jobs = fl.point * per_point..(fl.point + 1) * per_point;
        }
        return Err(ExpandError::Invalid {
            sweep: spec.name.clone(),
            failures,
            points: points.len(),
        });
    }
    if seeds.is_empty() {
        return Err(ExpandError::NoSeeds {
            sweep: spec.name.clone(),
        });
    }

    let mut jobs: Vec<Job> = Vec::with_capacity(points.len() * seeds.len());
    let mut seen: std::collections::HashMap<JobId, usize> = std::collections::HashMap::new();
    let mut source = None;
    for (point, plan) in points.iter().zip(plans.into_iter().flatten()) {
        source.get_or_insert_with(|| plan.source.clone());
        let settings = spec.settings(point);
        for &seed in &seeds {
            let mut plan = plan.clone();
            plan.seeds = vec![seed];
            let id = job_id(&plan, seed);
            let index = jobs.len();
            if let Some(&other) = seen.get(&id) {
                let describe = |s: &[Setting], seed: u64| {
                    format!("{} seed={seed}", settings_text(s))
                        .trim()
                        .to_string()
                };
                return Err(ExpandError::Duplicate {
                    sweep: spec.name.clone(),
                    id,
                    first: describe(&jobs[other].settings, jobs[other].seed),
                    second: describe(&settings, seed),
                });
            }
            seen.insert(id.clone(), index);
            jobs.push(Job {
                index,
                id,
                point: point.index,
                seed,
                settings: settings.clone(),
                plan,
            });
        }
    }
    Ok(Expansion {
        sweep: spec.name.clone(),
        curriculum: spec.curriculum.clone(),
        source: source.expect("at least one point compiled"),
        axes: spec
            .axes
            .iter()
            .map(|a| AxisSummary {
                key: a.key(),
                values: a.values().iter().map(ToString::to_string).collect(),
            })
            .collect(),
        seeds,
        jobs,
    })
}

impl Expansion {
    /// `sweep `NAME`: 6 jobs (3 grid points × 2 seeds)`.
    pub fn summary(&self) -> String {
        let points = self.jobs.last().map_or(0, |j| j.point + 1);
        let s = |n: usize| if n == 1 { "" } else { "s" };
        format!(
            "sweep `{}`: {} job{} ({points} grid point{} × {} seed{})",
            self.sweep,
            self.jobs.len(),
            s(self.jobs.len()),
            s(points),
            self.seeds.len(),
            s(self.seeds.len())
        )
    }

    /// `--list`: one line per job — index, id, seed, axis values.
    pub fn listing(&self) -> String {
        let width = self.jobs.len().saturating_sub(1).to_string().len();
        let mut out = String::new();
        for j in &self.jobs {
            let settings = settings_text(&j.settings);
            let line = format!(
                "{:>width$}  {}  seed={}  {}",
                j.index, j.id, j.seed, settings
            );
            out.push_str(line.trim_end());
            out.push('\n');
        }
        out
    }
}
