//! `events.jsonl`: what happened to a seed, one JSON object per line, as one typed
//! [`Event`] shared by the writer (the executor) and every reader (`report`, `sweep`).
//!
//! A line is `{"event": KIND, "seed": S, "time": T, "elapsed_s": E, ...the kind's fields}`:
//! the kind first, then the three fields every event has, then the kind's own (see
//! `docs/running.md`). [`Record`] writes exactly that layout and reads it back.

use super::error::DirError;
use super::files::AppendLog;
use crate::num::Num;
use crate::vocab::{Cmp, Metric, Params, Script, Transfer, Transition};
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// The kind of the event that ends a finished seed's log (`sweep`'s Slurm collect script
/// looks for `"event":"finished"`).
pub const FINISHED_KIND: &str = "finished";

/// One event of a seed's run, tagged by its kind in the `event` field.
// A stage start carries the learner's whole configuration; events are made a few times per
// episode at most and written at once, so the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// A seed started from scratch.
    SeedStart {
        curriculum: String,
        stages: usize,
        obs_dim: usize,
        act_dim: usize,
        kcacc_version: String,
    },
    /// A stage began (1-based `stage`).
    StageStart {
        stage: usize,
        stages: usize,
        task: String,
        episode: u64,
        env_steps: u64,
        #[serde(deserialize_with = "buffered_transition")]
        transition: Transition,
        max_episodes: u32,
        /// The parameter set's name.
        params: String,
        /// The stage's parameters as the plan holds them (numbers as written).
        config: LoggedParams,
        /// What carried over from the previous stage; `null` for the first stage.
        transfer: Option<Transfer>,
        weights_digest: String,
    },
    /// A stage's demonstrations went into the learner's demonstration buffer: `episodes`
    /// episodes of the stage's script, `steps` environment steps in all (counted in
    /// `env_steps`, which is the seed's total after them), `success` their mean success.
    Demonstrations {
        stage: usize,
        task: String,
        script: Script,
        episodes: u32,
        steps: u64,
        env_steps: u64,
        success: f64,
    },
    /// An evaluation round's means.
    Evaluation {
        evaluation: u32,
        stage: usize,
        stage_episode: u32,
        episode: u64,
        episodes: u32,
        mean_success: f64,
        mean_return: f64,
    },
    /// The stage's transition fired.
    Transition {
        stage: usize,
        task: String,
        stage_episode: u32,
        episode: u64,
        env_steps: u64,
        condition: Fired,
        reason: String,
    },
    /// A stage ended; its weights are in `weights` (relative to the run directory).
    StageEnd {
        stage: usize,
        task: String,
        episodes: u32,
        episode: u64,
        env_steps: u64,
        weights: PathBuf,
        weights_digest: String,
    },
    /// A resume checkpoint was written (`path` relative to the run directory).
    Checkpoint {
        kind: CheckpointKind,
        path: PathBuf,
        stage: usize,
        episode: u64,
        env_steps: u64,
        partial_steps: Option<u32>,
    },
    /// An environment step failed (the episode ends; repeated failures stop the seed).
    EnvError {
        #[serde(flatten)]
        during: EnvErrorAt,
        step: u32,
        message: String,
    },
    /// A stop was requested; a checkpoint follows.
    Interrupted {
        episode: u64,
        #[serde(flatten)]
        during: InterruptedAt,
    },
    /// The seed continued from a checkpoint.
    Resumed {
        /// The checkpoint directory's name (`latest`, `previous`).
        checkpoint: Option<String>,
        fell_back_to_previous: bool,
        stage: usize,
        stage_episode: u32,
        episode: u64,
        env_steps: u64,
        partial_steps: Option<u32>,
    },
    /// The seed stopped with this error.
    Error { message: String },
    /// Every stage has run.
    Finished {
        episodes: u64,
        env_steps: u64,
        wall_s: f64,
    },
}

/// A [`Transition`] read inside an event. The plan's own reader asks serde_json for each
/// number's written text, which an internally tagged enum such as [`Event`] has already
/// buffered away; this one takes the numbers' values.
fn buffered_transition<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Transition, D::Error> {
    #[derive(Deserialize)]
    #[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
    enum Buffered {
        Episodes {
            episodes: u32,
        },
        Metric {
            metric: Metric,
            cmp: Cmp,
            threshold: Num,
            window: u32,
            at_most: u32,
        },
    }
    Ok(match Buffered::deserialize(d)? {
        Buffered::Episodes { episodes } => Transition::Episodes { episodes },
        Buffered::Metric {
            metric,
            cmp,
            threshold,
            window,
            at_most,
        } => Transition::Metric {
            metric,
            cmp,
            threshold,
            window,
            at_most,
        },
    })
}

