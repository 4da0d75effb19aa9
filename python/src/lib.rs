//! `kcac._kcac`: the Python bindings' native half (docs/python.md). Thin on purpose: every
//! behaviour is the library's (`kcac::plan`'s front door, `check::show`'s diagnostic text,
//! `run::TaskEnv`, `render`'s frames, `run::TransitionTracker`); this file converts types,
//! turns every error into a Python exception carrying the library's words, and steps vectors
//! of environments in Rust threads with the GIL released. The Python half (`python/kcac/`)
//! puts gymnasium's and Stable-Baselines3's interfaces on top.

use kcac::analysis::similarity::Metric;
use kcac::check::show::{self, Style};
use kcac::check::{Diagnostic as KDiagnostic, Severity};
use kcac::env::{Env, EnvError as KEnvError};
use kcac::plan::{self, CompileFailure, Plan as KPlan, PlanSourceError};
use kcac::render::front::env_snapshot;
use kcac::render::{palette, RenderOptions, Renderer};
use kcac::run::task_env::TaskEnv;
use kcac::run::{episode_seed, EpisodeTally, TransitionTracker};
use kcac::sim::OBS_DIM;
use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use numpy::{PyReadwriteArray1, PyReadwriteArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};

create_exception!(
    _kcac,
    CheckError,
    PyValueError,
    "A file or plan with errors: the text is the diagnostics as `kcacc` prints them."
);
create_exception!(
    _kcac,
    EnvError,
    PyValueError,
    "An environment refused a call (a bad action, a task that cannot be set up, a step \
     outside an episode, diverged physics)."
);

/// The action's length: the TriFinger's nine joints.
const ACT_DIM: usize = kcac::sim::ACTION_DIM;

fn env_error(e: KEnvError) -> PyErr {
    EnvError::new_err(e.to_string())
}

/// A compile failure as `kcacc plan` prints it: the diagnostics' boxes, or `error: ...` when
/// no diagnostic says what went wrong.
fn compile_failure_text(f: &CompileFailure) -> String {
    let mut text = show::human(f.diagnostics(), Style::PLAIN);
    if !f.diagnostics().iter().any(|d| d.is_error()) {
        text.push_str(&format!("error: {f}\n"));
    }
    text
}

fn source_error(e: PlanSourceError) -> PyErr {
    let text = match e {
        PlanSourceError::Compile(f) => compile_failure_text(&f),
        PlanSourceError::Load(e) => format!("error: {e}\n"),
    };
    CheckError::new_err(text)
}

/// Lock a binding's state; a poisoned lock (a panic inside, which the library does not do)
/// is an error, not a second panic.
fn lock<T>(m: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    m.lock().map_err(|_| {
        PyRuntimeError::new_err("the environment is unusable after an earlier failure")
    })
}

/// One finding of the checker or the scheduler.
#[pyclass(frozen, module = "kcac", name = "Diagnostic")]
struct Diagnostic {
    /// Stable code, e.g. `kcac::name::unknown`.
    #[pyo3(get)]
    code: String,
    /// `"error"` or `"warning"`.
    #[pyo3(get)]
    severity: String,
    #[pyo3(get)]
    message: String,
    #[pyo3(get)]
    file: Option<String>,
    /// 1-based, of the primary span.
    #[pyo3(get)]
    line: Option<u32>,
    #[pyo3(get)]
    column: Option<u32>,
    #[pyo3(get)]
    help: Option<String>,
    /// The rendering `kcacc check` prints for it.
    #[pyo3(get)]
    text: String,
}

impl Diagnostic {
    fn of(d: &KDiagnostic) -> Diagnostic {
        let (line, column) = d.line_col().unzip();
        Diagnostic {
            code: d.code.to_string(),
            severity: match d.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
            }
            .to_string(),
            message: d.message.clone(),
            file: d.file.as_ref().map(|f| f.name()),
            line,
            column,
            help: d.help.clone(),
            text: show::human(std::slice::from_ref(d), Style::PLAIN),
        }
    }
}

#[pymethods]
impl Diagnostic {
    fn __str__(&self) -> String {
        self.text.clone()
    }

