//! A compilation as plain data — what the checker resolved, in declaration order — and the
//! building of a [`Plan`] from it.
//!
//! `lower` fills a [`Compilation`] from the checker's model; `generate` and the benchmarks
//! also build or extend one directly. Everything from here on is deterministic: the same
//! compilation always gives the same plan, byte for byte.

use super::ir::{
    Component, Evaluation, Placement, Plan, Scene, Similarity, Source, Success, Task, PLAN_VERSION,
};
use crate::analysis::model::{At, CurriculumSpec, GenerateSpec, ParamsSpec, RuleSet};
use crate::analysis::schedule::{curriculum_metric, schedule, ScheduleContext, ScheduleError};
use crate::analysis::similarity::{self, Metric, TaskVectors};
use crate::num::Num;
use crate::reward::{Expr, RewardItem};
use crate::sim::ActionMode;

#[derive(Debug, Clone, PartialEq)]
pub struct ComponentDecl {
    pub name: String,
    pub doc: Option<String>,
    pub expr: Expr,
}

/// `episode 20 s` or `episode 1666 steps`.
#[derive(Debug, Clone, PartialEq)]
pub enum EpisodeLength {
    Seconds(Num),
    Steps(u32),
}

#[derive(Debug, Clone, PartialEq)]
pub struct TaskDecl {
    pub name: String,
    pub doc: Option<String>,
    pub at: At,
    /// In the order written (`extends` resolved: the parent's first, overridden in place).
    pub placements: Vec<Placement>,
    pub reward: Vec<RewardItem>,
    pub success: Success,
    pub episode: EpisodeLength,
}

/// Everything the plan needs, resolved by the checker, in declaration order.
#[derive(Debug, Clone, PartialEq)]
pub struct Compilation {
    /// The root file as given on the command line.
    pub file: String,
    /// Display names of every file in load order (the root first); [`At::file`] indexes it.
    pub files: Vec<String>,
    /// SHA-256 of the root file and every imported file, concatenated in load order.
    pub sha256: String,
    pub scene: Scene,
    /// Every declared component, used or not.
    pub components: Vec<ComponentDecl>,
    pub tasks: Vec<TaskDecl>,
    pub params: Vec<ParamsSpec>,
    pub rules: Vec<RuleSet>,
    pub curricula: Vec<CurriculumSpec>,
    pub generates: Vec<GenerateSpec>,
}

/// The benchmark's physics: 250 Hz, the policy every 3 physics steps (83.3 Hz, dt 0.012 s).
pub fn benchmark_scene() -> Scene {
    scene(250, 3)
}

pub fn scene(physics_hz: u32, skip_frame: u32) -> Scene {
    Scene {
        physics_hz,
        skip_frame,
        control_dt: f64::from(skip_frame) / f64::from(physics_hz),
        action: ActionMode::default(),
        action_rate: None,
    }
}

/// Control steps in an episode of `seconds`: int(seconds / dt) as the benchmark computes it
/// (20 s at dt 0.012 → 1666), except that a product that is an integer up to rounding noise
/// counts as that integer (12 s → 1000, not 999).
pub fn seconds_to_steps(seconds: f64, scene: &Scene) -> u64 {
    let exact = seconds * f64::from(scene.physics_hz) / f64::from(scene.skip_frame);
    let nearest = exact.round();
    if (exact - nearest).abs() <= 1e-9 * nearest.max(1.0) {
        nearest as u64
    } else {
        exact.floor() as u64
    }
}

