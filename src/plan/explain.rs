//! The plan for people: `kcacc explain` (one row per stage, then the why of every value)
//! and `kcacc similarity` (presence vectors and the similarity matrix, as a table or JSON).

use super::ir::{Origin, Params, Plan, Provenance, Stage, Transfer};
use super::write::value_to_json;
use crate::analysis::similarity::{Metric, TaskVectors};
use crate::text::aligned_table;
use crate::vocab::keys::{self, Param, PARAMS};
use std::fmt::Write as _;

fn fmt_transfer(t: &Transfer) -> String {
    let parts: Vec<&str> = [
        (t.weights, "weights"),
        (t.alpha, "alpha"),
        (t.optimizer, "optimizer"),
        (t.buffer, "buffer"),
    ]
    .into_iter()
    .filter_map(|(on, name)| on.then_some(name))
    .collect();
    if parts.is_empty() {
        "nothing (fresh start)".into()
    } else {
        parts.join(", ")
    }
}

fn fmt_where(line: u32, file: &Option<String>, root: &str) -> String {
    format!("{}:{line}", file.as_deref().unwrap_or(root))
}

/// Where one of a stage's values came from, in the words `explain` prints and the editor's
/// hover shows; `root` names the file of origins that name none.
pub fn origin_text(st: &Stage, p: &Provenance, root: &str) -> String {
    let what = match p.field.as_str() {
        "length" => format!("after {} episodes", st.max_episodes),
        "at_most" => format!("at most {} episodes", st.max_episodes),
        _ => format!("params {}", st.params.name),
    };
    match &p.origin {
        Origin::Explicit { line, file } => {
            format!("written on the stage ({})", fmt_where(*line, file, root))
        }
        Origin::Default {
            line: Some(line),
            file,
        } => {
            format!(
                "the curriculum's `default` ({})",
                fmt_where(*line, file, root)
            )
        }
        Origin::Default { line: None, .. } => {
            "the built-in default (the benchmark's SAC baseline)".into()
        }
        Origin::Derived {
            rules,
            arm,
            line,
            from,
            to,
            similarity,
            file,
            doc,
        } => {
            let mut text = format!(
                "sim({from}, {to}) = {similarity:.3} fires `{arm}` (rules {rules}, {}) → {what}",
                fmt_where(*line, file, root)
            );
            // The arm's `///` comment: for fitted rules, the evidence behind the arm.
            for l in doc.iter().flat_map(|d| d.lines()) {
                text.push_str("\n          /// ");
                text.push_str(l);
            }
            text
        }
    }
}

/// A stage's parameters, every value the plan writes in the key table's order:
/// `learning_rate 1e-4, tau 1e-3, ..., hidden [256, 256]`, then the levers a set turns on.
fn params_line(p: &Params) -> String {
    let parts: Vec<String> = PARAMS
        .iter()
        .filter_map(|spec| {
            let value = keys::value_text(p, spec.which)?;
            // The two counts keep the short names `explain` has always printed.
            let label = match spec.which {
                Param::BatchSize => "batch",
                Param::BufferSize => "buffer",
                _ => spec.key,
            };
            Some(format!("{label} {value}"))
        })
        .collect();
    parts.join(", ")
}