    fn __repr__(&self) -> String {
        let at = match (&self.file, self.line, self.column) {
            (Some(f), Some(l), Some(c)) => format!("{f}:{l}:{c}: "),
            (Some(f), _, _) => format!("{f}: "),
            _ => String::new(),
        };
        format!(
            "<Diagnostic {at}{}[{}]: {}>",
            self.severity, self.code, self.message
        )
    }
}

/// `kcacc check PATH`: every diagnostic (errors and warnings), as objects.
#[pyfunction]
fn check(path: PathBuf) -> PyResult<Vec<Diagnostic>> {
    let out = plan::check_and_schedule(std::slice::from_ref(&path));
    if !out.io_errors.is_empty() {
        return Err(CheckError::new_err(show::human(
            &out.diagnostics,
            Style::PLAIN,
        )));
    }
    Ok(out.diagnostics.iter().map(Diagnostic::of).collect())
}

/// A compiled plan (`kcacc plan`'s JSON, held as the library's type).
#[pyclass(frozen, module = "kcac._kcac", name = "NativePlan")]
struct NativePlan {
    plan: KPlan,
}

#[pymethods]
impl NativePlan {
    /// The byte-stable plan text `kcacc plan` writes.
    fn json(&self) -> String {
        plan::plan_to_json(&self.plan)
    }

    /// What `kcacc explain` prints.
    fn explain(&self) -> PyResult<String> {
        if self.plan.stages.is_empty() {
            return Err(CheckError::new_err(
                "error: the plan declares no curriculum to explain\n",
            ));
        }
        Ok(plan::explain::explain(&self.plan))
    }

    fn task_names(&self) -> Vec<String> {
        self.plan.tasks.iter().map(|t| t.name.clone()).collect()
    }

    #[getter]
    fn curriculum(&self) -> String {
        self.plan.curriculum.clone()
    }
}

/// `kcacc plan PATH [-c CURRICULUM]`: a `.kcac` file compiled, or a plan `.json` loaded and
/// validated.
#[pyfunction]
#[pyo3(signature = (path, curriculum=None))]
fn compile(path: PathBuf, curriculum: Option<&str>) -> PyResult<NativePlan> {
    plan::plan_from_path(&path, curriculum)
        .map(|plan| NativePlan { plan })
        .map_err(source_error)
}

/// A plan from its JSON text (`file` names it in errors).
#[pyfunction]
#[pyo3(signature = (text, file="<plan>"))]
fn plan_from_json(text: &str, file: &str) -> PyResult<NativePlan> {
    plan::parse_plan(text, Path::new(file))
        .map(|plan| NativePlan { plan })
        .map_err(|e| CheckError::new_err(format!("error: {e}\n")))
}

/// The shipped curricula, compiled into the extension so an installed package needs no
/// checkout: (name, file, text). `paper.kcac` has the paper's scene and tasks;
/// `reduced.kcac` the reduced profile's (25 Hz fingertip deltas, shorter episodes).
const SHIPPED: [(&str, &str); 3] = [
    ("paper.kcac", include_str!("../../curricula/paper.kcac")),
    (
        "reduced_base.kcac",
        include_str!("../../curricula/reduced_base.kcac"),
    ),
    ("reduced.kcac", include_str!("../../curricula/reduced.kcac")),
];

/// The plan of a shipped file, `"paper"` or `"reduced"` (its tasks; the curriculum is the
/// first one the file declares, if any), compiled from the texts above through the same
/// front door as a file on disk.
#[pyfunction]
fn shipped_plan(name: &str) -> PyResult<NativePlan> {
    let (file, curriculum) = match name {
        "paper" => ("paper.kcac", None),
        "reduced" => ("reduced.kcac", Some("ladder_reach")),
        other => {
            return Err(PyValueError::new_err(format!(
                "no shipped curriculum `{other}` (paper, reduced)"
            )))
        }
    };
    let dir = tempfile::tempdir()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot make a temporary directory: {e}")))?;
    for (f, text) in SHIPPED {
        std::fs::write(dir.path().join(f), text)
            .map_err(|e| PyRuntimeError::new_err(format!("cannot write the shipped {f}: {e}")))?;
    }
    plan::compile_file(&dir.path().join(file), curriculum)
        .map(|plan| NativePlan { plan })
        .map_err(|f| CheckError::new_err(compile_failure_text(&f)))
}

