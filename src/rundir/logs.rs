//! The per-seed CSV logs, `episodes.csv` and `evals.csv`: one serde row type each,
//! [`EpisodeRow`] and [`EvalRow`], written with `csv` by field and read back by header name,
//! so the writer (the executor) and the readers (`report`) cannot disagree on a column.
//!
//! Columns are documented in `docs/running.md`; the header is the row type's field names
//! (`episodes.csv` puts the plan's `r_<component>` columns where [`EpisodeRow::components`]
//! is). Every record is formed in memory and appended with one write (see [`AppendLog`]).
//!
//! [`AppendLog`]: super::files::AppendLog

use super::error::DirError;
use super::events::{complete_text, LogError};
use serde::de::{self, DeserializeOwned, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::path::{Path, PathBuf};

/// The timing columns of `episodes.csv` (left out when comparing two runs for equality).
pub const EPISODE_TIMING_COLUMNS: [&str; 5] = ["env_s", "act_s", "learn_s", "wall_s", "elapsed_s"];

/// The per-component column of `name` (its episode sum of weighted, scaled reward).
pub fn component_column(name: &str) -> String {
    format!("r_{name}")
}

/// How a training episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ended {
    TimeLimit,
    Terminal,
    EnvError,
}

/// One training episode's row of `episodes.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    pub seed: u64,
    /// 1-based.
    pub stage: usize,
    pub task: String,
    pub stage_episode: u32,
    /// Over all stages.
    pub episode: u64,
    /// Environment steps of the seed (all stages) after this episode.
    pub env_steps: u64,
    /// Environment steps of this episode.
    pub steps: u32,
    #[serde(rename = "return", with = "num")]
    pub episode_return: f64,
    #[serde(with = "num")]
    pub success: f64,
    pub ended: Ended,
    /// Episode sums, in basis order: the `r_<component>` columns, which take this field's
    /// place in the header (read back by [`read_episodes`] from those columns).
    #[serde(default, serialize_with = "num_seq")]
    pub components: Vec<f64>,
    pub updates: u64,
    /// After the episode's last update; NaN (an empty field) before the first.
    #[serde(with = "num")]
    pub critic_loss: f64,
    #[serde(with = "num")]
    pub actor_loss: f64,
    #[serde(with = "num")]
    pub alpha: f64,
    #[serde(with = "secs")]
    pub env_s: f64,
    #[serde(with = "secs")]
    pub act_s: f64,
    #[serde(with = "secs")]
    pub learn_s: f64,
    /// Seconds of this episode.
    #[serde(with = "secs")]
    pub wall_s: f64,
    /// Seconds since the seed started, over all sessions.
    #[serde(with = "secs")]
    pub elapsed_s: f64,
    /// Runs whose plan has scripted starts only: the control step at which the learner took
    /// over (0: the episode began at the reset state; k: the script took the first k
    /// steps, which count in `env_steps` but not in `steps`). The column exists only in
    /// such runs, so the logs of every other run keep their layout.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_step: Option<u32>,
}

/// One evaluation episode's row of `evals.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalRow {
    pub seed: u64,
    pub stage: usize,
    pub task: String,
    /// The training episode (of the stage, and over all stages) after which it ran.
    pub stage_episode: u32,
    pub episode: u64,
    /// Training environment steps of the seed (all stages) when the evaluation ran.
    pub env_steps: u64,
    /// Which evaluation round (1-based).
    pub eval: u32,
    pub eval_episode: u32,
    pub steps: u32,
    #[serde(rename = "return", with = "num")]
    pub episode_return: f64,
    #[serde(with = "num")]
    pub success: f64,
    #[serde(with = "secs")]
    pub wall_s: f64,
}

/// The placeholder field of [`EpisodeRow`] that the `r_<component>` columns replace.
const COMPONENTS_FIELD: &str = "components";

/// Numbers: shortest round-trip text (`-3`, `0.30000000000000004`); empty for "not
/// available" (NaN), and read back so.
mod num {
    use super::*;

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_nan() {
            s.serialize_str("")
        } else {
            s.collect_str(x)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        d.deserialize_str(NumVisitor)
    }
}

/// Seconds with millisecond resolution (timings need no more, and stay short).
mod secs {
    use super::*;

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{x:.3}"))
    }

    pub use super::num::deserialize;
}

fn num_seq<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(xs.len()))?;
    for x in xs {
        seq.serialize_element(&NumField(*x))?;
    }
    seq.end()
}

struct NumField(f64);

impl Serialize for NumField {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        num::serialize(&self.0, s)
    }
}