/// Why a plan could not be built from a checked compilation.
#[derive(Debug, Clone, PartialEq)]
pub enum BuildError {
    /// A curriculum was named that the compilation lacks.
    UnknownCurriculum {
        name: String,
        available: Vec<String>,
    },
    /// `None` was passed but there are several curricula.
    AmbiguousCurriculum { available: Vec<String> },
    /// M could not schedule the curriculum.
    Schedule {
        curriculum: String,
        errors: Vec<ScheduleError>,
    },
    /// A task's episode length is not a positive number of control steps.
    Episode {
        task: String,
        at: At,
        message: String,
    },
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::UnknownCurriculum { name, available } => {
                write!(f, "no curriculum `{name}`")?;
                if available.is_empty() {
                    write!(f, " (the file declares no curricula)")
                } else {
                    write!(f, "; the file declares: {}", available.join(", "))
                }
            }
            BuildError::AmbiguousCurriculum { available } => {
                write!(
                    f,
                    "the file declares {} curricula ({}); pick one with --curriculum NAME",
                    available.len(),
                    available.join(", ")
                )
            }
            BuildError::Schedule { curriculum, errors } => {
                write!(f, "curriculum `{curriculum}` cannot be scheduled:")?;
                for e in errors {
                    write!(f, "\n  {e}")?;
                }
                Ok(())
            }
            BuildError::Episode { task, at, message } => {
                write!(f, "line {}: task `{task}`: {message}", at.line)
            }
        }
    }
}

impl std::error::Error for BuildError {}

impl Compilation {
    /// The components used by some task, in declaration order.
    pub fn basis(&self) -> Vec<String> {
        let declared: Vec<String> = self.components.iter().map(|c| c.name.clone()).collect();
        similarity::basis(&declared, self.tasks.iter().map(|t| t.reward.as_slice()))
    }

    pub fn vectors(&self) -> TaskVectors {
        TaskVectors::new(
            self.basis(),
            self.tasks
                .iter()
                .map(|t| (t.name.as_str(), t.reward.as_slice())),
        )
    }

    pub fn task(&self, name: &str) -> Option<&TaskDecl> {
        self.tasks.iter().find(|t| t.name == name)
    }

    pub fn rule_set(&self, name: &str) -> Option<&RuleSet> {
        self.rules.iter().find(|r| r.name == name)
    }

    pub fn curriculum_names(&self) -> Vec<String> {
        self.curricula.iter().map(|c| c.name.clone()).collect()
    }

    /// The curricula declared in the root file itself (not in an import).
    pub fn own_curriculum_names(&self) -> Vec<String> {
        self.curricula
            .iter()
            .filter(|c| c.at.file == 0)
            .map(|c| c.name.clone())
            .collect()
    }

    /// Control steps per episode of a task.
    pub fn episode_steps(&self, task: &TaskDecl) -> Result<u32, BuildError> {
        let bad = |message: String| BuildError::Episode {
            task: task.name.clone(),
            at: task.at,
            message,
        };
        let steps = match &task.episode {
            EpisodeLength::Steps(n) => u64::from(*n),
            EpisodeLength::Seconds(s) => {
                if !(s.value > 0.0) {
                    return Err(bad(format!(
                        "episode {} s is not a positive duration",
                        s.text
                    )));
                }
                seconds_to_steps(s.value, &self.scene)
            }
        };
        if steps == 0 {
            return Err(bad(format!(
                "the episode is shorter than one control step ({} s)",
                self.scene.control_dt
            )));
        }
        u32::try_from(steps)
            .map_err(|_| bad(format!("{steps} control steps per episode is too many")))
    }

    /// Pick the curriculum a plan is for: by name; or, with `None`, the only one the root file
    /// declares (or the only one of the compilation, when the root declares none).
    /// `Ok(None)` when the compilation has none and none was asked for.
    pub fn select(&self, curriculum: Option<&str>) -> Result<Option<&CurriculumSpec>, BuildError> {
        match curriculum {
            Some(name) => self
                .curricula
                .iter()
                .find(|c| c.name == name)
                .map(Some)
                .ok_or_else(|| BuildError::UnknownCurriculum {
                    name: name.to_string(),
                    available: self.curriculum_names(),
                }),
            // The root file's own curricula first: an import's are reachable by name.
            None => {
                let own: Vec<&CurriculumSpec> =
                    self.curricula.iter().filter(|c| c.at.file == 0).collect();
                match (own.as_slice(), self.curricula.len()) {
                    ([only], _) => Ok(Some(only)),
                    ([], 0) => Ok(None),
                    ([], 1) => Ok(Some(&self.curricula[0])),
                    _ => Err(BuildError::AmbiguousCurriculum {
                        available: self.curriculum_names(),
                    }),
                }
            }
        }
    }

