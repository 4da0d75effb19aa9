//! Shared by the `run_*` tests: a hand-built plan, a small deterministic fake learner and a
//! fake task environment, and helpers to read run directories.
#![allow(dead_code)]

use kcac::env::{validate_action, Env, EnvError, Step};
use kcac::num::Num;
use kcac::plan::*;
use kcac::reward::{Expr, RewardItem};
use kcac::rl::SacConfig;
use kcac::run::{ActMode, Agent, AgentError, TrainingEnv, TrainingStats};
use std::path::Path;
use std::sync::{Arc, Mutex};

pub const OBS: usize = 4;
pub const ACT: usize = 2;

pub fn num(t: &str) -> Num {
    Num::parse(t).unwrap()
}

pub fn params(name: &str, lr: &str) -> Params {
    Params {
        name: name.into(),
        learning_rate: num(lr),
        tau: num("0.005"),
        gamma: num("0.99"),
        ent_coef: EntCoef::Auto { init: num("1") },
        target_entropy: TargetEntropy::Auto,
        batch_size: 8,
        buffer_size: 1000,
        learning_starts: 5,
        train_freq: 1,
        gradient_steps: 1,
        hidden: vec![8],
        n_step: 1,
        critic_layer_norm: false,
        script: None,
        demos: 0,
        demo_ratio: None,
        demo_bc: None,
        scripted_starts: None,
    }
}

pub fn task(name: &str, episode_steps: u32) -> Task {
    Task {
        name: name.into(),
        doc: None,
        presence: vec![1, 1],
        placements: vec![],
        reward: vec![
            RewardItem::Term {
                weight: num("1"),
                component: "approach".into(),
            },
            RewardItem::Term {
                weight: num("1"),
                component: "bonus".into(),
            },
        ],
        reward_scale: 1.0,
        success: Success {
            expr: Expr::Num { value: num("0") },
            reduce: Reduce::Last,
            solved_above: num("0.9"),
        },
        episode_steps,
    }
}

pub fn stage(task: &str, transition: Transition, p: Params, episode_steps: u32) -> Stage {
    let max_episodes = match &transition {
        Transition::Episodes { episodes } => *episodes,
        Transition::Metric { at_most, .. } => *at_most,
    };
    Stage {
        task: task.into(),
        transition,
        max_episodes,
        max_steps: max_episodes as u64 * episode_steps as u64,
        params: p,
        transfer: Transfer::default(),
        provenance: vec![],
    }
}

pub fn metric(cmp: Cmp, threshold: &str, window: u32, at_most: u32) -> Transition {
    Transition::Metric {
        metric: Metric::Success,
        cmp,
        threshold: num(threshold),
        window,
        at_most,
    }
}

/// Three stages: `reach` for 3 episodes, `push` until success >= 0 over 2 episodes (fires
/// at its 2nd episode), `place` until success >= 2 (impossible) over 2, at most 4.
pub fn three_stage_plan(steps: u32) -> Plan {
    let component = |n: &str| Component {
        name: n.into(),
        doc: None,
        expr: Expr::Num { value: num("0") },
    };
    Plan {
        kcac_plan: PLAN_VERSION,
        source: Source {
            file: "test.kcac".into(),
            sha256: "0".repeat(64),
        },
        curriculum: "fake_three".into(),
        doc: None,
        scene: Scene {
            physics_hz: 250,
            skip_frame: 3,
            control_dt: 0.012,
            action: Default::default(),
            action_rate: None,
        },
        basis: vec!["approach".into(), "bonus".into()],
        components: vec![component("approach"), component("bonus")],
        tasks: vec![
            task("reach", steps),
            task("push", steps),
            task("place", steps + 2),
        ],
        similarity: Similarity {
            metric: "cosine".into(),
            tasks: vec!["reach".into(), "push".into(), "place".into()],
            matrix: vec![vec![1.0; 3]; 3],
        },
        stages: vec![
            stage(
                "reach",
                Transition::Episodes { episodes: 3 },
                params("p1", "0.01"),
                steps,
            ),
            stage(
                "push",
                metric(Cmp::Ge, "0", 2, 5),
                params("p2", "0.002"),
                steps,
            ),
            stage(
                "place",
                metric(Cmp::Ge, "2", 2, 4),
                params("p3", "0.0005"),
                steps + 2,
            ),
        ],
        seeds: vec![0],
        evaluation: Evaluation {
            every_episodes: 2,
            episodes: 2,
        },
    }
}

