//! Synthetic sweeps for the `kcacc rules fit` tests: a real sweep directory (written by
//! `kcacc sweep --slurm`, so its manifest, plans and point views are the real ones) whose
//! jobs' run directories are then written by hand with known success curves.
#![allow(dead_code)]

use crate::cli_support::{kcacc, text};
use std::path::{Path, PathBuf};

/// Three tasks over four components: `target` (a, b), `near` (a, b, c; cosine 0.816 with
/// the target) and `far` (a, c, d; 0.408). Two params sets for the target stage; the
/// target stage runs 30 episodes of 8 steps, with no success window of its own. Two rules
/// blocks for `--against`.
pub const FIXTURE: &str = r#"// Synthetic sweeps for the `rules fit` tests.
component a = delta(dist(tips, block_2))
component b = overlap(block_2, goal_2)
component c = clamp(1 - (dist(tips, block_2) - 0.02) / (0.30 - 0.02), 0, 1)
component d = block_2.z

task target {
  block_1 = goal_1
  goal_2 = init(block_2)
  reward = -750 a + 1 b
  success = b
  episode 8 steps
}
task near extends target { reward = -750 a + 1 b + 1 c }
task far extends target { reward = -750 a + 1 c + 1 d }

params fast {
  learning_rate 1e-3, tau 5e-3, gamma 0.95, ent_coef auto, target_entropy auto,
  batch_size 8, buffer_size 1000, learning_starts 10, hidden [16]
}
params slow {
  learning_rate 1e-4, tau 5e-3, gamma 0.95, ent_coef auto, target_entropy auto,
  batch_size 8, buffer_size 1000, learning_starts 10, hidden [16]
}

/// Written rules to read the grid through (`--against`): `guess` chooses (5, fast) at
/// both similarities, `off_grid` a length no sweep ran.
rules guess {
  similarity < 0.6  => after 5 episodes, next fast
  similarity >= 0.6 => after 5 episodes, next fast
}
rules off_grid {
  similarity in [0, 1] => after 3 episodes
}

curriculum near_target {
  default fast
  stage near for 2 episodes
  stage target for 30 episodes
}
curriculum far_target {
  default fast
  stage far for 2 episodes
  stage target for 30 episodes
}
curriculum far_direct {
  default fast
  stage far for 30 episodes
}

sweep near_grid {
  curriculum near_target
  stage near for [2, 5] episodes
  stage target with [fast, slow]
  seeds SEEDS
}
sweep far_grid {
  curriculum far_target
  stage far for [2, 5] episodes
  seeds SEEDS
}
sweep flat_grid {
  curriculum near_target
  seeds SEEDS
}
sweep other_target {
  curriculum far_direct
  stage far for [10, 20] episodes
  seeds SEEDS
}
"#;

/// The fixture with its sweeps' seeds, written into `dir`.
pub fn fixture(dir: &Path, seeds: &[u64]) -> PathBuf {
    let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
    let path = dir.join("fit.kcac");
    std::fs::write(
        &path,
        FIXTURE.replace("SEEDS", &format!("[{}]", list.join(", "))),
    )
    .unwrap();
    path
}

/// One job of a sweep directory (from its jobs.tsv and manifest).
#[derive(Debug, Clone)]
pub struct JobRef {
    pub seed: u64,
    pub dir: PathBuf,
    /// `key=value` of the job's grid point.
    pub settings: Vec<(String, String)>,
}

impl JobRef {
    pub fn get(&self, key: &str) -> Option<&str> {
        self.settings
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// `kcacc sweep FILE NAME --slurm DIR`: the sweep directory, nothing run.
pub fn write_sweep(file: &Path, name: &str, dir: &Path) -> Vec<JobRef> {
    let o = kcacc(&[
        "sweep",
        file.to_str().unwrap(),
        name,
        "--slurm",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    manifest["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| JobRef {
            seed: j["seed"].as_u64().unwrap(),
            dir: dir.join(j["dir"].as_str().unwrap()),
            settings: j["settings"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| {
                    (
                        s["key"].as_str().unwrap().to_string(),
                        s["value"].as_str().unwrap().to_string(),
                    )
                })
                .collect(),
        })
        .collect()
}

/// Write a job's seed directory: each stage's per-episode success values in order (the
/// return column repeats them); `finished` adds the run's `finished` event.
pub fn write_run(job: &JobRef, stages: &[Vec<f64>], finished: bool) {
    let seed_dir = job.dir.join(format!("seed_{}", job.seed));
    std::fs::create_dir_all(&seed_dir).unwrap();
    // Written by the run's own row type, as a real run writes it (no components).
    let mut csv = kcac::run::episodes_header(&[]).unwrap();
    let mut episode = 0u64;
    for (s, values) in stages.iter().enumerate() {
        for (k, v) in values.iter().enumerate() {
            episode += 1;
            let row = kcac::run::EpisodeRow {
                seed: job.seed,
                stage: s + 1,
                task: "t".into(),
                stage_episode: k as u32 + 1,
                episode,
                env_steps: episode * 8,
                steps: 8,
                episode_return: *v,
                success: *v,
                ended: kcac::run::Ended::TimeLimit,
                components: Vec::new(),
                updates: 0,
                critic_loss: f64::NAN,
                actor_loss: f64::NAN,
                alpha: f64::NAN,
                env_s: 0.0,
                act_s: 0.0,
                learn_s: 0.0,
                wall_s: 0.01,
                elapsed_s: episode as f64 * 0.01,
                start_step: None,
            };
            csv.extend(row.record().unwrap());
        }
    }
    std::fs::write(seed_dir.join("episodes.csv"), csv).unwrap();
    // Only the line the fit reads: whether the seed finished.
    let mut events = Vec::new();
    if finished {
        let record = kcac::run::Record {
            seed: job.seed,
            time: 0.0,
            elapsed_s: 1.0,
            event: kcac::run::Event::Finished {
                episodes: episode,
                env_steps: episode * 8,
                wall_s: 1.0,
            },
        };
        events = record.to_line().unwrap();
    }
    std::fs::write(seed_dir.join("events.jsonl"), events).unwrap();
}

/// A target curve of `n` episodes: unsolved (0) until episode `from` (1-based), then solved.
pub fn step_curve(n: usize, from: usize) -> Vec<f64> {
    (1..=n).map(|k| if k >= from { 1.0 } else { 0.0 }).collect()
}

/// A target curve that never succeeds.
pub fn flat_curve(n: usize) -> Vec<f64> {
    vec![0.0; n]
}
