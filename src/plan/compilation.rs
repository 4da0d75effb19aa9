//! A compilation as plain data — what the checker resolved, in declaration order — and the
//! building of a [`Plan`] from it.
//!
//! `lower` fills a [`Compilation`] from the checker's model; `generate` and the benchmarks
//! also build or extend one directly. Everything from here on is deterministic: the same
//! compilation always gives the same plan, byte for byte.

use super::ir::{
    Component, Evaluation, Placement, Plan, Scene, Similarity, Source, Success, Task, PLAN_VERSION,
};
use crate::analysis::schedule::{curriculum_metric, schedule, ScheduleContext, ScheduleError};
use crate::analysis::similarity::{self, Metric, TaskVectors};
use crate::check::model::{self as m, Curriculum, Loc, Program};
use crate::vocab::ActionMode;
use sha2::{Digest, Sha256};

/// A checked program with what its plans record about their source: the root file as given,
/// every file's display name and the sources' digest. The program itself is the checked
/// model, unchanged; `generate` and sweeps add curricula to it.
#[derive(Debug, Clone)]
pub struct Compilation {
    /// The root file as given on the command line.
    pub file: String,
    /// Display names of every file in load order (the root first); [`Loc::file`] indexes it.
    pub files: Vec<String>,
    /// SHA-256 of the root file and every imported file, concatenated in load order.
    pub sha256: String,
    /// The plan's scene (physics, control timing, action mode).
    pub scene: Scene,
    pub program: Program,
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
        loc: Loc,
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
            BuildError::Episode { task, loc, message } => {
                write!(f, "line {}: task `{task}`: {message}", loc.line)
            }
        }
    }
}

impl std::error::Error for BuildError {}

/// SHA-256 of every file's text, concatenated in load order.
pub fn sha256_of(program: &Program) -> String {
    let mut h = Sha256::new();
    for f in &program.files {
        h.update(f.text.as_bytes());
    }
    hex::encode(h.finalize())
}

/// `a/b/../c` → `a/c`, lexically (imports are named relative to the importer, so paths pile
/// up `..`; provenance shows the short form): the checker's one normaliser, on a string.
pub fn normalize(path: &str) -> String {
    crate::check::lexical_path(std::path::Path::new(path))
        .display()
        .to_string()
}

impl Compilation {
    /// A checked program; `file` is the root as the user gave it.
    pub fn new(program: Program, file: &str) -> Compilation {
        let files = program
            .files
            .iter()
            .enumerate()
            .map(|(i, f)| {
                if i == 0 {
                    file.to_string()
                } else {
                    normalize(&f.name())
                }
            })
            .collect();
        let written = &program.scene;
        Compilation {
            file: file.to_string(),
            files,
            sha256: sha256_of(&program),
            scene: Scene {
                action: written.action,
                action_rate: written.action_rate(),
                ..scene(written.physics_hz, written.skip_frame)
            },
            program,
        }
    }

    /// The components used by some task, in declaration order.
    pub fn basis(&self) -> Vec<String> {
        let declared: Vec<String> = self
            .program
            .components
            .iter()
            .map(|c| c.name.clone())
            .collect();
        similarity::basis(
            &declared,
            self.program.tasks.iter().map(|t| t.reward.as_slice()),
        )
    }

    pub fn vectors(&self) -> TaskVectors {
        TaskVectors::new(
            self.basis(),
            self.program
                .tasks
                .iter()
                .map(|t| (t.name.as_str(), t.reward.as_slice())),
        )
    }

