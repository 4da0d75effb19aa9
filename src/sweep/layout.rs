//! A sweep directory: the jobs' plans, the manifest, the jobs' run directories.
//!
//! ```text
//! DIR/sweep.json          the manifest: the sweep, its axes and seeds, one entry per job
//! DIR/jobs.tsv            index, id, seed, plan, run dir — one line per job (for the array script)
//! DIR/plans/<id>.json     each job's plan (its `seeds` is the job's seed)
//! DIR/jobs/<id>/          each job's run directory (`kcacc run … --out`)
//! DIR/points/<values>/    per grid point, for the report: the point's plan with all its
//!                         seeds, and seed_<s> linked to each job's results
//! DIR/points.tsv          index, point directory, job ids — one line per grid point
//! DIR/logs/               one log per job (local) or per array task (Slurm)
//! DIR/report/             the combined report: one line per grid point, seeds pooled
//! ```
//!
//! Paths inside the manifest are relative to DIR, so a directory can be moved as a whole.
//! Job directories are named by job id: re-expanding after changing one axis value keeps
//! every other job's directory and results.

use super::expand::{AxisSummary, Expansion, Job};
use super::id::JobId;
use super::spec::Setting;
use crate::plan::{Plan, Source};
use crate::rundir::RunDir;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

pub const MANIFEST_JSON: &str = "sweep.json";
pub const JOBS_TSV: &str = "jobs.tsv";
pub const PLANS_DIR: &str = "plans";
pub const JOBS_DIR: &str = "jobs";
pub const LOGS_DIR: &str = "logs";
pub const REPORT_DIR: &str = "report";
pub const POINTS_DIR: &str = "points";
pub const POINTS_TSV: &str = "points.tsv";

/// The manifest's schema version.
pub const MANIFEST_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub kcac_sweep: u32,
    pub sweep: String,
    pub curriculum: String,
    pub source: Source,
    pub axes: Vec<AxisSummary>,
    pub seeds: Vec<u64>,
    pub jobs: Vec<ManifestJob>,
    /// One per grid point, in grid order.
    pub points: Vec<ManifestPoint>,
}

/// A grid point's report view: a run directory in the shape `kcacc report` reads (a plan
/// with every seed of the point), whose `seed_<s>` entries link to the jobs' results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestPoint {
    pub index: usize,
    pub settings: Vec<Setting>,
    /// Relative to the sweep directory; named by the point's values (the report's label).
    pub dir: String,
    /// The point's jobs, in seed order.
    pub jobs: Vec<JobId>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestJob {
    pub index: usize,
    pub id: JobId,
    pub seed: u64,
    pub point: usize,
    pub settings: Vec<Setting>,
    /// The plan file, relative to the sweep directory.
    pub plan: String,
    /// The run directory, relative to the sweep directory.
    pub dir: String,
}

/// A sweep directory could not be written or read.
#[derive(Debug)]
pub struct LayoutError {
    pub action: String,
    pub path: PathBuf,
    pub message: String,
}

impl fmt::Display for LayoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "cannot {} {}: {}",
            self.action,
            self.path.display(),
            self.message
        )
    }
}

impl std::error::Error for LayoutError {}