/// `kcacc similarity PATH`: the similarity of tasks `a` and `b` (cosine by default;
/// `weighted_cosine`, `jaccard`).
#[pyfunction]
#[pyo3(signature = (path, a, b, metric="cosine"))]
fn similarity(path: PathBuf, a: &str, b: &str, metric: &str) -> PyResult<f64> {
    let metric = match metric {
        "cosine" => Metric::Cosine,
        "weighted_cosine" | "weighted-cosine" => Metric::WeightedCosine,
        "jaccard" => Metric::Jaccard,
        other => {
            return Err(PyValueError::new_err(format!(
                "no similarity metric `{other}` (cosine, weighted_cosine, jaccard)"
            )))
        }
    };
    let (tv, _warnings) = plan::vectors_from_path(&path).map_err(source_error)?;
    let index = |t: &str| {
        tv.index(t).ok_or_else(|| {
            CheckError::new_err(format!(
                "error: {} has no task `{t}` (tasks: {})\n",
                path.display(),
                tv.tasks.join(", ")
            ))
        })
    };
    let (i, j) = (index(a)?, index(b)?);
    Ok(tv.sim(metric, i, j))
}

/// The reset seed of a world's `episode`-th episode (1-based) after it was first reset with
/// `seed`: the seed itself, then the runner's own episode seeds (`run::episode_seed`). The
/// single and the vector environments both follow it, so a vector of N equals N singles.
#[pyfunction]
fn reset_seed(seed: u64, episode: u64) -> u64 {
    if episode <= 1 {
        seed
    } else {
        episode_seed(seed, episode)
    }
}

/// Vector steps in flight with the GIL released (for the GIL test: another Python thread
/// that reads a non-zero value ran while a step was inside Rust).
static IN_FLIGHT: AtomicUsize = AtomicUsize::new(0);

#[pyfunction]
fn steps_in_flight() -> usize {
    IN_FLIGHT.load(Ordering::SeqCst)
}

/// One world: the task environment and its episode's tally.
struct World {
    env: TaskEnv,
    reduce: kcac::plan::Reduce,
    tally: EpisodeTally,
    /// The first reset's seed and the episodes begun since ([`reset_seed`]).
    seed: u64,
    episode: u64,
    /// The episode ended: the next vector step resets it (gymnasium's next-step autoreset).
    done: bool,
}

impl World {
    fn new(plan: &KPlan, task: &str) -> Result<World, KEnvError> {
        let env = TaskEnv::new(plan, task)?;
        let reduce = plan
            .tasks
            .iter()
            .find(|t| t.name == task)
            .map_or(kcac::plan::Reduce::Last, |t| t.success.reduce);
        Ok(World {
            env,
            reduce,
            tally: EpisodeTally::default(),
            seed: 0,
            episode: 0,
            done: false,
        })
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), KEnvError> {
        self.seed = seed;
        self.episode = 1;
        self.restart(obs)
    }

    fn reset_next(&mut self, obs: &mut [f32]) -> Result<(), KEnvError> {
        self.episode += 1;
        self.restart(obs)
    }