struct NumVisitor;

impl Visitor<'_> for NumVisitor {
    type Value = f64;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number or an empty field")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
        parse_num(v).map_err(E::custom)
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
}

fn parse_num(field: &str) -> Result<f64, String> {
    if field.is_empty() {
        Ok(f64::NAN)
    } else {
        field
            .parse()
            .map_err(|_| format!("`{field}` is not a number"))
    }
}

/// The field names a derived `Deserialize` asks for, in declaration order (renames applied).
fn field_names<T: DeserializeOwned>() -> &'static [&'static str] {
    struct Names(&'static [&'static str]);
    impl<'de> Deserializer<'de> for &mut Names {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            self.0 = fields;
            Err(de::Error::custom("only the names were wanted"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut names = Names(&[]);
    let _ = T::deserialize(&mut names);
    names.0
}

fn csv_line<I, F>(fields: I) -> Result<Vec<u8>, DirError>
where
    I: IntoIterator<Item = F>,
    F: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(fields)
        .map_err(|e| DirError::Format(format!("csv: {e}")))?;
    w.into_inner()
        .map_err(|e| DirError::Format(format!("csv: {}", e.error())))
}

fn serialize_line<T: Serialize>(row: &T) -> Result<Vec<u8>, DirError> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.serialize(row)
        .map_err(|e| DirError::Format(format!("csv: {e}")))?;
    w.into_inner()
        .map_err(|e| DirError::Format(format!("csv: {}", e.error())))
}

/// The column of the learner's first step in runs with scripted starts.
pub const START_STEP_COLUMN: &str = "start_step";

/// The columns of `episodes.csv` for a plan of this basis (without scripted starts).
pub fn episode_columns(basis: &[String]) -> Vec<String> {
    episode_columns_for(basis, false)
}

/// The columns of `episodes.csv` for a plan of this basis; `scripted_starts`: whether any
/// stage of the plan has scripted starts (the `start_step` column).
pub fn episode_columns_for(basis: &[String], scripted_starts: bool) -> Vec<String> {
    let mut cols = Vec::new();
    for &name in field_names::<EpisodeRow>() {
        if name == START_STEP_COLUMN && !scripted_starts {
            continue;
        }
        if name == COMPONENTS_FIELD {
            cols.extend(basis.iter().map(|n| component_column(n)));
        } else {
            cols.push(name.to_string());
        }
    }
    cols
}

/// The columns of `evals.csv`.
pub fn eval_columns() -> Vec<String> {
    field_names::<EvalRow>()
        .iter()
        .map(|s| s.to_string())
        .collect()
}

pub fn episodes_header(basis: &[String]) -> Result<Vec<u8>, DirError> {
    csv_line(episode_columns(basis))
}

/// The header of `episodes.csv` for `plan`.
pub fn plan_episodes_header(plan: &crate::plan::Plan) -> Result<Vec<u8>, DirError> {
    csv_line(episode_columns_for(&plan.basis, has_scripted_starts(plan)))
}

/// Whether any stage of `plan` has scripted starts (its episode log has `start_step`).
pub fn has_scripted_starts(plan: &crate::plan::Plan) -> bool {
    plan.stages.iter().any(|s| {
        s.params
            .scripted_starts
            .as_ref()
            .is_some_and(|x| x.value > 0.0)
    })
}

pub fn evals_header() -> Result<Vec<u8>, DirError> {
    csv_line(eval_columns())
}

impl EpisodeRow {
    /// The row as one CSV line.
    pub fn record(&self) -> Result<Vec<u8>, DirError> {
        serialize_line(self)
    }
}

impl EvalRow {
    /// The row as one CSV line.
    pub fn record(&self) -> Result<Vec<u8>, DirError> {
        serialize_line(self)
    }
}

/// Why a log could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LogReadError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Bad(#[from] LogError),
}

/// `episodes.csv` read back: the basis its `r_<component>` columns name, and its rows.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeLog {
    pub basis: Vec<String>,
    pub rows: Vec<EpisodeRow>,
}