fn io_err(action: &str, path: &Path, e: io::Error) -> LayoutError {
    LayoutError {
        action: action.to_string(),
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Where one job's files are, as absolute-or-as-given paths.
#[derive(Debug, Clone, PartialEq)]
pub struct JobPaths {
    pub index: usize,
    pub id: JobId,
    pub seed: u64,
    pub settings: Vec<Setting>,
    pub plan: PathBuf,
    pub dir: PathBuf,
    pub log: PathBuf,
}

#[derive(Debug, Clone)]
pub struct SweepDir {
    root: PathBuf,
}

impl SweepDir {
    pub fn new(root: impl Into<PathBuf>) -> SweepDir {
        SweepDir { root: root.into() }
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn manifest_path(&self) -> PathBuf {
        self.root.join(MANIFEST_JSON)
    }

    pub fn report_dir(&self) -> PathBuf {
        self.root.join(REPORT_DIR)
    }

    pub fn logs_dir(&self) -> PathBuf {
        self.root.join(LOGS_DIR)
    }

    pub fn job_paths(&self, job: &ManifestJob) -> JobPaths {
        JobPaths {
            index: job.index,
            id: job.id.clone(),
            seed: job.seed,
            settings: job.settings.clone(),
            plan: self.root.join(&job.plan),
            dir: self.root.join(&job.dir),
            log: self.root.join(LOGS_DIR).join(format!("{}.log", job.id)),
        }
    }

    /// Write every job's plan, the manifest and `jobs.tsv`. Refuses a directory that holds
    /// another sweep's manifest, or files that are not a sweep's. Existing job directories
    /// are left alone (that is how results survive re-expansion).
    pub fn write(&self, exp: &Expansion) -> Result<Manifest, LayoutError> {
        self.check_owner(&exp.sweep)?;
        for sub in [PLANS_DIR, JOBS_DIR, LOGS_DIR] {
            let p = self.root.join(sub);
            fs::create_dir_all(&p).map_err(|e| io_err("create", &p, e))?;
        }
        let manifest = manifest_of(exp);
        for (job, entry) in exp.jobs.iter().zip(&manifest.jobs) {
            write_if_changed(
                &self.root.join(&entry.plan),
                plan_json(&job.plan).as_bytes(),
            )?;
        }
        let mut json =
            serde_json::to_string_pretty(&manifest).expect("a manifest always serialises");
        json.push('\n');
        write_if_changed(&self.manifest_path(), json.as_bytes())?;
        write_if_changed(&self.root.join(JOBS_TSV), jobs_tsv(&manifest).as_bytes())?;
        self.write_points(exp, &manifest)?;
        write_if_changed(
            &self.root.join(POINTS_TSV),
            points_tsv(&manifest).as_bytes(),
        )?;
        Ok(manifest)
    }

    /// The report views, rebuilt: `points/` holds only the current grid's points.
    fn write_points(&self, exp: &Expansion, m: &Manifest) -> Result<(), LayoutError> {
        let points = self.root.join(POINTS_DIR);
        fs::create_dir_all(&points).map_err(|e| io_err("create", &points, e))?;
        let current: Vec<&str> = m.points.iter().map(|p| p.dir.as_str()).collect();
        for entry in fs::read_dir(&points)
            .map_err(|e| io_err("read", &points, e))?
            .flatten()
        {
            let rel = format!("{POINTS_DIR}/{}", entry.file_name().to_string_lossy());
            if !current.contains(&rel.as_str()) {
                let p = entry.path();
                fs::remove_dir_all(&p).map_err(|e| io_err("remove", &p, e))?;
            }
        }
        for point in &m.points {
            let dir = self.root.join(&point.dir);
            fs::create_dir_all(&dir).map_err(|e| io_err("create", &dir, e))?;
            let first = exp
                .jobs
                .iter()
                .find(|j| j.id == point.jobs[0])
                .expect("a point has jobs");
            let mut plan = first.plan.clone();
            plan.seeds = m
                .jobs
                .iter()
                .filter(|j| point.jobs.contains(&j.id))
                .map(|j| j.seed)
                .collect();
            let run = RunDir::new(&dir);
            write_if_changed(&run.plan_path(), plan_json(&plan).as_bytes())?;
            for job in m.jobs.iter().filter(|j| point.jobs.contains(&j.id)) {
                let link = run.seed_dir(job.seed);
                // From points/<values>/ back to jobs/<id>/seed_<s>.
                let target = PathBuf::from("../..")
                    .join(&job.dir)
                    .join(RunDir::seed_dir_name(job.seed));
                link_to(&link, &target)?;
            }
        }
        Ok(())
    }

    pub fn read_manifest(&self) -> Result<Manifest, LayoutError> {
        let p = self.manifest_path();
        let text = fs::read_to_string(&p).map_err(|e| io_err("read", &p, e))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| LayoutError {
            action: "read".into(),
            path: p.clone(),
            message: e.to_string(),
        })?;
        if m.kcac_sweep > MANIFEST_VERSION {
            return Err(LayoutError {
                action: "read".into(),
                path: p,
                message: format!(
                    "manifest version {} is newer than this kcacc understands ({MANIFEST_VERSION})",
                    m.kcac_sweep
                ),
            });
        }
        Ok(m)
    }

    fn check_owner(&self, sweep: &str) -> Result<(), LayoutError> {
        if self.root.exists() && !self.root.is_dir() {
            return Err(LayoutError {
                action: "use".into(),
                path: self.root.clone(),
                message: "it is not a directory".into(),
            });
        }
        if self.manifest_path().exists() {
            let m = self.read_manifest()?;
            if m.sweep != sweep {
                return Err(LayoutError {
                    action: "use".into(),
                    path: self.root.clone(),
                    message: format!(
                        "it holds sweep `{}`, not `{sweep}`; choose another directory",
                        m.sweep
                    ),
                });
            }
            return Ok(());
        }
        let foreign: Vec<String> = match fs::read_dir(&self.root) {
            Ok(rd) => rd
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect(),
            Err(_) => Vec::new(),
        };
        if !foreign.is_empty() {
            let mut names = foreign;
            names.sort();
            return Err(LayoutError {
                action: "use".into(),
                path: self.root.clone(),
                message: format!(
                    "it is not empty and holds no {MANIFEST_JSON} (found {}); choose a new or empty directory",
                    names.join(", ")
                ),
            });
        }
        Ok(())
    }
}

/// A point's directory name: its values (`grasp.episodes=60,stack.params=lr_1e5`), or the
/// curriculum's name for a sweep without axes.
pub fn point_dir_name(settings: &[Setting], curriculum: &str) -> String {
    if settings.is_empty() {
        curriculum.to_string()
    } else {
        settings
            .iter()
            .map(Setting::to_string)
            .collect::<Vec<_>>()
            .join(",")
    }
}

pub fn manifest_of(exp: &Expansion) -> Manifest {
    let mut points: Vec<ManifestPoint> = Vec::new();
    for job in &exp.jobs {
        match points.last_mut() {
            Some(p) if p.index == job.point => p.jobs.push(job.id.clone()),
            _ => points.push(ManifestPoint {
                index: job.point,
                settings: job.settings.clone(),
                dir: format!(
                    "{POINTS_DIR}/{}",
                    point_dir_name(&job.settings, &exp.curriculum)
                ),
                jobs: vec![job.id.clone()],
            }),
        }
    }
    Manifest {
        kcac_sweep: MANIFEST_VERSION,
        sweep: exp.sweep.clone(),
        curriculum: exp.curriculum.clone(),
        source: exp.source.clone(),
        axes: exp.axes.clone(),
        seeds: exp.seeds.clone(),
        jobs: exp.jobs.iter().map(manifest_job).collect(),
        points,
    }
}

fn manifest_job(job: &Job) -> ManifestJob {
    ManifestJob {
        index: job.index,
        id: job.id.clone(),
        seed: job.seed,
        point: job.point,
        settings: job.settings.clone(),
        plan: format!("{PLANS_DIR}/{}.json", job.id),
        dir: format!("{JOBS_DIR}/{}", job.id),
    }
}

/// The plan file as `kcacc plan` writes it.
pub fn plan_json(plan: &Plan) -> String {
    crate::plan::plan_to_json(plan)
}

/// `index id seed plan dir`, tab-separated, with a header line; read by the array script.
pub fn jobs_tsv(m: &Manifest) -> String {
    let mut out = String::from("index\tid\tseed\tplan\tdir\n");
    for j in &m.jobs {
        out.push_str(&format!(
            "{}\t{}\t{}\t{}\t{}\n",
            j.index, j.id, j.seed, j.plan, j.dir
        ));
    }
    out
}

/// `index dir jobs` (job ids comma-separated), tab-separated, with a header line; read by
/// the collect script.
pub fn points_tsv(m: &Manifest) -> String {
    let mut out = String::from("index\tdir\tjobs\n");
    for p in &m.points {
        let jobs: Vec<&str> = p.jobs.iter().map(|j| j.0.as_str()).collect();
        out.push_str(&format!("{}\t{}\t{}\n", p.index, p.dir, jobs.join(",")));
    }
    out
}

/// A relative symbolic link at `link` to `target`, replacing what is there.
fn link_to(link: &Path, target: &Path) -> Result<(), LayoutError> {
    if fs::read_link(link).is_ok_and(|t| t == target) {
        return Ok(());
    }
    if fs::symlink_metadata(link).is_ok() {
        fs::remove_file(link).map_err(|e| io_err("replace", link, e))?;
    }
    #[cfg(unix)]
    std::os::unix::fs::symlink(target, link).map_err(|e| io_err("link", link, e))?;
    #[cfg(not(unix))]
    let _ = target;
    Ok(())
}

/// Write `bytes` to `path` through a temporary file, unless it already holds them.
pub fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<(), LayoutError> {
    if fs::read(path).map(|old| old == bytes).unwrap_or(false) {
        return Ok(());
    }
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir).map_err(|e| io_err("create", dir, e))?;
    }
    crate::atomic::write(path, bytes).map_err(|e| io_err("write", path, e))
}

/// `kcacc report DIR...`: the run directories behind the inputs, where a sweep directory
/// stands for its grid points' views (those that exist yet).
pub fn report_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut dirs = Vec::new();
    for input in inputs {
        let sweep = SweepDir::new(input);
        if !sweep.manifest_path().is_file() {
            dirs.push(input.clone());
            continue;
        }
        let manifest = sweep.read_manifest().map_err(|e| e.to_string())?;
        let points: Vec<PathBuf> = (manifest.points.iter())
            .map(|p| input.join(&p.dir))
            .filter(|d| d.is_dir())
            .collect();
        if points.is_empty() {
            return Err(format!(
                "{}: sweep `{}` has no grid point directories yet (run it with `kcacc sweep \
                 ... --local` or on Slurm first)",
                input.display(),
                manifest.sweep
            ));
        }
        dirs.extend(points);
    }
    Ok(dirs)
}