    fn restart(&mut self, obs: &mut [f32]) -> Result<(), KEnvError> {
        self.tally = EpisodeTally::default();
        self.done = false;
        self.env.reset(reset_seed(self.seed, self.episode), obs)
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<kcac::env::Step, KEnvError> {
        let step = self.env.step(action, obs)?;
        self.tally.add_step(step.reward, self.env.success());
        self.done = step.terminated || step.truncated;
        Ok(step)
    }
}

/// A renderer made for one view size, kept between frames.
type CachedRenderer = Option<((usize, usize), Renderer)>;

/// The RGB frame `kcacc render` draws of an environment's current step: two views of
/// `view_w × view_h` side by side, as an (h, 2w, 3) uint8 array.
fn rgb_frame<'py>(
    py: Python<'py>,
    env: &TaskEnv,
    renderer: &mut CachedRenderer,
    view_w: usize,
    view_h: usize,
) -> PyResult<Bound<'py, PyAny>> {
    if !(64..=4096).contains(&view_w) || !(48..=4096).contains(&view_h) {
        return Err(PyValueError::new_err(format!(
            "a view of {view_w}×{view_h} pixels: each side must be 64 to 4096 (height at least 48)"
        )));
    }
    if renderer
        .as_ref()
        .is_none_or(|(size, _)| *size != (view_w, view_h))
    {
        let opts = RenderOptions {
            view_w,
            view_h,
            stride: None,
        };
        *renderer = Some(((view_w, view_h), Renderer::new(&opts, env.task_name())));
    }
    let Some((_, r)) = renderer.as_ref() else {
        return Err(PyRuntimeError::new_err("no renderer"));
    };
    let frame = r.frame(&env_snapshot(env), env.episode_steps());
    let colours = palette::palette();
    let mut rgb = Vec::with_capacity(frame.pixels.len() * 3);
    for &p in &frame.pixels {
        rgb.extend_from_slice(&colours[usize::from(p)]);
    }
    let (w, h) = (frame.w, frame.h);
    Ok(rgb.into_pyarray(py).reshape([h, w, 3])?.into_any())
}

/// The info of a step: every reward component's contribution by name, the success value,
/// and at an episode's end its return and success (as the task's metric reduces it).
fn step_info<'py>(py: Python<'py>, w: &World) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, c) in w.env.component_names().iter().zip(w.env.contributions()) {
        d.set_item(name, *c)?;
    }
    d.set_item("success", w.env.success())?;
    if w.done {
        d.set_item("episode_return", w.tally.episode_return)?;
        d.set_item("episode_success", w.tally.success(w.reduce))?;
        d.set_item("episode_steps", w.tally.steps)?;
    }
    Ok(d)
}

/// One plan task on the simulator (`run::TaskEnv`).
#[pyclass(module = "kcac._kcac", name = "NativeEnv")]
struct NativeEnv {
    inner: Mutex<(World, CachedRenderer)>,
}

#[pymethods]
impl NativeEnv {
    #[new]
    fn new(plan: &NativePlan, task: &str) -> PyResult<NativeEnv> {
        let world = World::new(&plan.plan, task).map_err(env_error)?;
        Ok(NativeEnv {
            inner: Mutex::new((world, None)),
        })
    }

    /// Reset with `seed` (`episode` 1 of that seed; `episode` > 1: the seed chain's next).
    #[pyo3(signature = (seed, obs, episode=1))]
    fn reset(
        &self,
        py: Python<'_>,
        seed: u64,
        mut obs: PyReadwriteArray1<'_, f32>,
        episode: u64,
    ) -> PyResult<()> {
        let obs = obs.as_slice_mut()?;
        let mut g = lock(&self.inner)?;
        let w = &mut g.0;
        py.detach(|| {
            w.seed = seed;
            w.episode = episode.max(1);
            w.restart(obs)
        })
        .map_err(env_error)
    }

