//! The front doors of `kcacc render` and `kcacc sim --render`: an episode (run here, or read
//! from a trace) to an animated GIF and, on request, PNG stills, written so that a failure
//! leaves nothing half-written behind.

use super::encode::{self, EncodeError};
use super::frames::{self, RenderOptions};
use super::scene::Snapshot;
use crate::plan::Plan;
use crate::run::rollout::{self, Policy, RolloutError};
use crate::run::task_env::TaskEnv;
use crate::run::trace::{self, TraceError, TraceRecord};
use crate::sim::layout::CubePose;
use std::path::{Path, PathBuf};

/// Why rendering failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("cannot {what} {}: {source}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write {}: the directory {} does not exist", path.display(), dir.display())]
    MissingDirectory { path: PathBuf, dir: PathBuf },
    #[error("{0}")]
    Trace(#[from] TraceError),
    #[error("{0}")]
    Setup(crate::env::EnvError),
    #[error("{0}")]
    Rollout(#[from] RolloutError),
    #[error("{0}")]
    Encode(#[from] EncodeError),
    #[error("{0}")]
    Options(String),
}

impl RenderError {
    /// Files that cannot be read or written and bad options (a usage or I/O problem, exit
    /// 2), as opposed to bad content: a trace, a policy, a plan's task (exit 1).
    pub fn is_usage_or_io(&self) -> bool {
        match self {
            RenderError::Io { .. } | RenderError::MissingDirectory { .. } => true,
            RenderError::Options(_) => true,
            RenderError::Trace(t) => t.is_io(),
            // The step consumer failed: a trace that could not be written.
            RenderError::Rollout(RolloutError::Consumer(_)) => true,
            _ => false,
        }
    }
}

/// Where the output goes.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// The animated GIF.
    pub gif: PathBuf,
    /// A directory for one PNG still per frame (`step_NNNNN.png`), created if missing.
    pub frames: Option<PathBuf>,
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    pub gif: PathBuf,
    pub gif_bytes: usize,
    /// Frames in the animation (before identical neighbours are merged).
    pub frames: usize,
    pub stills: Vec<PathBuf>,
    /// Control steps of the episode.
    pub steps: u32,
}

/// Refuse an output whose directory does not exist, before any work is done.
pub fn check_output(path: &Path) -> Result<(), RenderError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(RenderError::MissingDirectory {
            path: path.to_path_buf(),
            dir: dir.to_path_buf(),
        });
    }
    if path.is_dir() {
        return Err(RenderError::Options(format!(
            "{} is a directory; give the animation's file name (e.g. episode.gif)",
            path.display()
        )));
    }
    Ok(())
}

fn check_outputs(out: &Outputs) -> Result<(), RenderError> {
    check_output(&out.gif)?;
    if let Some(dir) = &out.frames {
        if !dir.is_dir() {
            check_output(dir)?;
        }
    }
    Ok(())
}

/// The snapshot a trace record describes.
pub fn snapshot(r: &TraceRecord) -> Snapshot {
    Snapshot {
        step: r.step,
        time: r.time,
        joint_positions: r.joint_positions,
        blocks: [
            CubePose {
                position: r.block_1,
                orientation: r.block_1_orientation,
            },
            CubePose {
                position: r.block_2,
                orientation: r.block_2_orientation,
            },
        ],
        goals: [
            CubePose {
                position: r.goal_1,
                orientation: r.goal_1_orientation,
            },
            CubePose {
                position: r.goal_2,
                orientation: r.goal_2_orientation,
            },
        ],
        reward: r.reward,
        success: r.success,
    }
}

/// The snapshot of a task environment's current step (what [`snapshot`] gives for the
/// trace record of that step): the frames of a live episode are `kcacc render`'s.
pub fn env_snapshot(env: &TaskEnv) -> Snapshot {
    let o = env.observables();
    let pose = |position, orientation| CubePose {
        position,
        orientation,
    };
    Snapshot {
        step: env.steps(),
        time: o.time,
        joint_positions: o.joint_positions,
        blocks: [0, 1].map(|b| pose(o.blocks[b].position, o.blocks[b].orientation)),
        goals: [0, 1].map(|g| pose(o.goals[g].position, o.goals[g].orientation)),
        reward: env.reward(),
        success: env.success(),
    }
}

