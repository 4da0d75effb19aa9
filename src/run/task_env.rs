//! A plan task on the built-in simulator, as an [`Env`]: the task's placements set the scene
//! at every reset, its reward program scores every control step.

use crate::env::{validate_action, Env, EnvError, Step};
use crate::plan::{Placement, Plan, Task};
use crate::reward::{Entity, Expr, Frames, Observables, RewardProgram, Value};
use crate::sim::action::{self, ActionMode};
use crate::sim::layout::{CubePose, Layout, BLOCK_SIZE, IDENTITY};
use crate::sim::robot::{self, JOINTS};
use crate::sim::{write_observation, SimConfig, World, OBS_DIM};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One task of a plan running on the TriFinger world.
pub struct TaskEnv {
    task: String,
    world: World,
    program: RewardProgram,
    success: Expr,
    /// Block placements first, then goal placements, each group in plan order.
    placements: Vec<Placement>,
    episode_steps: u32,
    episode_seconds: f64,
    steps: u32,
    running: bool,
    now: Observables,
    prev: Observables,
    init: Observables,
    contributions: Vec<f64>,
    reward: f64,
    success_value: f64,
    /// The layout of the last reset.
    layout: Layout,
    /// What the actions of [`Env::step`] command (the plan's scene).
    action_mode: ActionMode,
    /// The plan's `action_rate` (a delta mode's largest change per second).
    action_rate: Option<f64>,
}

fn setup(what: impl Into<String>) -> EnvError {
    EnvError::Setup { what: what.into() }
}

/// The snapshot of a layout before any physics: the robot in its rest pose, at rest.
fn layout_observables(layout: &Layout) -> Observables {
    let mut o = Observables::default();
    let q: [f64; JOINTS] = std::array::from_fn(|k| robot::REST_POSE[k % 3]);
    o.joint_positions = q;
    o.tips = robot::fingertips(&q);
    for b in 0..2 {
        o.blocks[b].position = layout.blocks[b].position;
        o.blocks[b].orientation = layout.blocks[b].orientation;
        o.blocks[b].size = [BLOCK_SIZE; 3];
        o.goals[b].position = layout.goals[b].position;
        o.goals[b].orientation = layout.goals[b].orientation;
        o.goals[b].size = [BLOCK_SIZE; 3];
    }
    o
}

impl TaskEnv {
    /// The world of `plan.scene` with the task named `task`.
    pub fn new(plan: &Plan, task: &str) -> Result<TaskEnv, EnvError> {
        let spec: &Task = plan.tasks.iter().find(|t| t.name == task).ok_or_else(|| {
            let names: Vec<&str> = plan.tasks.iter().map(|t| t.name.as_str()).collect();
            setup(format!(
                "the plan has no task `{task}` (tasks: {})",
                names.join(", ")
            ))
        })?;
        let scene = &plan.scene;
        let config = SimConfig {
            physics_hz: scene.physics_hz,
            skip_frame: scene.skip_frame,
            ..SimConfig::default()
        };
        if (config.control_dt() - scene.control_dt).abs() > 1e-9 {
            return Err(setup(format!(
                "scene.control_dt {} disagrees with skip_frame / physics_hz = {}",
                scene.control_dt,
                config.control_dt()
            )));
        }
        if spec.episode_steps == 0 {
            return Err(setup(format!("task `{task}` has episode_steps 0")));
        }
        if !spec.reward_scale.is_finite() {
            return Err(setup(format!(
                "task `{task}` has a non-finite reward_scale"
            )));
        }
        let components: Vec<(String, Expr)> = plan
            .components
            .iter()
            .map(|c| (c.name.clone(), c.expr.clone()))
            .collect();
        let program = RewardProgram::new(&components, &spec.reward, spec.reward_scale)
            .map_err(|e| setup(format!("task `{task}`: {e}")))?;
        let mut placements = Vec::with_capacity(spec.placements.len());
        for p in &spec.placements {
            if !(p.entity.is_block() || p.entity.is_goal()) {
                return Err(setup(format!(
                    "task `{task}` places `{}`: only blocks and goals can be placed",
                    p.entity.name()
                )));
            }
            if let Some(j) = &p.jitter_xy {
                if j.value < 0.0 {
                    return Err(setup(format!(
                        "task `{task}`: jitter of `{}` is negative",
                        p.entity.name()
                    )));
                }
            }
            if let Some(y) = &p.yaw_deg {
                if !(0.0..=crate::vocab::MAX_YAW_DEG).contains(&y.value) {
                    return Err(setup(format!(
                        "task `{task}`: the yaw of `{}` is not from 0 to 180 degrees",
                        p.entity.name()
                    )));
                }
            }
        }
        placements.extend(
            spec.placements
                .iter()
                .filter(|p| p.entity.is_block())
                .cloned(),
        );
        placements.extend(
            spec.placements
                .iter()
                .filter(|p| p.entity.is_goal())
                .cloned(),
        );

        let world = World::new(config, &Layout::default())?;
        let n = program.component_names().len();
        let episode_seconds = spec.episode_steps as f64 * config.control_dt();
        let mut env = TaskEnv {
            task: task.to_string(),
            world,
            program,
            success: spec.success.expr.clone(),
            placements,
            episode_steps: spec.episode_steps,
            episode_seconds,
            steps: 0,
            running: false,
            now: Observables::default(),
            prev: Observables::default(),
            init: Observables::default(),
            contributions: vec![0.0; n],
            reward: 0.0,
            success_value: 0.0,
            layout: Layout::default(),
            action_mode: scene.action,
            action_rate: scene.action_rate.as_ref().map(|n| n.value),
        };
        // Catch a bad scene or a malformed reward now rather than mid-training: lay the scene
        // out without jitter and evaluate the reward and success once.
        let layout = env.lay_out(None)?;
        let snapshot = layout_observables(&layout);
        let frames = Frames {
            now: &snapshot,
            prev: Some(&snapshot),
            init: &snapshot,
        };
        env.program
            .eval(frames, &mut env.contributions)
            .map_err(|e| setup(format!("task `{task}`: {e}")))?;
        env.success
            .eval_success(frames)
            .map_err(|e| setup(format!("task `{task}` success: {e}")))?;
        env.contributions.iter_mut().for_each(|c| *c = 0.0);
        Ok(env)
    }