    /// One control step: (reward, terminated, truncated, info); the observation is written
    /// into `obs`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f32>,
        mut obs: PyReadwriteArray1<'py, f32>,
    ) -> PyResult<(f64, bool, bool, Bound<'py, PyDict>)> {
        let action = action.as_slice()?;
        let obs = obs.as_slice_mut()?;
        let mut g = lock(&self.inner)?;
        let w = &mut g.0;
        let step = py.detach(|| w.step(action, obs)).map_err(env_error)?;
        Ok((
            step.reward,
            step.terminated,
            step.truncated,
            step_info(py, w)?,
        ))
    }

    /// The frame `kcacc render` draws of the current step.
    #[pyo3(signature = (view_w=320, view_h=240))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        view_w: usize,
        view_h: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut g = lock(&self.inner)?;
        let (w, r) = &mut *g;
        rgb_frame(py, &w.env, r, view_w, view_h)
    }

    fn component_names(&self) -> PyResult<Vec<String>> {
        Ok(lock(&self.inner)?.0.env.component_names().to_vec())
    }

    fn episode_steps(&self) -> PyResult<u32> {
        Ok(lock(&self.inner)?.0.env.episode_steps())
    }

    fn control_dt(&self) -> PyResult<f64> {
        Ok(lock(&self.inner)?.0.env.control_dt())
    }

    fn action_mode(&self) -> PyResult<&'static str> {
        Ok(lock(&self.inner)?.0.env.action_mode().as_str())
    }

    /// The episode's (seed, episode number) as [`reset_seed`] counts them.
    fn seed_state(&self) -> PyResult<(u64, u64)> {
        let g = lock(&self.inner)?;
        Ok((g.0.seed, g.0.episode))
    }

    /// The simulator's state after the last step (f64, the trace's fields).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = lock(&self.inner)?;
        let o = g.0.env.observables();
        let d = PyDict::new(py);
        d.set_item("time", o.time)?;
        d.set_item("joint_positions", o.joint_positions.to_vec())?;
        d.set_item(
            "tips",
            o.tips.iter().map(|t| t.to_vec()).collect::<Vec<_>>(),
        )?;
        d.set_item("block_1", o.blocks[0].position.to_vec())?;
        d.set_item("block_2", o.blocks[1].position.to_vec())?;
        d.set_item("goal_1", o.goals[0].position.to_vec())?;
        d.set_item("goal_2", o.goals[1].position.to_vec())?;
        d.set_item(
            "tip_forces",
            o.tip_forces
                .iter()
                .map(|f| f.iter().map(|b| b.to_vec()).collect::<Vec<_>>())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("block_contact", o.block_contact.to_vec())?;
        Ok(d)
    }
}

/// N worlds of one task, stepped together in Rust threads with the GIL released; every
/// output is written into the caller's (numpy) arrays.
#[pyclass(module = "kcac._kcac", name = "NativeVecEnv")]
struct NativeVecEnv {
    inner: Mutex<VecState>,
}

struct VecState {
    worlds: Vec<World>,
    threads: usize,
    renderer: CachedRenderer,
}

/// Split `n` rows of `dim` values into the row ranges of `parts` workers.
fn chunk_len(n: usize, parts: usize) -> usize {
    n.div_ceil(parts.max(1)).max(1)
}

/// The outputs of one vector step, row `i` for world `i`.
struct StepOut<'a> {
    obs: &'a mut [f32],
    rewards: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    success: &'a mut [f64],
    contributions: &'a mut [f64],
    /// Rows whose world was reset by this call (its episode had ended).
    reset: &'a mut [bool],
    ep_return: &'a mut [f64],
    ep_success: &'a mut [f64],
}

impl<'a> StepOut<'a> {
    /// Rows `..k` and `k..`.
    fn split_at(self, k: usize, components: usize) -> (StepOut<'a>, StepOut<'a>) {
        let (obs, obs_rest) = self.obs.split_at_mut(k * OBS_DIM);
        let (rewards, rewards_rest) = self.rewards.split_at_mut(k);
        let (terminated, terminated_rest) = self.terminated.split_at_mut(k);
        let (truncated, truncated_rest) = self.truncated.split_at_mut(k);
        let (success, success_rest) = self.success.split_at_mut(k);
        let (contributions, contributions_rest) = self.contributions.split_at_mut(k * components);
        let (reset, reset_rest) = self.reset.split_at_mut(k);
        let (ep_return, ep_return_rest) = self.ep_return.split_at_mut(k);
        let (ep_success, ep_success_rest) = self.ep_success.split_at_mut(k);
        (
            StepOut {
                obs,
                rewards,
                terminated,
                truncated,
                success,
                contributions,
                reset,
                ep_return,
                ep_success,
            },
            StepOut {
                obs: obs_rest,
                rewards: rewards_rest,
                terminated: terminated_rest,
                truncated: truncated_rest,
                success: success_rest,
                contributions: contributions_rest,
                reset: reset_rest,
                ep_return: ep_return_rest,
                ep_success: ep_success_rest,
            },
        )
    }
}