/// The plan for people: one row per stage, then the why of every value.
pub fn explain(plan: &Plan) -> String {
    let root = plan.source.file.as_str();
    let mut s = String::new();
    let task = |name: &str| plan.tasks.iter().find(|t| t.name == name);
    let _ = writeln!(
        s,
        "curriculum {} ({root}), similarity: {}",
        plan.curriculum, plan.similarity.metric
    );
    if let Some(doc) = &plan.doc {
        for l in doc.lines() {
            let _ = writeln!(s, "  /// {l}");
        }
    }
    let seeds: Vec<String> = plan.seeds.iter().map(u64::to_string).collect();
    let eval = if plan.evaluation.every_episodes == 0 {
        "never".to_string()
    } else {
        format!(
            "every {} episodes for {} episodes",
            plan.evaluation.every_episodes, plan.evaluation.episodes
        )
    };
    let _ = writeln!(
        s,
        "scene: {} Hz physics, control every {} steps (dt {} s); seeds: {}; evaluation: {eval}\n",
        plan.scene.physics_hz,
        plan.scene.skip_frame,
        plan.scene.control_dt,
        seeds.join(" ")
    );

    // The table.
    let rows: Vec<Vec<String>> = plan
        .stages
        .iter()
        .enumerate()
        .map(|(i, st)| {
            let next_sim = plan.stages.get(i + 1).map_or("—".to_string(), |n| {
                sim_of(plan, &st.task, &n.task).map_or("?".into(), |x| format!("{x:.3}"))
            });
            vec![
                (i + 1).to_string(),
                st.task.clone(),
                st.transition.describe(),
                format!("{}", st.max_steps),
                st.params.name.clone(),
                next_sim,
            ]
        })
        .collect();
    let header = ["#", "task", "length", "max steps", "params", "sim → next"];
    s.push_str(&aligned_table(&header, &rows, &[0, 3]));

    // The why, stage by stage.
    let _ = writeln!(s);
    for (i, st) in plan.stages.iter().enumerate() {
        let steps = task(&st.task).map_or(0, |t| t.episode_steps);
        let _ = writeln!(
            s,
            "stage {} · {} ({} control steps per episode)",
            i + 1,
            st.task,
            steps
        );
        for p in &st.provenance {
            let _ = writeln!(s, "  {:<7} {}", p.field, origin_text(st, p, root));
            if !p.filled_from_default.is_empty() {
                let _ = writeln!(
                    s,
                    "          not in `{}`, from the built-in default: {}",
                    st.params.name,
                    p.filled_from_default.join(", ")
                );
            }
        }
        let _ = writeln!(s, "          {}", params_line(&st.params));
        if i > 0 {
            let _ = writeln!(s, "  transfer {}", fmt_transfer(&st.transfer));
        }
    }
    let pre: u64 = plan
        .stages
        .iter()
        .take(plan.stages.len().saturating_sub(1))
        .map(|st| u64::from(st.max_episodes))
        .sum();
    let all: u64 = plan
        .stages
        .iter()
        .map(|st| u64::from(st.max_episodes))
        .sum();
    let steps: u64 = plan.stages.iter().map(|st| st.max_steps).sum();
    let _ = writeln!(
        s,
        "\npre-training: {pre} episodes; in all at most {all} episodes ({steps} control steps) per seed, {} seed(s)",
        plan.seeds.len()
    );
    s
}

fn sim_of(plan: &Plan, a: &str, b: &str) -> Option<f64> {
    let i = plan.similarity.tasks.iter().position(|t| t == a)?;
    let j = plan.similarity.tasks.iter().position(|t| t == b)?;
    plan.similarity.matrix.get(i)?.get(j).copied()
}

/// A plan's presence vectors, rebuilt from its basis and rewards.
pub fn vectors_of_plan(plan: &Plan) -> TaskVectors {
    TaskVectors::new(
        plan.basis.clone(),
        plan.tasks
            .iter()
            .map(|t| (t.name.as_str(), t.reward.as_slice())),
    )
}

/// `{"basis": [...], "tasks": [...], "presence": {task: [...]}, "matrix": [[...]]}`.
pub fn similarity_json(tv: &TaskVectors, matrix: &[Vec<f64>]) -> String {
    let mut presence = serde_json::Map::new();
    for (t, p) in tv.tasks.iter().zip(&tv.presence) {
        presence.insert(t.clone(), serde_json::json!(p));
    }
    let v = serde_json::json!({
        "basis": tv.basis,
        "tasks": tv.tasks,
        "presence": presence,
        "matrix": matrix,
    });
    value_to_json(&v)
}

pub fn similarity_table(tv: &TaskVectors, matrix: &[Vec<f64>], metric: Metric) -> String {
    let mut s = String::new();
    let name_w = tv
        .tasks
        .iter()
        .map(|t| t.chars().count())
        .max()
        .unwrap_or(4)
        .max(4);
    let _ = writeln!(s, "presence over the basis ({} components)", tv.basis.len());
    let mut head = format!("{:<name_w$}", "task");
    for b in &tv.basis {
        let _ = write!(head, "  {b}");
    }
    let _ = writeln!(s, "{}", head.trim_end());
    for (t, p) in tv.tasks.iter().zip(&tv.presence) {
        let mut row = format!("{t:<name_w$}");
        for (b, x) in tv.basis.iter().zip(p) {
            let w = b.chars().count();
            let _ = write!(row, "  {x:>w$}");
        }
        let _ = writeln!(s, "{row}");
    }
    let _ = writeln!(s, "\n{metric} similarity");
    let col_w = tv
        .tasks
        .iter()
        .map(|t| t.chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut head = " ".repeat(name_w);
    for t in &tv.tasks {
        let _ = write!(head, "  {t:>col_w$}");
    }
    let _ = writeln!(s, "{head}");
    for (t, row) in tv.tasks.iter().zip(matrix) {
        let mut line = format!("{t:<name_w$}");
        for x in row {
            let _ = write!(line, "  {:>col_w$}", format!("{x:.3}"));
        }
        let _ = writeln!(s, "{line}");
    }
    s
}
