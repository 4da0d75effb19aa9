//! Reading a plan back: JSON syntax, the schema version, the schema itself, and the
//! consistency a compiled plan always has (so a hand-edited one cannot send the runner a
//! stage for a task that does not exist). Every error names the JSON path and, where it can,
//! the line and column.

use super::ir::*;
use super::json_pos::{self, JsonPath};
use crate::analysis::similarity::{self, Metric, TaskVectors};
use crate::reward::{Builtin, Expr, RewardItem};
use serde::Deserialize;
use std::collections::HashSet;
use std::fmt;
use std::path::{Path, PathBuf};

/// The kind of problem, for callers that branch on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanLoadErrorKind {
    /// The file could not be read.
    Io,
    /// Not JSON, or cut short.
    Syntax,
    /// Not a kcac plan, or a schema version this build does not read.
    Version,
    /// A field is missing, unknown or of the wrong type.
    Schema,
    /// The fields do not agree with each other.
    Inconsistent,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlanLoadError {
    pub file: PathBuf,
    pub kind: PlanLoadErrorKind,
    /// Where in the plan (`stages[1].task`), when known.
    pub json_path: Option<String>,
    /// 1-based line and column in the file, when known.
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub message: String,
}

impl fmt::Display for PlanLoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, ":{l}:{c}")?;
        }
        write!(f, ": ")?;
        if let Some(p) = &self.json_path {
            write!(f, "{p}: ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for PlanLoadError {}

/// Read and validate a plan file.
pub fn load_plan(path: &Path) -> Result<Plan, PlanLoadError> {
    let text = std::fs::read_to_string(path).map_err(|e| PlanLoadError {
        file: path.to_path_buf(),
        kind: PlanLoadErrorKind::Io,
        json_path: None,
        line: None,
        column: None,
        message: format!("cannot read the plan: {e}"),
    })?;
    parse_plan(&text, path)
}

/// Validate plan text (`file` is only used in messages).
pub fn parse_plan(text: &str, file: &Path) -> Result<Plan, PlanLoadError> {
    let err = |kind, json_path: Option<JsonPath>, offset: Option<usize>, message: String| {
        let (line, column) = match offset {
            Some(o) => {
                let (l, c) = json_pos::line_col(text, o);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        PlanLoadError {
            file: file.to_path_buf(),
            kind,
            json_path: json_path.map(|p| p.to_string()),
            line,
            column,
            message,
        }
    };

    // 1. Syntax and version, before the schema: a newer plan should say "upgrade", not
    //    "unknown field".
    #[derive(Deserialize)]
    struct Probe {
        kcac_plan: Option<serde_json::Value>,
    }
    if !text.trim_start().starts_with('{') {
        return Err(match serde_json::from_str::<serde_json::Value>(text) {
            Ok(v) => {
                let what = match v {
                    serde_json::Value::Array(_) => "an array",
                    serde_json::Value::String(_) => "a string",
                    serde_json::Value::Number(_) => "a number",
                    serde_json::Value::Bool(_) => "a boolean",
                    serde_json::Value::Null => "null",
                    serde_json::Value::Object(_) => "an object",
                };
                err(
                    PlanLoadErrorKind::Version,
                    None,
                    Some(0),
                    format!("not a kcac plan: expected a JSON object, found {what}"),
                )
            }
            Err(e) => {
                let offset = json_pos::offset_of(text, e.line(), e.column());
                let message = if e.classify() == serde_json::error::Category::Eof {
                    "the plan is empty or ends early (truncated?)".to_string()
                } else {
                    format!("not valid JSON: {}", strip_position(&e))
                };
                err(PlanLoadErrorKind::Syntax, None, Some(offset), message)
            }
        });
    }
    let probe: Probe = match serde_json::from_str(text) {
        Ok(p) => p,
        Err(e) => {
            let offset = json_pos::offset_of(text, e.line(), e.column());
            let message = match e.classify() {
                serde_json::error::Category::Eof => {
                    "the plan ends early (truncated?): expected more JSON".to_string()
                }
                serde_json::error::Category::Syntax => {
                    format!("not valid JSON: {}", strip_position(&e))
                }
                _ => {
                    "not a kcac plan: expected a JSON object with a `kcac_plan` version".to_string()
                }
            };
            return Err(err(PlanLoadErrorKind::Syntax, None, Some(offset), message));
        }
    };
    let version_path = JsonPath::root().key("kcac_plan");
    let version_at = json_pos::locate(text, &version_path);
    match probe.kcac_plan {
        None => {
            return Err(err(
                PlanLoadErrorKind::Version,
                None,
                Some(0),
                "not a kcac plan: no `kcac_plan` version field".to_string(),
            ))
        }
        Some(v) => match v.as_u64() {
            Some(n) if n == u64::from(PLAN_VERSION) => {}
            Some(n) if n > u64::from(PLAN_VERSION) => {
                return Err(err(
                    PlanLoadErrorKind::Version,
                    Some(version_path),
                    version_at,
                    format!("plan schema {n} is newer than this kcacc understands ({PLAN_VERSION}); upgrade kcacc"),
                ))
            }
            _ => {
                return Err(err(
                    PlanLoadErrorKind::Version,
                    Some(version_path),
                    version_at,
                    format!("`kcac_plan` must be the schema version {PLAN_VERSION}, found {v}"),
                ))
            }
        },
    }

    // 2. The schema.
    let plan: Plan = serde_json::from_str(text).map_err(|e| {
        let offset = json_pos::offset_of(text, e.line(), e.column());
        let path = json_pos::path_at(text, offset);
        err(
            PlanLoadErrorKind::Schema,
            Some(path),
            Some(offset),
            strip_position(&e),
        )
    })?;

    // 3. Consistency.
    let issues = validate(&plan);
    if let Some(issue) = issues.first() {
        let at = json_pos::locate(text, &issue.path);
        let mut message = issue.message.clone();
        if issues.len() > 1 {
            let more = issues.len() - 1;
            message.push_str(&format!(
                " (and {more} more problem{})",
                if more == 1 { "" } else { "s" }
            ));
        }
        return Err(err(
            PlanLoadErrorKind::Inconsistent,
            Some(issue.path.clone()),
            at,
            message,
        ));
    }
    Ok(plan)
}

/// A plan the runner can take as it is: consistent ([`validate`] finds nothing), with at
/// least one stage and at least one seed, each seed once. Made once, where the plan is
/// loaded or compiled; the executor relies on it and checks nothing again.
#[derive(Debug, Clone, PartialEq)]
pub struct RunnablePlan {
    plan: Plan,
}

/// Why a plan cannot be run: its problems, the first one the headline.
#[derive(Debug, Clone, PartialEq)]
pub struct NotRunnable {
    pub issues: Vec<Issue>,
}

impl fmt::Display for NotRunnable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Some(first) = self.issues.first() else {
            return f.write_str("it is not runnable");
        };
        f.write_str(&first.message)?;
        let more = self.issues.len() - 1;
        if more > 0 {
            write!(
                f,
                " (and {more} more problem{})",
                if more == 1 { "" } else { "s" }
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for NotRunnable {}

impl RunnablePlan {
    /// Check `plan` ([`validate`], then what running needs beyond consistency).
    pub fn new(plan: Plan) -> Result<RunnablePlan, NotRunnable> {
        // What running needs, in the runner's own words, before consistency.
        let first = if plan.stages.is_empty() {
            Some(Issue {
                path: JsonPath::root().key("stages"),
                message: "it has no stages".into(),
            })
        } else {
            seeds_issue(&plan.seeds)
        };
        let issues = match first {
            Some(issue) => vec![issue],
            None => validate(&plan),
        };
        if issues.is_empty() {
            Ok(RunnablePlan { plan })
        } else {
            Err(NotRunnable { issues })
        }
    }

    /// The same plan with other seeds (`kcacc run --seeds N`, `--seed S`); only the seeds
    /// are checked, the rest was.
    pub fn with_seeds(self, seeds: Vec<u64>) -> Result<RunnablePlan, NotRunnable> {
        if let Some(issue) = seeds_issue(&seeds) {
            return Err(NotRunnable {
                issues: vec![issue],
            });
        }
        let mut plan = self.plan;
        plan.seeds = seeds;
        Ok(RunnablePlan { plan })
    }

    /// The task of every stage, in stage order.
    pub fn stage_tasks(&self) -> Vec<&Task> {
        let plan = &self.plan;
        plan.stages
            .iter()
            .map(|s| {
                plan.tasks
                    .iter()
                    .find(|t| t.name == s.task)
                    .expect("a runnable plan defines the task of every stage")
            })
            .collect()
    }

    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    pub fn into_plan(self) -> Plan {
        self.plan
    }
}

impl std::ops::Deref for RunnablePlan {
    type Target = Plan;

    fn deref(&self) -> &Plan {
        &self.plan
    }
}

/// The seeds' problem, if any: none, or one listed twice.
fn seeds_issue(seeds: &[u64]) -> Option<Issue> {
    let path = JsonPath::root().key("seeds");
    if seeds.is_empty() {
        return Some(Issue {
            path,
            message: "it has no seeds".into(),
        });
    }
    let mut seen = HashSet::new();
    seeds
        .iter()
        .enumerate()
        .find(|(_, s)| !seen.insert(**s))
        .map(|(i, s)| Issue {
            path: path.index(i),
            message: format!("seed {s} is listed twice"),
        })
}

/// serde_json appends " at line L column C"; the error carries those separately.
fn strip_position(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// One inconsistency in a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Issue {
    pub path: JsonPath,
    pub message: String,
}

/// Every way the plan disagrees with itself, in document order.
pub fn validate(plan: &Plan) -> Vec<Issue> {
    let mut v = Validator { issues: Vec::new() };
    v.plan(plan);
    v.issues
}

struct Validator {
    issues: Vec<Issue>,
}

fn arity(b: Builtin) -> usize {
    b.arity()
}

impl Validator {
    fn bad(&mut self, path: JsonPath, message: impl Into<String>) {
        self.issues.push(Issue {
            path,
            message: message.into(),
        });
    }

    /// Every check of a plan, one part of the schema after another.
    fn plan(&mut self, plan: &Plan) {
        self.scene(&plan.scene);
        self.components(plan);
        self.tasks(plan);
        self.similarity(plan);
        self.stages(plan);
        self.seeds_and_evaluation(plan);
    }

    /// The scene's rates and its action mode's settings.
    fn scene(&mut self, scene: &crate::plan::ir::Scene) {
        let root = JsonPath::root();
        if scene.physics_hz == 0 || scene.skip_frame == 0 {
            self.bad(
                root.key("scene"),
                "physics_hz and skip_frame must be positive",
            );
        } else {
            let dt = f64::from(scene.skip_frame) / f64::from(scene.physics_hz);
            if (scene.control_dt - dt).abs() > 1e-12 {
                self.bad(
                    root.key("scene").key("control_dt"),
                    format!(
                        "control_dt {} is not skip_frame / physics_hz = {dt}",
                        scene.control_dt
                    ),
                );
            }
        }

        match (&scene.action_rate, scene.action.is_delta()) {
            (Some(r), true) if !(r.value > 0.0 && r.value.is_finite()) => self.bad(
                root.key("scene").key("action_rate"),
                format!("action_rate {} is not a positive number", r.text),
            ),
            (Some(_), false) => self.bad(
                root.key("scene").key("action_rate"),
                format!(
                    "action_rate has no meaning with action {}",
                    scene.action.as_str()
                ),
            ),
            _ => {}
        }
    }

    /// The basis (each component once) and the components, in the basis's order.
    fn components(&mut self, plan: &Plan) {
        let root = JsonPath::root();
        let mut seen = HashSet::new();
        for (i, name) in plan.basis.iter().enumerate() {
            if !seen.insert(name.as_str()) {
                self.bad(
                    root.key("basis").index(i),
                    format!("component `{name}` is listed twice in the basis"),
                );
            }
        }
        if plan.components.len() != plan.basis.len() {
            self.bad(
                root.key("components"),
                format!(
                    "{} components for a basis of {}",
                    plan.components.len(),
                    plan.basis.len()
                ),
            );
        }
        for (i, (c, b)) in plan.components.iter().zip(&plan.basis).enumerate() {
            let p = root.key("components").index(i);
            if &c.name != b {
                self.bad(
                    p.key("name"),
                    format!(
                        "component `{}` where the basis has `{b}` (same order expected)",
                        c.name
                    ),
                );
            }
            self.expr(&c.expr, p.key("expr"));
        }
    }

    /// Each task: unique, its reward over the basis, the presence vector that reward gives,
    /// placements, success, scale and episode length.
    fn tasks(&mut self, plan: &Plan) {
        let root = JsonPath::root();
        let basis: HashSet<&str> = plan.basis.iter().map(String::as_str).collect();
        let mut task_names = HashSet::new();
        for (i, t) in plan.tasks.iter().enumerate() {
            let p = root.key("tasks").index(i);
            if !task_names.insert(t.name.as_str()) {
                self.bad(p.key("name"), format!("task `{}` is defined twice", t.name));
            }
            // The reward first: an unknown component also upsets the presence vector.
            self.reward(&t.reward, p.key("reward"), &basis);
            if t.presence.len() != plan.basis.len() {
                self.bad(
                    p.key("presence"),
                    format!(
                        "presence has {} entries; the basis has {}",
                        t.presence.len(),
                        plan.basis.len()
                    ),
                );
            } else {
                let want = similarity::presence(&t.reward, &plan.basis);
                for (j, (&got, &w)) in t.presence.iter().zip(&want).enumerate() {
                    if got > 1 {
                        self.bad(
                            p.key("presence").index(j),
                            format!("presence entries are 0 or 1, found {got}"),
                        );
                    } else if got != w {
                        self.bad(
                            p.key("presence").index(j),
                            format!(
                                "presence of `{}` is {got} but the reward gives it {} weight",
                                plan.basis[j],
                                if w == 1 { "a non-zero" } else { "no" }
                            ),
                        );
                    }
                }
            }
            for (j, pl) in t.placements.iter().enumerate() {
                let pp = p.key("placements").index(j);
                if !(pl.entity.is_block() || pl.entity.is_goal()) {
                    self.bad(
                        pp.key("entity"),
                        format!(
                            "only blocks and goals can be placed, not `{}`",
                            pl.entity.name()
                        ),
                    );
                }
                if let Some(j) = &pl.jitter_xy {
                    if j.value < 0.0 {
                        self.bad(pp.key("jitter_xy"), "jitter must not be negative");
                    }
                }
                if let Some(y) = &pl.yaw_deg {
                    if !(0.0..=crate::vocab::MAX_YAW_DEG).contains(&y.value) {
                        self.bad(pp.key("yaw_deg"), "yaw_deg must be from 0 to 180 degrees");
                    }
                }
                self.expr(&pl.position, pp.key("position"));
            }
            self.expr(&t.success.expr, p.key("success").key("expr"));
            if !(t.reward_scale.is_finite()) {
                self.bad(
                    p.key("reward_scale"),
                    "reward_scale must be a finite number",
                );
            }
            if t.episode_steps == 0 {
                self.bad(
                    p.key("episode_steps"),
                    "an episode needs at least one control step",
                );
            }
        }
    }

    /// The similarity metric and matrix: the one the tasks' rewards give.
    fn similarity(&mut self, plan: &Plan) {
        let root = JsonPath::root();
        let sp = root.key("similarity");
        let metric = Metric::from_name(&plan.similarity.metric);
        if metric.is_none() {
            let names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
            self.bad(
                sp.key("metric"),
                format!(
                    "unknown metric `{}` (known: {})",
                    plan.similarity.metric,
                    names.join(", ")
                ),
            );
        }
        let names: Vec<&str> = plan.tasks.iter().map(|t| t.name.as_str()).collect();
        if plan
            .similarity
            .tasks
            .iter()
            .map(String::as_str)
            .ne(names.iter().copied())
        {
            self.bad(
                sp.key("tasks"),
                "similarity.tasks must list the plan's tasks in order",
            );
        }
        let n = plan.similarity.tasks.len();
        let square = plan.similarity.matrix.len() == n
            && plan.similarity.matrix.iter().all(|r| r.len() == n);
        if !square {
            let (bad_row, len) = plan
                .similarity
                .matrix
                .iter()
                .enumerate()
                .find(|(_, r)| r.len() != n)
                .map(|(i, r)| (Some(i), r.len()))
                .unwrap_or((None, 0));
            match bad_row {
                Some(i) if plan.similarity.matrix.len() == n => self.bad(
                    sp.key("matrix").index(i),
                    format!("the similarity matrix is not square: row {i} has {len} entries for {n} tasks"),
                ),
                _ => self.bad(
                    sp.key("matrix"),
                    format!(
                        "the similarity matrix is not square: {} rows for {n} tasks",
                        plan.similarity.matrix.len()
                    ),
                ),
            }
        } else if let (Some(metric), true) =
            (metric, plan.similarity.tasks.len() == plan.tasks.len())
        {
            let tv = TaskVectors::from_vectors(
                plan.basis.clone(),
                names.iter().map(|s| s.to_string()).collect(),
                plan.tasks
                    .iter()
                    .map(|t| similarity::presence(&t.reward, &plan.basis))
                    .collect(),
                plan.tasks
                    .iter()
                    .map(|t| similarity::weight_vector(&t.reward, &plan.basis))
                    .collect(),
            );
            'rows: for i in 0..n {
                for j in 0..n {
                    let got = plan.similarity.matrix[i][j];
                    let want = tv.sim(metric, i, j);
                    if !(got - want).abs().le(&1e-9) {
                        self.bad(
                            sp.key("matrix").index(i).index(j),
                            format!(
                                "similarity of `{}` and `{}` is {got} but their rewards give {want} ({})",
                                names[i], names[j], metric
                            ),
                        );
                        break 'rows;
                    }
                }
            }
        }
    }

    /// Each stage: a defined task, lengths that agree, params, provenance.
    fn stages(&mut self, plan: &Plan) {
        let root = JsonPath::root();
        let task_names: HashSet<&str> = plan.tasks.iter().map(|t| t.name.as_str()).collect();
        for (i, st) in plan.stages.iter().enumerate() {
            let p = root.key("stages").index(i);
            let task = plan.tasks.iter().find(|t| t.name == st.task);
            if task.is_none() {
                self.bad(
                    p.key("task"),
                    format!(
                        "stage {i} names task `{}`, which the plan does not define",
                        st.task
                    ),
                );
            }
            match &st.transition {
                Transition::Episodes { episodes } => {
                    if *episodes != st.max_episodes {
                        self.bad(
                            p.key("max_episodes"),
                            format!(
                                "max_episodes {} differs from the transition's {episodes} episodes",
                                st.max_episodes
                            ),
                        );
                    }
                }
                Transition::Metric {
                    window, at_most, ..
                } => {
                    if *at_most != st.max_episodes {
                        self.bad(
                            p.key("max_episodes"),
                            format!(
                                "max_episodes {} differs from the transition's at_most {at_most}",
                                st.max_episodes
                            ),
                        );
                    }
                    if *window == 0 || window > at_most {
                        self.bad(
                            p.key("transition").key("window"),
                            format!("window {window} must be between 1 and at_most ({at_most})"),
                        );
                    }
                }
            }
            if st.max_episodes == 0 {
                self.bad(p.key("max_episodes"), "a stage needs at least one episode");
            }
            if let Some(t) = task {
                let want = u64::from(st.max_episodes) * u64::from(t.episode_steps);
                if st.max_steps != want {
                    self.bad(
                        p.key("max_steps"),
                        format!(
                            "max_steps {} is not max_episodes × episode_steps = {} × {} = {want}",
                            st.max_steps, st.max_episodes, t.episode_steps
                        ),
                    );
                }
            }
            self.params(&st.params, p.key("params"));
            for (j, pr) in st.provenance.iter().enumerate() {
                let pp = p.key("provenance").index(j);
                if !matches!(pr.field.as_str(), "length" | "params" | "at_most") {
                    self.bad(
                        pp.key("field"),
                        format!("unknown provenance field `{}`", pr.field),
                    );
                }
                if let Origin::Derived {
                    from,
                    to,
                    similarity,
                    ..
                } = &pr.origin
                {
                    for (key, name) in [("from", from), ("to", to)] {
                        if !task_names.contains(name.as_str()) {
                            self.bad(pp.key("origin").key(key), format!("provenance names task `{name}`, which the plan does not define"));
                        }
                    }
                    if !(0.0..=1.0).contains(similarity) {
                        self.bad(
                            pp.key("origin").key("similarity"),
                            format!("similarity {similarity} is outside 0..=1"),
                        );
                    }
                }
            }
        }
    }

    /// Seeds once each, at least one for a plan with stages; evaluation episodes.
    fn seeds_and_evaluation(&mut self, plan: &Plan) {
        let root = JsonPath::root();
        let mut seeds = HashSet::new();
        for (i, s) in plan.seeds.iter().enumerate() {
            if !seeds.insert(*s) {
                self.bad(
                    root.key("seeds").index(i),
                    format!("seed {s} is listed twice"),
                );
            }
        }
        if !plan.stages.is_empty() && plan.seeds.is_empty() {
            self.bad(
                root.key("seeds"),
                "a plan with stages needs at least one seed",
            );
        }
        if plan.evaluation.every_episodes > 0 && plan.evaluation.episodes == 0 {
            self.bad(
                root.key("evaluation").key("episodes"),
                "evaluating every N episodes needs at least one episode per evaluation",
            );
        }
    }

    fn reward(&mut self, items: &[RewardItem], p: JsonPath, basis: &HashSet<&str>) {
        for (i, item) in items.iter().enumerate() {
            let ip = p.index(i);
            match item {
                RewardItem::Term { component, .. } => {
                    if !basis.contains(component.as_str()) {
                        self.bad(ip.key("component"), format!("the reward names component `{component}`, which is not in the basis"));
                    }
                }
                RewardItem::Gate {
                    when,
                    then,
                    otherwise,
                } => {
                    self.expr(when, ip.key("when"));
                    self.reward(then, ip.key("then"), basis);
                    self.reward(otherwise, ip.key("otherwise"), basis);
                }
            }
        }
    }

    fn expr(&mut self, e: &Expr, p: JsonPath) {
        match e {
            Expr::Num { .. } | Expr::Entity { .. } => {}
            Expr::Vec3 { items } => {
                if items.len() != 3 {
                    self.bad(
                        p.key("items"),
                        format!("a vector has 3 items, found {}", items.len()),
                    );
                }
                for (i, x) in items.iter().enumerate() {
                    self.expr(x, p.key("items").index(i));
                }
            }
            Expr::Field { of, .. } => self.expr(of, p.key("of")),
            Expr::Unary { arg, .. } => self.expr(arg, p.key("arg")),
            Expr::Binary { lhs, rhs, .. } => {
                self.expr(lhs, p.key("lhs"));
                self.expr(rhs, p.key("rhs"));
            }
            Expr::Call { call, args } => {
                if args.len() != arity(*call) {
                    self.bad(
                        p.key("args"),
                        format!(
                            "`{}` takes {} argument(s), found {}",
                            builtin_name(*call),
                            arity(*call),
                            args.len()
                        ),
                    );
                }
                for (i, a) in args.iter().enumerate() {
                    self.expr(a, p.key("args").index(i));
                }
            }
        }
    }

    fn params(&mut self, prm: &Params, p: JsonPath) {
        // Each value against its key's row of the table, in the checker's words.
        for (param, message) in crate::vocab::keys::refusals(prm) {
            self.bad(p.key(param.key()), message);
        }
        if prm.buffer_size < u64::from(prm.batch_size) {
            self.bad(
                p.key("buffer_size"),
                format!(
                    "buffer_size {} is smaller than batch_size {}",
                    prm.buffer_size, prm.batch_size
                ),
            );
        }
        let starts = prm.scripted_starts.as_ref().is_some_and(|s| s.value > 0.0);
        if (prm.demos > 0 || starts) && prm.script.is_none() {
            self.bad(
                p.key("script"),
                "demos and scripted_starts need the script they come from",
            );
        }
        if prm.demos > 0 && prm.demo_ratio.is_none() {
            self.bad(p.key("demo_ratio"), "demos need a demo_ratio");
        }
    }
}

fn builtin_name(b: Builtin) -> String {
    serde_json::to_value(b)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{b:?}"))
}