/// Read `episodes.csv` by header name (complete lines only: a run in progress, or one
/// torn by a crash, reads fine).
pub fn read_episodes(path: &Path) -> Result<EpisodeLog, LogReadError> {
    let mut basis_cols = Vec::new();
    let mut basis = Vec::new();
    let rows = read_csv(path, &[COMPONENTS_FIELD, START_STEP_COLUMN], |headers| {
        for (i, h) in headers.iter().enumerate() {
            if let Some(name) = h.strip_prefix("r_") {
                basis_cols.push(i);
                basis.push(name.to_string());
            }
        }
    })?;
    let rows = rows
        .into_iter()
        .map(
            |(line, rec, mut row): (u64, csv::StringRecord, EpisodeRow)| {
                row.components = basis_cols
                    .iter()
                    .zip(&basis)
                    .map(|(&i, name)| {
                        parse_num(rec.get(i).unwrap_or("")).map_err(|m| LogError {
                            path: path.to_path_buf(),
                            line,
                            message: format!("column `{}`: {m}", component_column(name)),
                        })
                    })
                    .collect::<Result<_, _>>()?;
                Ok(row)
            },
        )
        .collect::<Result<_, LogError>>()?;
    Ok(EpisodeLog { basis, rows })
}

/// Read `evals.csv` by header name (complete lines only).
pub fn read_evals(path: &Path) -> Result<Vec<EvalRow>, LogReadError> {
    Ok(read_csv(path, &[], |_| {})?
        .into_iter()
        .map(|(_, _, row)| row)
        .collect())
}

type Rows<T> = Vec<(u64, csv::StringRecord, T)>;