fn io(what: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> RenderError {
    let path = path.to_path_buf();
    move |source| RenderError::Io { what, path, source }
}

/// Write `bytes` to `path` through a temporary file in the same directory.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    crate::atomic::write(path, bytes).map_err(io("write", path))
}

/// Render an episode's records (from a trace file or recorded in memory: the same records
/// give the same bytes) and write the outputs.
pub fn write_records(
    records: &[TraceRecord],
    out: &Outputs,
    opts: &RenderOptions,
) -> Result<Rendered, RenderError> {
    check_outputs(out)?;
    if opts.view_w < 64 || opts.view_h < 48 || opts.view_w > 4096 || opts.view_h > 4096 {
        return Err(RenderError::Options(format!(
            "a view of {}×{} pixels: each side must be 64 to 4096 (height at least 48)",
            opts.view_w, opts.view_h
        )));
    }
    let Some(first) = records.first() else {
        return Err(RenderError::Options("the episode has no steps".into()));
    };
    let snapshots: Vec<Snapshot> = records.iter().map(snapshot).collect();
    let control_dt = first.control_dt;
    let bytes = frames::gif(&snapshots, opts, control_dt, &first.task)?;
    let mut stills = Vec::new();
    if let Some(dir) = &out.frames {
        let pngs: Vec<(PathBuf, Vec<u8>)> =
            frames::frames(&snapshots, opts, control_dt, &first.task)
                .zip(frames::frame_indices(
                    &snapshots,
                    opts.stride
                        .unwrap_or_else(|| frames::default_stride(control_dt)),
                ))
                .map(|((frame, _), i)| {
                    encode::png(&frame)
                        .map(|b| (dir.join(format!("step_{:05}.png", snapshots[i].step)), b))
                })
                .collect::<Result<_, _>>()?;
        std::fs::create_dir_all(dir).map_err(io("create directory", dir))?;
        for (path, png) in &pngs {
            if let Err(e) = write_atomic(path, png) {
                for p in &stills {
                    let _ = std::fs::remove_file(p);
                }
                return Err(e);
            }
            stills.push(path.clone());
        }
    }
    write_atomic(&out.gif, &bytes)?;
    let stride = opts
        .stride
        .unwrap_or_else(|| frames::default_stride(control_dt));
    Ok(Rendered {
        gif: out.gif.clone(),
        gif_bytes: bytes.len(),
        frames: frames::frame_indices(&snapshots, stride).len(),
        stills,
        steps: records.last().map_or(0, |r| r.step),
    })
}

/// `kcacc render TRACE`: a trace written by `kcacc sim --trace`.
pub fn render_trace(
    trace_path: &Path,
    out: &Outputs,
    opts: &RenderOptions,
) -> Result<Rendered, RenderError> {
    check_outputs(out)?;
    let records = trace::read_trace(trace_path)?;
    write_records(&records, out, opts)
}

/// One episode of `task` in `plan` with `policy`, recorded in memory.
pub fn record_episode(
    plan: &Plan,
    task: &str,
    policy: &Policy,
    seed: u64,
    steps: Option<u32>,
) -> Result<Vec<TraceRecord>, RenderError> {
    let mut env = TaskEnv::new(plan, task).map_err(RenderError::Setup)?;
    let planned = steps
        .unwrap_or(env.episode_steps())
        .min(env.episode_steps());
    let mut records = Vec::with_capacity(planned as usize);
    rollout::rollout(&mut env, policy, seed, steps, |info| {
        records.push(TraceRecord::of_step(info, planned));
        Ok(())
    })?;
    Ok(records)
}