fn step_rows(
    worlds: &mut [World],
    actions: &[f32],
    out: StepOut<'_>,
    components: usize,
) -> Result<(), (usize, KEnvError)> {
    for (i, w) in worlds.iter_mut().enumerate() {
        let obs = &mut out.obs[i * OBS_DIM..(i + 1) * OBS_DIM];
        let contributions = &mut out.contributions[i * components..(i + 1) * components];
        if w.done {
            w.reset_next(obs).map_err(|e| (i, e))?;
            out.rewards[i] = 0.0;
            out.terminated[i] = false;
            out.truncated[i] = false;
            out.reset[i] = true;
            contributions.fill(0.0);
        } else {
            let step = w
                .step(&actions[i * ACT_DIM..(i + 1) * ACT_DIM], obs)
                .map_err(|e| (i, e))?;
            out.rewards[i] = step.reward;
            out.terminated[i] = step.terminated;
            out.truncated[i] = step.truncated;
            out.reset[i] = false;
            contributions.copy_from_slice(w.env.contributions());
        }
        out.success[i] = w.env.success();
        out.ep_return[i] = w.tally.episode_return;
        out.ep_success[i] = w.tally.success(w.reduce);
    }
    Ok(())
}

fn check_len(what: &str, got: usize, want: usize) -> PyResult<()> {
    if got != want {
        return Err(PyValueError::new_err(format!(
            "{what} holds {got} values, the vector environment needs {want}"
        )));
    }
    Ok(())
}