/// `plan` as the executor takes it (it must be consistent).
pub fn runnable(plan: &Plan) -> RunnablePlan {
    RunnablePlan::new(plan.clone()).unwrap_or_else(|e| panic!("the test plan is not runnable: {e}"))
}

/// Give stage `stage` of `plan` another transition, with `max_episodes` and `max_steps` to
/// match (as the compiler writes them).
pub fn set_transition(plan: &mut Plan, stage: usize, transition: Transition) {
    let steps = plan
        .tasks
        .iter()
        .find(|t| t.name == plan.stages[stage].task)
        .map(|t| t.episode_steps)
        .expect("the stage's task");
    let s = &mut plan.stages[stage];
    s.max_episodes = match &transition {
        Transition::Episodes { episodes } => *episodes,
        Transition::Metric { at_most, .. } => *at_most,
    };
    s.max_steps = u64::from(s.max_episodes) * u64::from(steps);
    s.transition = transition;
}

/// A point on a line that must reach a goal drawn from the reset seed.
pub struct FakeEnv {
    pub task: String,
    x: f64,
    goal: f64,
    prev_dist: f64,
    t: u32,
    steps: u32,
    running: bool,
    contributions: [f64; 2],
    success: f64,
    /// Fail the step with this index (0-based, every episode) with `Diverged`.
    pub fail_at_step: Option<u32>,
}

impl FakeEnv {
    pub fn new(task: &Task) -> FakeEnv {
        FakeEnv {
            task: task.name.clone(),
            x: 0.0,
            goal: 0.0,
            prev_dist: 0.0,
            t: 0,
            steps: task.episode_steps,
            running: false,
            contributions: [0.0; 2],
            success: 0.0,
            fail_at_step: None,
        }
    }

    fn write_obs(&self, obs: &mut [f32]) {
        obs[0] = self.x as f32;
        obs[1] = self.goal as f32;
        obs[2] = (self.goal - self.x) as f32;
        obs[3] = self.t as f32 / self.steps as f32;
    }
}

impl Env for FakeEnv {
    fn observation_dim(&self) -> usize {
        OBS
    }
    fn action_dim(&self) -> usize {
        ACT
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        self.goal = ((seed % 1000) as f64 / 1000.0) * 2.0 - 1.0;
        self.x = 0.0;
        self.t = 0;
        self.prev_dist = (self.goal - self.x).abs();
        self.running = true;
        self.write_obs(obs);
        Ok(())
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        validate_action(action, ACT)?;
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        if self.fail_at_step == Some(self.t) {
            self.running = false;
            return Err(EnvError::Diverged {
                what: "fake divergence".into(),
            });
        }
        self.x += 0.2 * action[0].clamp(-1.0, 1.0) as f64;
        self.t += 1;
        let dist = (self.goal - self.x).abs();
        self.contributions = [self.prev_dist - dist, if dist < 0.1 { 0.1 } else { 0.0 }];
        self.prev_dist = dist;
        self.success = (1.0 - dist).clamp(0.0, 1.0);
        let truncated = self.t >= self.steps;
        if truncated {
            self.running = false;
        }
        self.write_obs(obs);
        Ok(Step {
            reward: self.contributions.iter().sum(),
            terminated: false,
            truncated,
        })
    }
}

impl TrainingEnv for FakeEnv {
    fn component_names(&self) -> Vec<String> {
        vec!["approach".into(), "bonus".into()]
    }
    fn contributions(&self) -> &[f64] {
        &self.contributions
    }
    fn success(&self) -> f64 {
        self.success
    }
}

/// What the fake learner was asked to do, for assertions.
#[derive(Debug, Clone, PartialEq)]
pub enum Call {
    New { seed: u64, lr: f64 },
    Switch { lr: f64, weights: bool },
    Load,
}

pub type CallLog = Arc<Mutex<Vec<Call>>>;

/// A linear policy with exploration noise from its own generator, "learning" from every
/// transition, so that its behaviour depends on its whole history (as SAC's does).
#[derive(serde::Serialize, serde::Deserialize)]
pub struct FakeAgent {
    w: Vec<f64>,
    rng: u64,
    lr: f64,
    updates: u64,
    last_reward: f64,
    #[serde(skip)]
    calls: Option<CallLog>,
    seed: u64,
}

