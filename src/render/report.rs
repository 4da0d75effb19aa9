//! `kcacc report` with pictures: after the plots and tables, one deterministic evaluation
//! episode of every stage's final weights per run directory, drawn as a GIF in
//! `OUT/episodes/` and embedded in `summary.md` beside the curves.
//!
//! `report` itself knows nothing of the simulator; this layer runs the episodes
//! ([`super::front::record_episode`]) and adds their section to the report's markdown.

use super::frames::RenderOptions;
use super::front::{record_episode, write_atomic, write_records, Outputs, RenderError};
use crate::report::{self, Report, ReportError, ReportOptions};
use crate::run::eval_seed;
use crate::run::rollout::Policy;
use crate::rundir::{RunDir, STAGE_WEIGHTS};
use crate::text::file_stem;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The heading of the episodes' section in `summary.md`.
pub const SECTION: &str = "## What the policies do";
/// The directory under the report's output that holds the animations.
pub const EPISODES_DIR: &str = "episodes";

#[derive(Debug, thiserror::Error)]
pub enum ReportRenderError {
    #[error("{0}")]
    Report(#[from] ReportError),
    #[error("{}: cannot read its plan: {what}", dir.display())]
    Plan { dir: PathBuf, what: String },
    #[error(
        "{}: stage {stage} ({task}): {source} (`kcacc report --no-render` leaves the episodes out)",
        dir.display()
    )]
    Render {
        dir: PathBuf,
        stage: usize,
        task: String,
        source: RenderError,
    },
}

impl ReportRenderError {
    /// The report's own errors (unreadable run directories) are usage or I/O problems;
    /// otherwise as the render's.
    pub fn is_usage_or_io(&self) -> bool {
        match self {
            ReportRenderError::Report(_) | ReportRenderError::Plan { .. } => true,
            ReportRenderError::Render { source, .. } => source.is_usage_or_io(),
        }
    }
}

/// One stage's rendered episode, as the section lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct StageEpisode {
    pub stage: usize,
    pub task: String,
    /// The seed whose weights were used and the reset seed of the episode (evaluation
    /// set-up 0 of that seed, as `kcacc run`'s evaluations use).
    pub seed: Option<u64>,
    pub reset_seed: u64,
    pub episode_return: f64,
    pub final_success: f64,
    /// Relative to the report's directory.
    pub gif: Option<String>,
    /// Why the episode could not be run (a policy that does not fit the task, a task that
    /// cannot be set up, a diverged episode): the section says so and the report goes on.
    pub error: Option<String>,
}

/// Whether any seed of the run in `dir` has finished a stage
/// (`seed_*/checkpoints/stage_*/weights.safetensors`).
pub fn has_stage_weights(dir: &Path) -> bool {
    let entries = |d: &Path| {
        std::fs::read_dir(d)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .collect::<Vec<_>>()
    };
    entries(dir)
        .iter()
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("seed_"))
        })
        .flat_map(|seed| entries(&seed.join("checkpoints")))
        .any(|stage| stage.join(STAGE_WEIGHTS).is_file())
}

/// Render one episode per stage of the run in `dir` into `out/episodes/` (none when no
/// stage has finished).
pub fn stage_episodes(
    dir: &Path,
    out: &Path,
    stem: &str,
    opts: &RenderOptions,
) -> Result<Vec<StageEpisode>, ReportRenderError> {
    let run = RunDir::new(dir);
    if !has_stage_weights(dir) {
        // Nothing to draw (a run from before its first stage ended, or written by hand):
        // the section says so; the plan need not even be runnable.
        return Ok(Vec::new());
    }
    let plan = crate::plan::load_plan(&run.plan_path()).map_err(|e| ReportRenderError::Plan {
        dir: dir.to_path_buf(),
        what: e.to_string(),
    })?;
    let episodes_dir = out.join(EPISODES_DIR);
    let mut list = Vec::new();
    for (k, stage) in plan.stages.iter().enumerate() {
        let number = k + 1;
        let fail = |source: RenderError| ReportRenderError::Render {
            dir: dir.to_path_buf(),
            stage: number,
            task: stage.task.clone(),
            source,
        };
        let weights = plan.seeds.iter().find_map(|&seed| {
            let file = run
                .stage_weights(seed, number, &stage.task)
                .join(STAGE_WEIGHTS);
            file.is_file().then_some((seed, file))
        });
        let Some((seed, file)) = weights else {
            list.push(StageEpisode {
                stage: number,
                task: stage.task.clone(),
                seed: None,
                reset_seed: 0,
                episode_return: 0.0,
                final_success: 0.0,
                gif: None,
                error: None,
            });
            continue;
        };
        let reset_seed = eval_seed(seed, 0);
        let records =
            match record_episode(&plan, &stage.task, &Policy::Weights(file), reset_seed, None) {
                Ok(r) => r,
                Err(e) => {
                    list.push(StageEpisode {
                        stage: number,
                        task: stage.task.clone(),
                        seed: Some(seed),
                        reset_seed,
                        episode_return: 0.0,
                        final_success: 0.0,
                        gif: None,
                        error: Some(e.to_string()),
                    });
                    continue;
                }
            };
        std::fs::create_dir_all(&episodes_dir).map_err(|source| {
            fail(RenderError::Io {
                what: "create directory",
                path: episodes_dir.clone(),
                source,
            })
        })?;
        let name = format!("{stem}_stage_{number}_{}.gif", file_stem(&stage.task));
        let outputs = Outputs {
            gif: episodes_dir.join(&name),
            frames: None,
        };
        write_records(&records, &outputs, opts).map_err(fail)?;
        list.push(StageEpisode {
            stage: number,
            task: stage.task.clone(),
            seed: Some(seed),
            reset_seed,
            episode_return: records.iter().map(|r| r.reward).sum(),
            final_success: records.last().map_or(0.0, |r| r.success),
            gif: Some(format!("{EPISODES_DIR}/{name}")),
            error: None,
        });
    }
    Ok(list)
}