#[pymethods]
impl NativeVecEnv {
    /// `num_envs` worlds of `task`, stepped by `threads` threads (0: one per core).
    #[new]
    #[pyo3(signature = (plan, task, num_envs, threads=0))]
    fn new(
        plan: &NativePlan,
        task: &str,
        num_envs: usize,
        threads: usize,
    ) -> PyResult<NativeVecEnv> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        let worlds = (0..num_envs)
            .map(|_| World::new(&plan.plan, task))
            .collect::<Result<Vec<_>, _>>()
            .map_err(env_error)?;
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        Ok(NativeVecEnv {
            inner: Mutex::new(VecState {
                worlds,
                threads: threads.min(num_envs),
                renderer: None,
            }),
        })
    }

    /// Reset every world `i` with `seeds[i]`, observations into `obs` (N × 84).
    fn reset(
        &self,
        py: Python<'_>,
        seeds: PyReadonlyArray1<'_, u64>,
        mut obs: PyReadwriteArray2<'_, f32>,
    ) -> PyResult<()> {
        let seeds = seeds.as_slice()?;
        let obs = obs.as_slice_mut()?;
        let mut g = lock(&self.inner)?;
        let n = g.worlds.len();
        check_len("seeds", seeds.len(), n)?;
        check_len("the observation array", obs.len(), n * OBS_DIM)?;
        let worlds = &mut g.worlds;
        py.detach(|| {
            for (i, w) in worlds.iter_mut().enumerate() {
                w.reset(seeds[i], &mut obs[i * OBS_DIM..(i + 1) * OBS_DIM])
                    .map_err(|e| (i, e))?;
            }
            Ok(())
        })
        .map_err(|(i, e): (usize, KEnvError)| EnvError::new_err(format!("environment {i}: {e}")))
    }

    /// Reset every world with the next seed of its chain ([`reset_seed`]).
    fn reset_next(&self, py: Python<'_>, mut obs: PyReadwriteArray2<'_, f32>) -> PyResult<()> {
        let obs = obs.as_slice_mut()?;
        let mut g = lock(&self.inner)?;
        let n = g.worlds.len();
        check_len("the observation array", obs.len(), n * OBS_DIM)?;
        let worlds = &mut g.worlds;
        py.detach(|| {
            for (i, w) in worlds.iter_mut().enumerate() {
                w.reset_next(&mut obs[i * OBS_DIM..(i + 1) * OBS_DIM])
                    .map_err(|e| (i, e))?;
            }
            Ok(())
        })
        .map_err(|(i, e): (usize, KEnvError)| EnvError::new_err(format!("environment {i}: {e}")))
    }

    /// Step every world with its row of `actions` (N × 9); a world whose episode ended at
    /// the previous step is reset instead (its reward 0, `reset[i]` set). Outputs go into the
    /// arrays given, row i for world i; nothing is allocated per step.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f32>,
        mut obs: PyReadwriteArray2<'_, f32>,
        mut rewards: PyReadwriteArray1<'_, f64>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut success: PyReadwriteArray1<'_, f64>,
        mut contributions: PyReadwriteArray2<'_, f64>,
        mut reset: PyReadwriteArray1<'_, bool>,
        mut ep_return: PyReadwriteArray1<'_, f64>,
        mut ep_success: PyReadwriteArray1<'_, f64>,
    ) -> PyResult<()> {
        let mut g = lock(&self.inner)?;
        let n = g.worlds.len();
        let components = g.worlds[0].env.component_names().len();
        let actions = actions.as_slice()?;
        check_len("the action array", actions.len(), n * ACT_DIM)?;
        let out = StepOut {
            obs: obs.as_slice_mut()?,
            rewards: rewards.as_slice_mut()?,
            terminated: terminated.as_slice_mut()?,
            truncated: truncated.as_slice_mut()?,
            success: success.as_slice_mut()?,
            contributions: contributions.as_slice_mut()?,
            reset: reset.as_slice_mut()?,
            ep_return: ep_return.as_slice_mut()?,
            ep_success: ep_success.as_slice_mut()?,
        };
        check_len("the observation array", out.obs.len(), n * OBS_DIM)?;
        check_len(
            "the contributions array",
            out.contributions.len(),
            n * components,
        )?;
        for (what, len) in [
            ("rewards", out.rewards.len()),
            ("terminated", out.terminated.len()),
            ("truncated", out.truncated.len()),
            ("success", out.success.len()),
            ("reset", out.reset.len()),
            ("episode returns", out.ep_return.len()),
            ("episode successes", out.ep_success.len()),
        ] {
            check_len(what, len, n)?;
        }
        let per = chunk_len(n, g.threads);
        let worlds = &mut g.worlds;
        let result = py.detach(|| {
            IN_FLIGHT.fetch_add(1, Ordering::SeqCst);
            let r = step_parallel(worlds, actions, out, components, per);
            IN_FLIGHT.fetch_sub(1, Ordering::SeqCst);
            r
        });
        result.map_err(|(i, e)| EnvError::new_err(format!("environment {i}: {e}")))
    }

    /// The frame `kcacc render` draws of world `index`'s current step.
    #[pyo3(signature = (index=0, view_w=320, view_h=240))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        index: usize,
        view_w: usize,
        view_h: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut g = lock(&self.inner)?;
        let VecState {
            worlds, renderer, ..
        } = &mut *g;
        let w = worlds
            .get(index)
            .ok_or_else(|| PyValueError::new_err(format!("no environment {index}")))?;
        rgb_frame(py, &w.env, renderer, view_w, view_h)
    }

    fn component_names(&self) -> PyResult<Vec<String>> {
        Ok(lock(&self.inner)?.worlds[0].env.component_names().to_vec())
    }

    fn episode_steps(&self) -> PyResult<u32> {
        Ok(lock(&self.inner)?.worlds[0].env.episode_steps())
    }

    fn control_dt(&self) -> PyResult<f64> {
        Ok(lock(&self.inner)?.worlds[0].env.control_dt())
    }

    fn action_mode(&self) -> PyResult<&'static str> {
        Ok(lock(&self.inner)?.worlds[0].env.action_mode().as_str())
    }

    #[getter]
    fn threads(&self) -> PyResult<usize> {
        Ok(lock(&self.inner)?.threads)
    }
}