/// Why a checkpoint was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CheckpointKind {
    Start,
    Periodic,
    Interrupt,
    Stage,
    Final,
}

/// Where an environment error happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EnvErrorAt {
    Training { episode: u64, stage_episode: u32 },
    Evaluation { evaluation: u32, eval_episode: u32 },
}

/// Where a stop request caught the seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum InterruptedAt {
    /// Between training episodes (`partial_steps` absent) or inside one.
    Training {
        env_steps: u64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        partial_steps: Option<u32>,
    },
    /// During the evaluation after episode `episode`.
    Evaluation { during: Phase },
}

/// The only phase named by [`InterruptedAt::Evaluation`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    Evaluation,
}

/// The condition that ended a stage, as logged in `events.jsonl` (the executor's
/// transition tracker says which fired).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Fired {
    /// A fixed-length stage reached its episode count.
    Episodes { episodes: u32 },
    /// The moving mean of `metric` satisfied the comparison.
    Metric {
        metric: Metric,
        cmp: Cmp,
        threshold: f64,
        window: u32,
        mean: f64,
    },
    /// A metric stage reached its cap without the condition holding.
    AtMost { at_most: u32, mean: Option<f64> },
}

impl Fired {
    /// For people: `success mean over 50 episodes 0.934 >= 0.9`.
    pub fn describe(&self) -> String {
        match self {
            Fired::Episodes { episodes } => format!("after {episodes} episodes"),
            Fired::Metric {
                metric,
                cmp,
                threshold,
                window,
                mean,
            } => format!(
                "{} mean over the last {window} episodes {mean:.4} {} {threshold}",
                Metric::as_str(*metric),
                Cmp::symbol(*cmp)
            ),
            Fired::AtMost { at_most, .. } => {
                format!("at most {at_most} episodes (condition not met)")
            }
        }
    }
}

/// A stage's parameters as its `stage_start` event logs them: the plan's own `params` entry,
/// so the log says what the plan said. Logs written before that held the learner's
/// configuration instead ([`LearnerConfig`]); they still read.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum LoggedParams {
    Plan(Params),
    Learner(LearnerConfig),
}

impl<'de> Deserialize<'de> for LoggedParams {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        // Inside the tagged `Event` serde has buffered the line, and the plan's readers of
        // tagged values want raw JSON text: read it as a value, then as text again (the
        // numbers keep their values, not their spelling). Only the plan's entry has a name.
        let value = Value::deserialize(d)?;
        let text = value.to_string();
        if value.get("name").is_some() {
            serde_json::from_str(&text).map(LoggedParams::Plan)
        } else {
            serde_json::from_str(&text).map(LoggedParams::Learner)
        }
        .map_err(D::Error::custom)
    }
}

/// The learner's configuration, as `stage_start` events logged it before they logged the
/// plan's parameters ([`LoggedParams`]); read, never written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnerConfig {
    pub learning_rate: f64,
    pub tau: f64,
    pub gamma: f64,
    pub ent_coef: EntCoefLog,
    pub target_entropy: Option<f64>,
    pub batch_size: usize,
    pub buffer_size: usize,
    pub learning_starts: usize,
    pub train_freq: usize,
    pub gradient_steps: usize,
    pub hidden: Vec<usize>,
    pub n_step: usize,
    /// Absent in logs of runs without it (and before it existed).
    #[serde(default, skip_serializing_if = "is_false")]
    pub critic_layer_norm: bool,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub demo_ratio: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub demo_bc: f64,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case")]
pub enum EntCoefLog {
    Fixed { value: f64 },
    Auto { init: f64 },
}

/// One line of `events.jsonl`: the fields every event has, and the event.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Record {
    pub seed: u64,
    /// Unix seconds, millisecond resolution.
    pub time: f64,
    /// Seconds since the seed started, over all sessions, millisecond resolution.
    pub elapsed_s: f64,
    #[serde(flatten)]
    pub event: Event,
}