/// Rows of `T` by header name, each with its line and raw record. Every field of `T` but
/// `not_columns` must have a column.
fn read_csv<T: DeserializeOwned>(
    path: &Path,
    not_columns: &[&str],
    on_headers: impl FnOnce(&csv::StringRecord),
) -> Result<Rows<T>, LogReadError> {
    let text = complete_text(path).map_err(|source| LogReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |line: u64, message: String| LogError {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let headers = reader.headers().map_err(|e| bad(1, e.to_string()))?.clone();
    if let Some(missing) = field_names::<T>()
        .iter()
        .find(|f| !not_columns.contains(*f) && !headers.iter().any(|h| h == **f))
    {
        return Err(bad(1, format!("no column `{missing}`")).into());
    }
    on_headers(&headers);
    let mut rows = Vec::new();
    for (i, rec) in reader.records().enumerate() {
        let line = i as u64 + 2;
        let rec = rec.map_err(|e| bad(line, e.to_string()))?;
        let row: T = rec
            .deserialize(Some(&headers))
            .map_err(|e| bad(line, field_message(&e, &headers, &rec)))?;
        rows.push((line, rec, row));
    }
    Ok(rows)
}

/// A deserialisation error as "column `name`: what is wrong with its field".
fn field_message(e: &csv::Error, headers: &csv::StringRecord, rec: &csv::StringRecord) -> String {
    let csv::ErrorKind::Deserialize { err, .. } = e.kind() else {
        return e.to_string();
    };
    // csv leaves out the field of some errors (an unknown `ended` word): find the one
    // field holding the value the message quotes.
    let quoted = || {
        let m = err.kind().to_string();
        let v = m.split('`').nth(1)?.to_string();
        let mut hits = rec.iter().enumerate().filter(|(_, f)| *f == v);
        match (hits.next(), hits.next()) {
            (Some((i, _)), None) => Some(i),
            _ => None,
        }
    };
    let Some(i) = err.field().map(|f| f as usize).or_else(quoted) else {
        return err.kind().to_string();
    };
    let name = headers.get(i).unwrap_or("?");
    let field = rec.get(i).unwrap_or("");
    match err.kind() {
        csv::DeserializeErrorKind::ParseInt(_) | csv::DeserializeErrorKind::ParseFloat(_) => {
            format!("column `{name}`: `{field}` is not a number")
        }
        csv::DeserializeErrorKind::Message(m) => format!("column `{name}`: {m}"),
        other => format!("column `{name}`: `{field}`: {other}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(task: &str, components: Vec<f64>) -> EpisodeRow {
        EpisodeRow {
            seed: 1,
            stage: 2,
            task: task.into(),
            stage_episode: 3,
            episode: 10,
            env_steps: 400,
            steps: 40,
            episode_return: 1.5,
            success: 0.25,
            ended: Ended::TimeLimit,
            components,
            updates: 0,
            critic_loss: f64::NAN,
            actor_loss: f64::NAN,
            alpha: f64::NAN,
            env_s: 0.01234,
            act_s: 0.0,
            learn_s: 0.0,
            wall_s: 0.02,
            elapsed_s: 1.0,
            start_step: None,
        }
    }

    #[test]
    fn rows_quote_what_needs_it_and_keep_exact_numbers() {
        let row = episode("pick,lift", vec![0.1 + 0.2, -3.0]);
        let line = String::from_utf8(row.record().unwrap()).unwrap();
        assert_eq!(
            line,
            "1,2,\"pick,lift\",3,10,400,40,1.5,0.25,time_limit,0.30000000000000004,-3,0,,,,0.012,0.000,0.000,0.020,1.000\n"
        );
        let header =
            String::from_utf8(episodes_header(&["end".into(), "goal2".into()]).unwrap()).unwrap();
        assert_eq!(
            header,
            "seed,stage,task,stage_episode,episode,env_steps,steps,return,success,ended,\
             r_end,r_goal2,updates,critic_loss,actor_loss,alpha,env_s,act_s,learn_s,wall_s,elapsed_s\n"
        );
        for t in EPISODE_TIMING_COLUMNS {
            assert!(header.contains(&format!(",{t}")), "{t}");
        }
        assert_eq!(
            String::from_utf8(evals_header().unwrap()).unwrap(),
            "seed,stage,task,stage_episode,episode,env_steps,eval,eval_episode,steps,return,success,wall_s\n"
        );
    }

    #[test]
    fn rows_read_back_by_name_equal_what_was_written() {
        let dir = tempfile::tempdir().unwrap();
        let basis = vec!["end".to_string(), "goal2".to_string()];
        let p = dir.path().join("episodes.csv");
        let mut a = episode("pick,lift", vec![0.1 + 0.2, -3.0]);
        a.critic_loss = 0.5;
        a.env_s = 0.012;
        let mut b = episode("stack", vec![f64::NAN, 1e-300]);
        b.ended = Ended::EnvError;
        b.env_s = 0.012;
        let mut text = episodes_header(&basis).unwrap();
        text.extend(a.record().unwrap());
        text.extend(b.record().unwrap());
        text.extend(b"1,2,torn"); // a crash mid-write
        std::fs::write(&p, &text).unwrap();
        let log = read_episodes(&p).unwrap();
        assert_eq!(log.basis, basis);
        assert_eq!(log.rows.len(), 2);
        assert_eq!(format!("{:?}", log.rows[0]), format!("{a:?}"));
        assert_eq!(format!("{:?}", log.rows[1]), format!("{b:?}")); // NaN != NaN

        let e = dir.path().join("evals.csv");
        let row = EvalRow {
            seed: 0,
            stage: 1,
            task: "reach".into(),
            stage_episode: 2,
            episode: 2,
            env_steps: 10,
            eval: 1,
            eval_episode: 0,
            steps: 5,
            episode_return: -0.5,
            success: 1.0,
            wall_s: 0.125,
        };
        let mut text = evals_header().unwrap();
        text.extend(row.record().unwrap());
        std::fs::write(&e, text).unwrap();
        assert_eq!(read_evals(&e).unwrap(), vec![row]);
    }

    #[test]
    fn columns_are_found_by_name_in_any_order_and_bad_fields_are_located() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("evals.csv");
        std::fs::write(
            &p,
            "wall_s,success,return,steps,eval_episode,eval,env_steps,episode,stage_episode,task,stage,seed,extra\n\
             0.1,1,2,3,0,1,9,4,4,reach,1,7,x\n\
             0.1,1,2,3,0,1,9,4,four,reach,1,7,x\n",
        )
        .unwrap();
        let err = read_evals(&p).unwrap_err().to_string();
        assert!(err.contains("evals.csv, line 3"), "{err}");
        assert!(
            err.contains("column `stage_episode`: `four` is not a number"),
            "{err}"
        );
        std::fs::write(&p, "seed,stage\n1,2\n").unwrap();
        let err = read_evals(&p).unwrap_err().to_string();
        assert!(err.contains("line 1: no column `task`"), "{err}");
        let ep = dir.path().join("episodes.csv");
        let mut text = episodes_header(&["a".into()]).unwrap();
        text.extend(
            String::from_utf8(episode("t", vec![1.0]).record().unwrap())
                .unwrap()
                .replace("time_limit,1,", "time_limit,one,")
                .bytes(),
        );
        std::fs::write(&ep, &text).unwrap();
        let err = read_episodes(&ep).unwrap_err().to_string();
        assert!(
            err.contains("line 2: column `r_a`: `one` is not a number"),
            "{err}"
        );
        let text = String::from_utf8(text)
            .unwrap()
            .replace("time_limit", "bored");
        std::fs::write(&ep, text).unwrap();
        let err = read_episodes(&ep).unwrap_err().to_string();
        assert!(err.contains("column `ended`"), "{err}");
        assert!(err.contains("bored"), "{err}");
    }
}