    /// The layout of this task: the benchmark's default, then every placement in turn, each
    /// evaluated on the layout so far; jitter is drawn from `rng` when given.
    fn lay_out(&self, mut rng: Option<&mut ChaCha8Rng>) -> Result<Layout, EnvError> {
        let mut layout = Layout::default();
        let mut snapshot = layout_observables(&layout);
        for p in &self.placements {
            let frames = Frames {
                now: &snapshot,
                prev: None,
                init: &snapshot,
            };
            let name = p.entity.name();
            let mut pos = match p.position.eval(frames) {
                Ok(Value::Vec3(v)) => v,
                Ok(other) => {
                    return Err(setup(format!(
                        "the position of `{name}` is not a vector: {other:?}"
                    )))
                }
                Err(e) => return Err(setup(format!("the position of `{name}`: {e}"))),
            };
            if let (Some(j), Some(rng)) = (&p.jitter_xy, rng.as_deref_mut()) {
                // Uniform in the disk: radius ∝ sqrt(u).
                let r = j.value * rng.random::<f64>().sqrt();
                let a = std::f64::consts::TAU * rng.random::<f64>();
                pos[0] += r * a.cos();
                pos[1] += r * a.sin();
            }
            if pos.iter().any(|v| !v.is_finite()) {
                return Err(setup(format!(
                    "the position of `{name}` is not finite: {pos:?}"
                )));
            }
            // Drawn after the offset, so a placement without `yaw` uses the stream as before.
            let orientation = match (&p.yaw_deg, rng.as_deref_mut()) {
                (Some(y), Some(rng)) => {
                    let turn = y.value.to_radians() * (2.0 * rng.random::<f64>() - 1.0);
                    [0.0, 0.0, (turn / 2.0).sin(), (turn / 2.0).cos()]
                }
                _ => IDENTITY,
            };
            let pose = CubePose {
                position: pos,
                orientation,
            };
            match p.entity {
                Entity::Block1 => layout.blocks[0] = pose,
                Entity::Block2 => layout.blocks[1] = pose,
                Entity::Goal1 => layout.goals[0] = pose,
                Entity::Goal2 => layout.goals[1] = pose,
                other => return Err(setup(format!("`{}` cannot be placed", other.name()))),
            }
            snapshot = layout_observables(&layout);
        }
        layout.validate()?;
        Ok(layout)
    }

    pub fn task_name(&self) -> &str {
        &self.task
    }

    /// Names of the reward components, in the order of [`TaskEnv::contributions`].
    pub fn component_names(&self) -> &[String] {
        self.program.component_names()
    }

    /// What each component added to this step's reward (scaled and weighted).
    pub fn contributions(&self) -> &[f64] {
        &self.contributions
    }

    /// This step's reward.
    pub fn reward(&self) -> f64 {
        self.reward
    }

    /// The task's success metric at this step (e.g. the fractional overlap).
    pub fn success(&self) -> f64 {
        self.success_value
    }