impl Serialize for Record {
    /// `event` first, then `seed`, `time`, `elapsed_s`, then the kind's fields in order.
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error;
        // Spliced as text rather than rebuilt through `Value`, which would re-spell the
        // numbers a plan's parameters keep as written (`1e-3`).
        let event = json_text::<_, S::Error>(&self.event)?;
        // serde writes the tag first, `{"event":"kind"`, then `,` or `}` (kinds are
        // snake_case words, with neither in them).
        let tag_end = event
            .get(1..)
            .and_then(|rest| rest.find([',', '}']))
            .map(|i| i + 1)
            .ok_or_else(|| S::Error::custom("an event is a JSON object"))?;
        let line = format!(
            "{},\"seed\":{},\"time\":{},\"elapsed_s\":{}{}",
            &event[..tag_end],
            json_text::<_, S::Error>(&self.seed)?,
            json_text::<_, S::Error>(&self.time)?,
            json_text::<_, S::Error>(&self.elapsed_s)?,
            &event[tag_end..]
        );
        RawValue::from_string(line)
            .map_err(S::Error::custom)?
            .serialize(s)
    }
}

/// One value's JSON text, its error as the serializer's.
fn json_text<T: Serialize, E: serde::ser::Error>(x: &T) -> Result<String, E> {
    serde_json::to_string(x).map_err(E::custom)
}

impl Record {
    /// The record's line, newline included.
    pub fn to_line(&self) -> Result<Vec<u8>, serde_json::Error> {
        let mut line = serde_json::to_vec(self)?;
        line.push(b'\n');
        Ok(line)
    }
}

/// Seconds rounded to milliseconds, as the log keeps them.
fn millis(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// The writer of one seed's `events.jsonl`.
pub struct Events {
    pub log: AppendLog,
    seed: u64,
}

impl Events {
    pub fn new(log: AppendLog, seed: u64) -> Events {
        Events { log, seed }
    }

    /// Append one event, stamped with the seed, the time now and `elapsed_s`.
    pub fn emit(&mut self, event: Event, elapsed_s: f64) -> Result<(), DirError> {
        let time = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0);
        let record = Record {
            seed: self.seed,
            time: millis(time),
            elapsed_s: millis(elapsed_s),
            event,
        };
        let line = record
            .to_line()
            .map_err(|e| DirError::Format(format!("an event cannot be written: {e}")))?;
        self.log.append(&line)
    }
}

/// A line of a log that cannot be read, with its place.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}, line {line}: {message}", path.display())]
pub struct LogError {
    pub path: PathBuf,
    /// 1-based.
    pub line: u64,
    pub message: String,
}

/// The complete lines of a log: an unterminated last line is a write in progress, or one
/// torn by a crash, and is left out.
pub fn complete_text(path: &Path) -> std::io::Result<String> {
    let mut text = std::fs::read_to_string(path)?;
    match text.rfind('\n') {
        Some(i) => text.truncate(i + 1),
        None => text.clear(),
    }
    Ok(text)
}

/// Every complete record of an `events.jsonl` text (`path` names it in errors).
pub fn parse_events(text: &str, path: &Path) -> Result<Vec<Record>, LogError> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| LogError {
                path: path.to_path_buf(),
                line: i as u64 + 1,
                message: e.to_string(),
            })
        })
        .collect()
}