/// The markdown section for the runs' stage episodes.
pub fn section(runs: &[(PathBuf, String, Vec<StageEpisode>)]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "\n{SECTION}\n\nPer run, one deterministic evaluation episode (the policy's mean action, \
         evaluation set-up 0 of the first seed that finished the stage) of each stage's final \
         weights, drawn by `kcacc render`: a perspective view and a top view, goals as \
         outlines. `kcacc report --no-render` leaves this section out."
    );
    for (dir, label, stages) in runs {
        let _ = writeln!(md, "\n### {label} (`{}`)\n", dir.display());
        if stages.is_empty() {
            let _ = writeln!(
                md,
                "No stage has finished yet (no `{STAGE_WEIGHTS}` under `seed_*/checkpoints/`).\n"
            );
        }
        for s in stages {
            if let (Some(e), Some(seed)) = (&s.error, s.seed) {
                let _ = writeln!(
                    md,
                    "Stage {} `{}` (seed {seed}'s weights): not drawn: {e}.\n",
                    s.stage, s.task
                );
                continue;
            }
            match (&s.gif, s.seed) {
                (Some(gif), Some(seed)) => {
                    let _ = writeln!(
                        md,
                        "Stage {} `{}` (seed {seed}'s weights, reset seed {}): return {:.3}, \
                         final success {:.3}.\n\n![stage {} {}]({gif})\n",
                        s.stage,
                        s.task,
                        s.reset_seed,
                        s.episode_return,
                        s.final_success,
                        s.stage,
                        s.task
                    );
                }
                _ => {
                    let _ = writeln!(
                        md,
                        "Stage {} `{}`: no seed has finished it yet (no `{STAGE_WEIGHTS}`).\n",
                        s.stage, s.task
                    );
                }
            }
        }
    }
    md
}

/// Insert `section` after the report's plots (before the per-run sections), or at the end.
pub fn insert_section(markdown: &str, section: &str) -> String {
    let after_plots = markdown
        .rfind("\n![")
        .and_then(|i| markdown[i + 1..].find("\n## ").map(|j| i + 1 + j));
    match after_plots {
        Some(at) => format!(
            "{}{}\n{}",
            &markdown[..at],
            section.trim_end(),
            &markdown[at..]
        ),
        None => format!("{}{}", markdown, section),
    }
}

/// [`report::report`], then (with `render`) the stage episodes of every run directory added
/// to `summary.md` and to the files written.
pub fn report_with_episodes(
    dirs: &[PathBuf],
    opts: &ReportOptions,
    render: bool,
) -> Result<Report, ReportRenderError> {
    let mut r = report::report(dirs, opts)?;
    if !render {
        return Ok(r);
    }
    let render_opts = RenderOptions::default();
    let mut runs = Vec::new();
    let mut stems: Vec<String> = Vec::new();
    for (i, dir) in dirs.iter().enumerate() {
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_else(|| "run".into());
        let mut stem = file_stem(&name);
        if stems.contains(&stem) {
            stem = format!("{stem}_{}", i + 1);
        }
        stems.push(stem.clone());
        let stages = stage_episodes(dir, &opts.out, &stem, &render_opts)?;
        for s in &stages {
            if let Some(gif) = &s.gif {
                r.files.push(opts.out.join(gif));
            }
        }
        // The curriculum's name as the plan gives it (read loosely: only a heading).
        let curriculum = std::fs::read(RunDir::new(dir).plan_path())
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .and_then(|v| v.get("curriculum")?.as_str().map(String::from))
            .unwrap_or_else(|| name.clone());
        runs.push((dir.clone(), curriculum, stages));
    }
    r.markdown = insert_section(&r.markdown, &section(&runs));
    let md_path = opts.out.join("summary.md");
    write_atomic(&md_path, r.markdown.as_bytes()).map_err(|e| {
        ReportRenderError::Report(ReportError::Io {
            path: md_path.clone(),
            source: match e {
                RenderError::Io { source, .. } => source,
                other => std::io::Error::other(other.to_string()),
            },
        })
    })?;
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_goes_after_the_plots_before_the_runs() {
        let md = "# kcacc report\n\n| a |\n\n![success.png](success.png)\n\n![return.png](return.png)\n\n## tiny (`d`)\n\nStages\n";
        let out = insert_section(md, "\n## What the policies do\n\nx\n");
        let plots = out.find("![return.png]").unwrap();
        let section = out.find(SECTION).unwrap();
        let run = out.find("## tiny").unwrap();
        assert!(plots < section && section < run, "{out}");
        assert!(out.contains("\nx\n\n## tiny"), "{out}");
        assert_eq!(insert_section("# r\n", "\n## s\n"), "# r\n\n## s\n");
    }
}