fn xorshift(s: &mut u64) -> f64 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    (*s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

impl FakeAgent {
    pub fn new(seed: u64, config: &SacConfig, calls: Option<CallLog>) -> FakeAgent {
        let mut rng = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let w = (0..OBS * ACT).map(|_| 0.1 * xorshift(&mut rng)).collect();
        if let Some(c) = &calls {
            c.lock().unwrap().push(Call::New {
                seed,
                lr: config.learning_rate,
            });
        }
        FakeAgent {
            w,
            rng,
            lr: config.learning_rate,
            updates: 0,
            last_reward: 0.0,
            calls,
            seed,
        }
    }
}

impl Agent for FakeAgent {
    fn act(&mut self, obs: &[f32], mode: ActMode, action: &mut [f32]) -> Result<(), AgentError> {
        for (a, out) in action.iter_mut().enumerate() {
            let mean: f64 = (0..OBS).map(|i| self.w[a * OBS + i] * obs[i] as f64).sum();
            let noise = match mode {
                ActMode::Explore => 0.5 * xorshift(&mut self.rng),
                ActMode::Deterministic => 0.0,
            };
            *out = (mean + noise).tanh() as f32;
        }
        Ok(())
    }
    fn observe(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f64,
        _next: &[f32],
        _terminated: bool,
        _truncated: bool,
    ) -> Result<usize, AgentError> {
        for a in 0..ACT {
            for i in 0..OBS {
                self.w[a * OBS + i] += self.lr * reward * action[a] as f64 * obs[i] as f64;
            }
        }
        self.updates += 1;
        self.last_reward = reward;
        Ok(1)
    }
    fn training_stats(&self) -> Result<TrainingStats, AgentError> {
        Ok(TrainingStats {
            critic_loss: Some(self.last_reward.abs()),
            actor_loss: Some(-self.last_reward),
            alpha: Some(self.lr),
        })
    }
    fn switch_stage(&mut self, config: &SacConfig, transfer: &Transfer) -> Result<(), AgentError> {
        if let Some(c) = &self.calls {
            c.lock().unwrap().push(Call::Switch {
                lr: config.learning_rate,
                weights: transfer.weights,
            });
        }
        self.lr = config.learning_rate;
        if !transfer.weights {
            let fresh = FakeAgent::new(self.seed ^ 0xABCD, config, None);
            self.w = fresh.w;
        }
        Ok(())
    }
    fn save_checkpoint(&self, dir: &Path) -> Result<(), AgentError> {
        let json = serde_json::to_vec(self).map_err(|e| AgentError(e.to_string()))?;
        std::fs::write(dir.join("fake_agent.json"), json).map_err(|e| AgentError(e.to_string()))
    }
    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), AgentError> {
        let bytes =
            std::fs::read(dir.join("fake_agent.json")).map_err(|e| AgentError(e.to_string()))?;
        let loaded: FakeAgent =
            serde_json::from_slice(&bytes).map_err(|e| AgentError(e.to_string()))?;
        if let Some(c) = &self.calls {
            c.lock().unwrap().push(Call::Load);
        }
        let calls = self.calls.take();
        *self = FakeAgent { calls, ..loaded };
        Ok(())
    }
    fn save_weights(&self, dir: &Path) -> Result<(), AgentError> {
        std::fs::write(
            dir.join("weights.json"),
            serde_json::to_vec(&self.w).unwrap(),
        )
        .map_err(|e| AgentError(e.to_string()))
    }
    fn weights_digest(&self) -> Result<String, AgentError> {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for w in &self.w {
            for b in w.to_bits().to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x100_0000_01b3);
            }
        }
        Ok(format!("{h:016x}"))
    }
}

/// Rows of a CSV file as header → value maps, in order.
pub fn read_csv(path: &Path) -> Vec<Vec<(String, String)>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let headers: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(rec.len(), headers.len(), "{}: ragged row", path.display());
            headers
                .iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

pub fn column(rows: &[Vec<(String, String)>], name: &str) -> Vec<String> {
    rows.iter()
        .map(|r| {
            r.iter()
                .find(|(k, _)| k == name)
                .unwrap_or_else(|| panic!("no column {name}"))
                .1
                .clone()
        })
        .collect()
}

/// The CSV without the timing columns, for comparing two runs.
pub fn without_timings(rows: &[Vec<(String, String)>]) -> Vec<Vec<(String, String)>> {
    let timing = ["env_s", "act_s", "learn_s", "wall_s", "elapsed_s"];
    rows.iter()
        .map(|r| {
            r.iter()
                .filter(|(k, _)| !timing.contains(&k.as_str()))
                .cloned()
                .collect()
        })
        .collect()
}

pub fn read_events(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("bad event line {l}: {e}")))
        .collect()
}

pub fn events_of<'a>(events: &'a [serde_json::Value], kind: &str) -> Vec<&'a serde_json::Value> {
    events.iter().filter(|e| e["event"] == kind).collect()
}