/// How a seed's events end: finished (and its wall time then), or not. A `resumed` after a
/// `finished` (the final checkpoint was lost and the logs were cut back) means not finished.
pub fn finished(records: &[Record]) -> Option<f64> {
    let mut finished = None;
    for r in records {
        match r.event {
            Event::Finished { wall_s, .. } => finished = Some(wall_s),
            Event::Resumed { .. } => finished = None,
            _ => {}
        }
    }
    finished
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(event: Event) -> Record {
        Record {
            seed: 3,
            time: 1765900000.125,
            elapsed_s: 0.0,
            event,
        }
    }

    fn round_trip(line: &str) {
        let r: Record = serde_json::from_str(line).unwrap_or_else(|e| panic!("{line}: {e}"));
        let again = String::from_utf8(r.to_line().unwrap()).unwrap();
        assert_eq!(again.trim_end(), line, "written back differently");
    }

    #[test]
    fn lines_keep_the_layout_kind_first_then_seed_time_elapsed() {
        let line = record(Event::Finished {
            episodes: 12,
            env_steps: 480,
            wall_s: 1.5,
        })
        .to_line()
        .unwrap();
        let line = String::from_utf8(line).unwrap();
        assert!(line.starts_with(&format!("{{\"event\":\"{FINISHED_KIND}\",")));
        assert_eq!(
            line,
            "{\"event\":\"finished\",\"seed\":3,\"time\":1765900000.125,\"elapsed_s\":0.0,\
             \"episodes\":12,\"env_steps\":480,\"wall_s\":1.5}\n"
        );
    }

    #[test]
    fn every_kind_reads_back_to_the_same_line() {
        // Lines as the json!-built writer before the typed events wrote them.
        for line in [
            r#"{"event":"seed_start","seed":0,"time":1765900000.0,"elapsed_s":0.0,"curriculum":"quick","stages":2,"obs_dim":84,"act_dim":9,"kcacc_version":"0.1.0"}"#,
            r#"{"event":"stage_start","seed":0,"time":1.5,"elapsed_s":0.001,"stage":1,"stages":2,"task":"reach","episode":0,"env_steps":0,"transition":{"kind":"episodes","episodes":3},"max_episodes":3,"params":"p1","config":{"learning_rate":0.01,"tau":0.005,"gamma":0.99,"ent_coef":{"mode":"auto","init":1.0},"target_entropy":null,"batch_size":8,"buffer_size":1000,"learning_starts":5,"train_freq":1,"gradient_steps":1,"hidden":[8],"n_step":1},"transfer":null,"weights_digest":"ab"}"#,
            r#"{"event":"stage_start","seed":0,"time":1.5,"elapsed_s":0.029,"stage":2,"stages":2,"task":"lift","episode":3,"env_steps":24,"transition":{"kind":"metric","metric":"success","cmp":"ge","threshold":0.9,"window":2,"at_most":3},"max_episodes":3,"params":"tiny_slow","config":{"learning_rate":0.0001,"tau":0.005,"gamma":0.95,"ent_coef":{"mode":"fixed","value":0.1},"target_entropy":-9.0,"batch_size":4,"buffer_size":1000,"learning_starts":10,"train_freq":1,"gradient_steps":1,"hidden":[16],"n_step":1},"transfer":{"weights":true,"alpha":false,"optimizer":false,"buffer":false},"weights_digest":"ef"}"#,
            r#"{"event":"evaluation","seed":0,"time":1.5,"elapsed_s":2.0,"evaluation":1,"stage":1,"stage_episode":2,"episode":2,"episodes":2,"mean_success":0.5,"mean_return":-1.25}"#,
            r#"{"event":"checkpoint","seed":0,"time":1.5,"elapsed_s":2.0,"kind":"interrupt","path":"seed_0/checkpoints/latest","stage":2,"episode":4,"env_steps":20,"partial_steps":3}"#,
            r#"{"event":"checkpoint","seed":0,"time":1.5,"elapsed_s":2.0,"kind":"periodic","path":"seed_0/checkpoints/latest","stage":2,"episode":4,"env_steps":20,"partial_steps":null}"#,
            r#"{"event":"env_error","seed":0,"time":1.5,"elapsed_s":2.0,"episode":5,"stage_episode":1,"step":3,"message":"diverged"}"#,
            r#"{"event":"env_error","seed":0,"time":1.5,"elapsed_s":2.0,"evaluation":2,"eval_episode":1,"step":0,"message":"diverged"}"#,
            r#"{"event":"interrupted","seed":0,"time":1.5,"elapsed_s":2.0,"episode":4,"env_steps":20}"#,
            r#"{"event":"interrupted","seed":0,"time":1.5,"elapsed_s":2.0,"episode":5,"env_steps":23,"partial_steps":3}"#,
            r#"{"event":"interrupted","seed":0,"time":1.5,"elapsed_s":2.0,"episode":4,"during":"evaluation"}"#,
            r#"{"event":"resumed","seed":0,"time":1.5,"elapsed_s":2.0,"checkpoint":"latest","fell_back_to_previous":false,"stage":2,"stage_episode":1,"episode":4,"env_steps":20,"partial_steps":null}"#,
            r#"{"event":"error","seed":0,"time":1.5,"elapsed_s":2.0,"message":"learner: boom"}"#,
            r#"{"event":"stage_end","seed":0,"time":1.5,"elapsed_s":2.0,"stage":1,"task":"reach","episodes":3,"episode":3,"env_steps":15,"weights":"seed_0/checkpoints/stage_1_reach","weights_digest":"cd"}"#,
            r#"{"event":"finished","seed":0,"time":1.5,"elapsed_s":2.0,"episodes":9,"env_steps":49,"wall_s":2.0}"#,
        ] {
            round_trip(line);
        }
        let fired = Fired::Metric {
            metric: Metric::Success,
            cmp: Cmp::Ge,
            threshold: 0.9,
            window: 2,
            mean: 1.0,
        };
        let line = record(Event::Transition {
            stage: 2,
            task: "push".into(),
            stage_episode: 2,
            episode: 5,
            env_steps: 25,
            reason: fired.describe(),
            condition: fired,
        })
        .to_line()
        .unwrap();
        round_trip(std::str::from_utf8(&line).unwrap().trim_end());
    }

    #[test]
    fn a_stage_start_logs_the_plans_params_as_written() {
        let params: Params = serde_json::from_str(
            r#"{"name":"reduced_starts","learning_rate":1e-3,"tau":5e-3,"gamma":0.95,
                "ent_coef":{"mode":"auto","init":1},"target_entropy":{"mode":"auto"},
                "batch_size":128,"buffer_size":200000,"learning_starts":1000,"train_freq":1,
                "gradient_steps":1,"hidden":[128,128],"n_step":3,"script":"stack",
                "scripted_starts":0.5}"#,
        )
        .unwrap();
        let line = record(Event::StageStart {
            stage: 1,
            stages: 1,
            task: "stack_way_r".into(),
            episode: 0,
            env_steps: 0,
            transition: Transition::Episodes { episodes: 3 },
            max_episodes: 3,
            params: params.name.clone(),
            config: LoggedParams::Plan(params.clone()),
            transfer: None,
            weights_digest: "ab".into(),
        })
        .to_line()
        .unwrap();
        let line = String::from_utf8(line).unwrap();
        assert!(
            line.contains(r#""config":{"name":"reduced_starts","learning_rate":1e-3,"tau":5e-3,"#),
            "{line}"
        );
        assert!(
            line.contains(r#""script":"stack","scripted_starts":0.5}"#),
            "{line}"
        );
        let read: Record = serde_json::from_str(&line).unwrap();
        let Event::StageStart { config, .. } = read.event else {
            panic!("{line}");
        };
        let LoggedParams::Plan(back) = config else {
            panic!("read as the learner's configuration: {line}");
        };
        assert_eq!(back.learning_rate.value, 1e-3);
        assert_eq!(back.scripted_starts.map(|n| n.value), Some(0.5));
        assert_eq!(back.script, params.script);
    }

    #[test]
    fn unreadable_lines_are_located_and_torn_tails_left_out() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("events.jsonl");
        let good = String::from_utf8(
            record(Event::Error {
                message: "x".into(),
            })
            .to_line()
            .unwrap(),
        )
        .unwrap();
        std::fs::write(&p, format!("{good}{{\"event\":\"finis")).unwrap();
        let text = complete_text(&p).unwrap();
        assert_eq!(parse_events(&text, &p).unwrap().len(), 1);
        let bad =
            format!("{good}{{\"event\":\"juggled\",\"seed\":0,\"time\":1.0,\"elapsed_s\":0.0}}\n");
        let e = parse_events(&bad, &p).unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.to_string().contains("events.jsonl, line 2"), "{e}");
        assert!(e.message.contains("juggled"), "{e}");
    }

    #[test]
    fn finished_is_undone_by_a_later_resume() {
        let fin = record(Event::Finished {
            episodes: 1,
            env_steps: 5,
            wall_s: 2.5,
        });
        let res = record(Event::Resumed {
            checkpoint: Some("latest".into()),
            fell_back_to_previous: false,
            stage: 1,
            stage_episode: 0,
            episode: 0,
            env_steps: 0,
            partial_steps: None,
        });
        assert_eq!(finished(std::slice::from_ref(&fin)), Some(2.5));
        assert_eq!(finished(&[fin.clone(), res.clone()]), None);
        assert_eq!(finished(&[res, fin]), Some(2.5));
    }
}