/// `kcacc render PLAN --task T --policy P`: run the episode, then render it.
pub fn render_episode(
    plan: &Plan,
    task: &str,
    policy: &Policy,
    seed: u64,
    steps: Option<u32>,
    out: &Outputs,
    opts: &RenderOptions,
) -> Result<Rendered, RenderError> {
    check_outputs(out)?;
    let records = record_episode(plan, task, policy, seed, steps)?;
    write_records(&records, out, opts)
}

/// `kcacc sim`: what to run and where its records go.
#[derive(Debug, Clone)]
pub struct SimRequest<'a> {
    pub task: &'a str,
    pub policy: &'a Policy,
    /// How the summary names the policy (`scripted`, a weights path, ...).
    pub policy_label: &'a str,
    pub seed: u64,
    pub steps: Option<u32>,
    /// One JSON line per control step (docs/render.md: the trace).
    pub trace: Option<&'a Path>,
    /// The episode as an animated GIF.
    pub render: Option<&'a Path>,
}

/// What `kcacc sim` did: the summary table for people, and the animation when asked.
#[derive(Debug, Clone)]
pub struct SimEpisode {
    pub summary: rollout::RolloutSummary,
    pub text: String,
    pub rendered: Option<Rendered>,
}

/// One episode of a plan's task with a fixed policy, its trace written as it runs and its
/// animation after; the outputs are checked before the episode starts.
pub fn sim_episode(plan: &Plan, req: &SimRequest<'_>) -> Result<SimEpisode, RenderError> {
    use std::fmt::Write;
    let mut env = TaskEnv::new(plan, req.task).map_err(RenderError::Setup)?;
    if let Some(out) = req.render {
        check_output(out)?;
    }
    let mut writer = req.trace.map(trace::TraceWriter::create).transpose()?;
    let planned = req
        .steps
        .unwrap_or(env.episode_steps())
        .min(env.episode_steps());
    let mut recorded: Vec<TraceRecord> = Vec::new();
    let summary = rollout::rollout(&mut env, req.policy, req.seed, req.steps, |info| {
        if writer.is_none() && req.render.is_none() {
            return Ok(());
        }
        let record = TraceRecord::of_step(info, planned);
        if let Some(w) = writer.as_mut() {
            w.write(&record).map_err(|e| e.to_string())?;
        }
        if req.render.is_some() {
            recorded.push(record);
        }
        Ok(())
    })?;
    if let Some(w) = writer {
        w.finish()?;
    }
    let o = env.observables();
    let mut t = String::new();
    let _ = writeln!(
        t,
        "task {}  policy {}  seed {}  steps {}  ({:.2} s simulated)",
        env.task_name(),
        req.policy_label,
        req.seed,
        summary.steps,
        o.time
    );
    t.push_str("reward per component (episode sum):\n");
    let names = env.component_names();
    let width = names.iter().map(|n| n.len()).max().unwrap_or(0).max(6);
    for (n, s) in names.iter().zip(&summary.component_sums) {
        let _ = writeln!(t, "  {n:<width$}  {s:>12.6}");
    }
    let _ = writeln!(
        t,
        "  {:<width$}  {:>12.6}",
        "return", summary.episode_return
    );
    let _ = writeln!(t, "final success {:.4}", env.success());
    let overlap = |k: usize| crate::reward::overlap_fraction(&o.blocks[k], &o.goals[k]);
    let _ = writeln!(
        t,
        "final overlap  block_1/goal_1 {:.4}  block_2/goal_2 {:.4}",
        overlap(0),
        overlap(1)
    );
    let p = |v: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2]);
    let _ = writeln!(
        t,
        "final block_1 {}  block_2 {}",
        p(o.blocks[0].position),
        p(o.blocks[1].position)
    );
    if let Some(phase) = summary.final_phase {
        let _ = writeln!(t, "scripted phase at the end: {phase:?}");
    }
    let rendered = match req.render {
        Some(gif) => {
            let outputs = Outputs {
                gif: gif.to_path_buf(),
                frames: None,
            };
            Some(write_records(
                &recorded,
                &outputs,
                &RenderOptions::default(),
            )?)
        }
        None => None,
    };
    Ok(SimEpisode {
        summary,
        text: t,
        rendered,
    })
}