    pub fn curriculum_names(&self) -> Vec<String> {
        self.program
            .curricula
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// The curricula declared in the root file itself (not in an import).
    pub fn own_curriculum_names(&self) -> Vec<String> {
        self.program
            .curricula
            .iter()
            .filter(|c| c.loc.file == 0)
            .map(|c| c.name.clone())
            .collect()
    }

    /// Control steps per episode of a task.
    pub fn episode_steps(&self, task: &m::Task) -> Result<u32, BuildError> {
        let bad = |message: String| BuildError::Episode {
            task: task.name.clone(),
            loc: task.loc,
            message,
        };
        let length = &task.episode.length;
        if task.episode.unit == m::EpisodeUnit::Seconds && !(length.value > 0.0) {
            return Err(bad(format!(
                "episode {} s is not a positive duration",
                length.text
            )));
        }
        let steps = task.episode.control_steps(&self.program.scene);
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
    pub fn select(&self, curriculum: Option<&str>) -> Result<Option<&Curriculum>, BuildError> {
        match curriculum {
            Some(name) => self
                .program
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
                let curricula = &self.program.curricula;
                let own: Vec<&Curriculum> = curricula.iter().filter(|c| c.loc.file == 0).collect();
                match (own.as_slice(), curricula.len()) {
                    ([only], _) => Ok(Some(only)),
                    ([], 0) => Ok(None),
                    ([], 1) => Ok(Some(&curricula[0])),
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
            .map(|c| curriculum_metric(c, &self.program.rules))
            .unwrap_or(Metric::Cosine);
        self.plan_for(cur, metric)
    }

    /// M over one curriculum — one of this compilation's, or one built from it (a sweep's
    /// grid point) — without the rest of the plan: its stages, or why it cannot be
    /// scheduled (a task's episode length included, which every plan needs).
    pub fn schedule(&self, cur: &Curriculum) -> Result<Vec<crate::vocab::Stage>, BuildError> {
        let mut steps = Vec::with_capacity(self.program.tasks.len());
        for t in &self.program.tasks {
            steps.push(self.episode_steps(t)?);
        }
        self.schedule_with(cur, &self.vectors(), &steps)
    }

    /// [`Compilation::schedule`] given the vectors and every task's episode steps.
    pub(super) fn schedule_with(
        &self,
        cur: &Curriculum,
        vectors: &TaskVectors,
        steps: &[u32],
    ) -> Result<Vec<crate::vocab::Stage>, BuildError> {
        let program = &self.program;
        let lookup = |task: &str| {
            program
                .tasks
                .iter()
                .position(|t| t.name == task)
                .map(|i| steps[i])
        };
        let cx = ScheduleContext {
            rules: &program.rules,
            params: &program.params,
            vectors,
            episode_steps: &lookup,
            files: &self.files,
        };
        schedule(cur, &cx).map_err(|errors| BuildError::Schedule {
            curriculum: cur.name.clone(),
            errors,
        })
    }

    fn plan_for(&self, cur: Option<&Curriculum>, metric: Metric) -> Result<Plan, BuildError> {
        let basis = self.basis();
        let program = &self.program;
        let vectors = TaskVectors::new(
            basis.clone(),
            program
                .tasks
                .iter()
                .map(|t| (t.name.as_str(), t.reward.as_slice())),
        );
        let mut steps = Vec::with_capacity(program.tasks.len());
        for t in &program.tasks {
            steps.push(self.episode_steps(t)?);
        }
        let components = basis
            .iter()
            .map(|name| {
                let c = program
                    .component(name)
                    .expect("the basis only holds declared components");
                Component {
                    name: c.name.clone(),
                    doc: c.doc.clone(),
                    expr: c.expr.clone(),
                }
            })
            .collect();
        let tasks = program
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
                success: Success {
                    expr: t.success.expr.clone(),
                    reduce: t.success.reduce,
                    solved_above: t.success.solved_above.clone(),
                },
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
                let stages = self.schedule_with(c, &vectors, &steps)?;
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
pub fn ordered_placements(placements: &[m::Placement]) -> Vec<Placement> {
    let plan = |p: &m::Placement| Placement {
        entity: p.entity,
        position: p.position.clone(),
        jitter_xy: p.jitter.clone(),
        yaw_deg: p.yaw.clone(),
    };
    let blocks = placements.iter().filter(|p| p.entity.is_block());
    let goals = placements.iter().filter(|p| !p.entity.is_block());
    blocks.chain(goals).map(plan).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn benchmark_episode_is_1666_steps() {
        assert_eq!(benchmark_scene().control_dt, 0.012);
    }
}