    /// Where the blocks and goals were put at the last reset.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The snapshot of this step.
    pub fn observables(&self) -> &Observables {
        &self.now
    }

    /// The snapshot at reset.
    pub fn initial_observables(&self) -> &Observables {
        &self.init
    }

    /// Control steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    pub fn episode_steps(&self) -> u32 {
        self.episode_steps
    }

    /// Seconds per control step.
    pub fn control_dt(&self) -> f64 {
        self.world.config().control_dt()
    }

    /// Change rapier's solver iterations per physics step (accuracy against speed); the
    /// world is rebuilt and a reset is needed before stepping again.
    pub fn set_solver_iterations(&mut self, iterations: usize) -> Result<(), EnvError> {
        let config = SimConfig {
            solver_iterations: iterations,
            ..self.world.config()
        };
        self.world = World::new(config, &Layout::default())?;
        self.running = false;
        Ok(())
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, for interventions (e.g. disturbing a block). The snapshot is refreshed at
    /// the next step.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// What the actions of [`Env::step`] command.
    pub fn action_mode(&self) -> ActionMode {
        self.action_mode
    }

    /// The scene's `action_rate` (`None`: the action mode's default).
    pub fn action_rate(&self) -> Option<f64> {
        self.action_rate
    }

    /// One step with an action in the benchmark's `joint_positions` mode, whatever the
    /// plan's action mode (the scripted and hold policies command joint targets).
    pub fn step_joint_positions(
        &mut self,
        action: &[f32],
        obs: &mut [f32],
    ) -> Result<Step, EnvError> {
        self.step_in(ActionMode::JointPositions, action, obs)
    }

    fn step_in(
        &mut self,
        mode: ActionMode,
        action: &[f32],
        obs: &mut [f32],
    ) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        validate_action(action, JOINTS)?;
        if obs.len() != OBS_DIM {
            return Err(setup(format!(
                "observation buffer holds {} values, the environment writes {OBS_DIM}",
                obs.len()
            )));
        }
        let stepped = if mode == ActionMode::JointPositions {
            self.world.step(action)
        } else {
            let targets = action::joint_targets(
                mode,
                self.action_rate,
                action,
                &self.now.joint_positions,
                &self.now.tips,
                self.control_dt(),
            );
            self.world.step_to_targets(&targets)
        };
        if let Err(e) = stepped {
            return Err(self.fail(e));
        }
        self.prev = self.now;
        self.world.observe(&mut self.now);
        // The benchmark's "previous" values start at the reset state, so the first step's
        // deltas measure what the first action did.
        let frames = Frames {
            now: &self.now,
            prev: Some(&self.prev),
            init: &self.init,
        };
        let reward = match self.program.eval(frames, &mut self.contributions) {
            Ok(r) => r,
            Err(e) => {
                return Err(self.fail(EnvError::Diverged {
                    what: e.to_string(),
                }))
            }
        };
        let success = match self.success.eval_success(frames) {
            Ok(s) if s.is_finite() => s,
            Ok(_) => {
                return Err(self.fail(EnvError::Diverged {
                    what: "the success metric is not finite".into(),
                }))
            }
            Err(e) => {
                return Err(self.fail(EnvError::Diverged {
                    what: e.to_string(),
                }))
            }
        };
        self.reward = reward;
        self.success_value = success;
        self.steps += 1;
        write_observation(&self.now, self.episode_seconds, obs);
        let truncated = self.steps >= self.episode_steps;
        if truncated {
            self.running = false;
        }
        Ok(Step {
            reward,
            terminated: false,
            truncated,
        })
    }

    fn fail(&mut self, e: EnvError) -> EnvError {
        self.running = false;
        e
    }
}

impl Env for TaskEnv {
    fn observation_dim(&self) -> usize {
        OBS_DIM
    }

    fn action_dim(&self) -> usize {
        JOINTS
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        if obs.len() != OBS_DIM {
            return Err(setup(format!(
                "observation buffer holds {} values, the environment writes {OBS_DIM}",
                obs.len()
            )));
        }
        self.running = false;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let layout = self.lay_out(Some(&mut rng))?;
        self.world.reset(&layout)?;
        self.layout = layout;
        self.world.observe(&mut self.now);
        self.init = self.now;
        self.prev = self.now;
        self.steps = 0;
        self.reward = 0.0;
        self.contributions.iter_mut().for_each(|c| *c = 0.0);
        let frames = Frames {
            now: &self.now,
            prev: None,
            init: &self.init,
        };
        self.success_value = self.success.eval_success(frames).unwrap_or(0.0);
        write_observation(&self.now, self.episode_seconds, obs);
        self.running = true;
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        self.step_in(self.action_mode, action, obs)
    }
}