/// Step the worlds in chunks of `per`, one scoped thread per chunk but the last, which the
/// calling thread steps; the first failure (by world index) is returned.
fn step_parallel(
    worlds: &mut [World],
    actions: &[f32],
    out: StepOut<'_>,
    components: usize,
    per: usize,
) -> Result<(), (usize, KEnvError)> {
    if worlds.len() <= per {
        return step_rows(worlds, actions, out, components);
    }
    let mut jobs = Vec::new();
    let (mut worlds, mut actions, mut out, mut start) = (worlds, actions, out, 0);
    while !worlds.is_empty() {
        let k = per.min(worlds.len());
        let (w, rest) = std::mem::take(&mut worlds).split_at_mut(k);
        let (a, rest_a) = actions.split_at(k * ACT_DIM);
        let (o, rest_out) = out.split_at(k, components);
        jobs.push((start, w, a, o));
        (worlds, actions, out, start) = (rest, rest_a, rest_out, start + k);
    }
    let Some((last_start, last_w, last_a, last_out)) = jobs.pop() else {
        return Ok(());
    };
    std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .into_iter()
            .map(|(start, w, a, out)| {
                scope.spawn(move || {
                    step_rows(w, a, out, components).map_err(|(i, e)| (start + i, e))
                })
            })
            .collect();
        let mut first: Option<(usize, KEnvError)> = step_rows(last_w, last_a, last_out, components)
            .err()
            .map(|(i, e)| (last_start + i, e));
        for h in handles {
            let r = h.join().unwrap_or_else(|_| {
                Err((
                    usize::MAX,
                    KEnvError::Diverged {
                        what: "a stepping thread panicked".into(),
                    },
                ))
            });
            if let Err((i, e)) = r {
                if first.as_ref().is_none_or(|(j, _)| i < *j) {
                    first = Some((i, e));
                }
            }
        }
        first.map_or(Ok(()), Err)
    })
}

/// A stage's transition (`run::TransitionTracker`): fed each finished episode's success and
/// return, it says when the stage ends, exactly as `kcacc run` decides.
#[pyclass(module = "kcac._kcac", name = "NativeTracker")]
struct NativeTracker {
    tracker: Mutex<TransitionTracker>,
}

#[pymethods]
impl NativeTracker {
    /// The tracker of stage `stage` (0-based) of `plan`.
    #[new]
    fn new(plan: &NativePlan, stage: usize) -> PyResult<NativeTracker> {
        let s = plan.plan.stages.get(stage).ok_or_else(|| {
            PyValueError::new_err(format!(
                "the plan has {} stage(s), no stage {stage}",
                plan.plan.stages.len()
            ))
        })?;
        Ok(NativeTracker {
            tracker: Mutex::new(TransitionTracker::new(&s.transition)),
        })
    }

    /// Record a finished episode; when the stage ends after it: (what fired as JSON, the
    /// sentence `kcacc run` logs).
    fn record(&self, success: f64, episode_return: f64) -> PyResult<Option<(String, String)>> {
        if !success.is_finite() || !episode_return.is_finite() {
            return Err(PyValueError::new_err(format!(
                "an episode's success and return must be finite (got {success}, {episode_return})"
            )));
        }
        let mut t = lock(&self.tracker)?;
        Ok(t.record(success, episode_return).map(|fired| {
            let json = serde_json::to_string(&fired).unwrap_or_default();
            (json, fired.describe())
        }))
    }

    #[getter]
    fn episodes(&self) -> PyResult<u32> {
        Ok(lock(&self.tracker)?.episodes())
    }

    #[getter]
    fn max_episodes(&self) -> PyResult<u32> {
        Ok(lock(&self.tracker)?.max_episodes())
    }
}

#[pymodule]
fn _kcac(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("CheckError", py.get_type::<CheckError>())?;
    m.add("EnvError", py.get_type::<EnvError>())?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("ACT_DIM", ACT_DIM)?;
    m.add_class::<Diagnostic>()?;
    m.add_class::<NativePlan>()?;
    m.add_class::<NativeEnv>()?;
    m.add_class::<NativeVecEnv>()?;
    m.add_class::<NativeTracker>()?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(compile, m)?)?;
    m.add_function(wrap_pyfunction!(plan_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(shipped_plan, m)?)?;
    m.add_function(wrap_pyfunction!(similarity, m)?)?;
    m.add_function(wrap_pyfunction!(reset_seed, m)?)?;
    m.add_function(wrap_pyfunction!(steps_in_flight, m)?)?;
    Ok(())
}