    /// The plan of one curriculum (see [`Compilation::select`]); with no curriculum, a plan
    /// with every task and no stages.
    pub fn plan(&self, curriculum: Option<&str>) -> Result<Plan, BuildError> {
        let cur = self.select(curriculum)?;
        let metric = cur
            .map(|c| curriculum_metric(c, &self.rules))
            .unwrap_or(Metric::Cosine);
        self.plan_for(cur, metric)
    }

    fn plan_for(&self, cur: Option<&CurriculumSpec>, metric: Metric) -> Result<Plan, BuildError> {
        let basis = self.basis();
        let vectors = TaskVectors::new(
            basis.clone(),
            self.tasks
                .iter()
                .map(|t| (t.name.as_str(), t.reward.as_slice())),
        );
        let mut steps = Vec::with_capacity(self.tasks.len());
        for t in &self.tasks {
            steps.push(self.episode_steps(t)?);
        }
        let components = basis
            .iter()
            .map(|name| {
                let c = self
                    .components
                    .iter()
                    .find(|c| &c.name == name)
                    .expect("the basis only holds declared components");
                Component {
                    name: c.name.clone(),
                    doc: c.doc.clone(),
                    expr: c.expr.clone(),
                }
            })
            .collect();
        let tasks = self
            .tasks
            .iter()
            .zip(&vectors.presence)
            .zip(&steps)
            .map(|((t, presence), steps)| Task {
                name: t.name.clone(),
                doc: t.doc.clone(),
                presence: presence.clone(),
                placements: ordered_placements(&t.placements),
                reward: t.reward.clone(),
                reward_scale: self.scene.control_dt,
                success: t.success.clone(),
                episode_steps: *steps,
            })
            .collect();
        let similarity = Similarity {
            metric: metric.name().to_string(),
            tasks: vectors.tasks.clone(),
            matrix: vectors.matrix(metric),
        };
        let (stages, name, doc, seeds, evaluation) = match cur {
            None => (
                Vec::new(),
                String::new(),
                None,
                Vec::new(),
                Evaluation {
                    every_episodes: 0,
                    episodes: 0,
                },
            ),
            Some(c) => {
                let lookup = |task: &str| {
                    self.tasks
                        .iter()
                        .position(|t| t.name == task)
                        .map(|i| steps[i])
                };
                let cx = ScheduleContext {
                    rules: &self.rules,
                    params: &self.params,
                    vectors: &vectors,
                    episode_steps: &lookup,
                    files: &self.files,
                };
                let stages = schedule(c, &cx).map_err(|errors| BuildError::Schedule {
                    curriculum: c.name.clone(),
                    errors,
                })?;
                (
                    stages,
                    c.name.clone(),
                    c.doc.clone(),
                    c.seeds.clone(),
                    c.evaluation.clone(),
                )
            }
        };
        Ok(Plan {
            kcac_plan: PLAN_VERSION,
            source: Source {
                file: self.file.clone(),
                sha256: self.sha256.clone(),
            },
            curriculum: name,
            doc,
            scene: self.scene.clone(),
            basis,
            components,
            tasks,
            similarity,
            stages,
            seeds,
            evaluation,
        })
    }
}

/// Blocks first, then goals, each in the order written (the order the runner applies them).
pub fn ordered_placements(placements: &[Placement]) -> Vec<Placement> {
    let mut out: Vec<Placement> = placements
        .iter()
        .filter(|p| p.entity.is_block())
        .cloned()
        .collect();
    out.extend(placements.iter().filter(|p| !p.entity.is_block()).cloned());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn benchmark_episode_is_1666_steps() {
        let s = benchmark_scene();
        assert_eq!(s.control_dt, 0.012);
        assert_eq!(seconds_to_steps(20.0, &s), 1666);
        assert_eq!(seconds_to_steps(12.0, &s), 1000);
        assert_eq!(seconds_to_steps(6.0, &scene(250, 10)), 150);
        assert_eq!(seconds_to_steps(20.0, &scene(250, 10)), 500);
        assert_eq!(seconds_to_steps(0.001, &s), 0);
    }
}
