//! `kcacc plan`, `explain`, `similarity` and `generate`: the compiler's outputs.

use kcac::analysis::generate::{generate, Chain, GenerateError, GenerateRequest, Generated};
use kcac::analysis::similarity::{Metric, TaskVectors};
use kcac::analysis::{CurriculumSpec, LengthSpec, RuleSet, StageSpec};
use kcac::plan::{
    self, Compilation, CompileFailure, EntCoef, Loaded, Origin, Plan, PlanSourceError,
    TargetEntropy, Transfer, Transition,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit codes: 0 clean, 1 the input has errors (or no answer exists), 2 usage or I/O.
const FOUND_ERRORS: u8 = 1;
const USAGE: u8 = 2;

#[derive(clap::Args)]
pub struct PlanArgs {
    /// A .kcac file (or a plan .json to validate and rewrite).
    pub file: PathBuf,
    /// The curriculum to compile (needed when the file declares several).
    #[arg(long, short = 'c')]
    pub curriculum: Option<String>,
    /// Write the plan here instead of to standard output.
    #[arg(long, short = 'o')]
    pub output: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct ExplainArgs {
    /// A .kcac file or a plan .json.
    pub file: PathBuf,
    /// The curriculum to explain (needed when the file declares several).
    #[arg(long, short = 'c')]
    pub curriculum: Option<String>,
}

#[derive(clap::ValueEnum, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Table,
    Json,
}

#[derive(clap::ValueEnum, Clone, Copy, PartialEq, Eq)]
pub enum MetricArg {
    Cosine,
    WeightedCosine,
    Jaccard,
}

impl From<MetricArg> for Metric {
    fn from(m: MetricArg) -> Metric {
        match m {
            MetricArg::Cosine => Metric::Cosine,
            MetricArg::WeightedCosine => Metric::WeightedCosine,
            MetricArg::Jaccard => Metric::Jaccard,
        }
    }
}

#[derive(clap::Args)]
pub struct SimilarityArgs {
    /// A .kcac file or a plan .json.
    pub file: PathBuf,
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    #[arg(long, value_enum, default_value = "cosine")]
    pub metric: MetricArg,
}

#[derive(clap::ValueEnum, Clone, Copy, PartialEq, Eq)]
pub enum Emit {
    Kcac,
    Plan,
}

#[derive(clap::Args)]
pub struct GenerateArgs {
    /// A .kcac file.
    pub file: PathBuf,
    /// Run the file's `generate NAME { ... }` block (flags below override its settings).
    #[arg(long)]
    pub name: Option<String>,
    /// The task the curriculum must end in.
    #[arg(long)]
    pub target: Option<String>,
    /// Candidate sub-tasks, comma-separated (default: every other task).
    #[arg(long, value_delimiter = ',')]
    pub from: Vec<String>,
    /// Stages in a chain, the target included.
    #[arg(long)]
    pub max_stages: Option<u32>,
    /// The rules that time the stages (default: the file's only `rules` block).
    #[arg(long)]
    pub rules: Option<String>,
    /// How many ranked chains to show.
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// Length of the target stage in the emitted curriculum.
    #[arg(long, default_value_t = 2500)]
    pub final_episodes: u32,
    /// Name of the emitted curriculum (default: `<target>_generated`, or `<block>_curriculum`).
    #[arg(long = "as")]
    pub as_name: Option<String>,
    /// Emit the best chain as a .kcac curriculum or as a plan.
    #[arg(long, value_enum)]
    pub emit: Option<Emit>,
    /// Write the emitted curriculum or plan here (a .kcac written here imports FILE).
    #[arg(long, short = 'o')]
    pub output: Option<PathBuf>,
}

// ---------------------------------------------------------------------------------------
// Shared helpers

fn render_failure(f: &CompileFailure) {
    super::diagnostics::emit(f.diagnostics(), super::diagnostics::Format::Human);
    // A failure without an error diagnostic still says what went wrong.
    if f.diagnostics().iter().all(|d| !d.is_error()) {
        eprintln!("error: {f}");
    }
}

fn load(path: &Path) -> Result<Loaded, ExitCode> {
    match plan::load_compilation(path) {
        Ok(l) => {
            super::diagnostics::emit(&l.warnings, super::diagnostics::Format::Human);
            Ok(l)
        }
        Err(f) => {
            render_failure(&f);
            Err(exit_for(&f))
        }
    }
}

fn exit_for(f: &CompileFailure) -> ExitCode {
    if f.is_io() {
        ExitCode::from(USAGE)
    } else {
        ExitCode::from(FOUND_ERRORS)
    }
}

fn is_json(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

/// The plan of `path` for the commands that take a `.kcac` file or a plan `.json` (plan
/// JSON is loaded and validated, a `.kcac` file compiled); failures are rendered here, and
/// the exit code is 2 for unreadable input, 1 for input with errors.
pub fn plan_source(path: &Path, curriculum: Option<&str>) -> Result<Plan, ExitCode> {
    match plan::plan_from_path(path, curriculum) {
        Ok(p) => Ok(p),
        Err(PlanSourceError::Compile(f)) => {
            render_failure(&f);
            Err(exit_for(&f))
        }
        Err(PlanSourceError::Load(e)) => {
            eprintln!("error: {e}");
            Err(ExitCode::from(if e.kind == plan::PlanLoadErrorKind::Io {
                USAGE
            } else {
                FOUND_ERRORS
            }))
        }
    }
}

fn write_output(path: Option<&Path>, text: &str) -> Result<(), ExitCode> {
    match path {
        None => {
            print!("{text}");
            Ok(())
        }
        Some(p) => std::fs::write(p, text).map_err(|e| {
            eprintln!("error: cannot write {}: {e}", p.display());
            ExitCode::from(USAGE)
        }),
    }
}

fn done(r: Result<(), ExitCode>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(c) => c,
    }
}

// ---------------------------------------------------------------------------------------
// plan

pub fn run_plan(a: PlanArgs) -> ExitCode {
    done((|| {
        let plan = plan_source(&a.file, a.curriculum.as_deref())?;
        write_output(a.output.as_deref(), &plan::plan_to_json(&plan))?;
        if let Some(out) = &a.output {
            let what = if plan.stages.is_empty() {
                "no curriculum".to_string()
            } else {
                format!("curriculum `{}`", plan.curriculum)
            };
            eprintln!(
                "wrote {} ({what}, {} stage(s), {} task(s))",
                out.display(),
                plan.stages.len(),
                plan.tasks.len()
            );
        }
        Ok(())
    })())
}

// ---------------------------------------------------------------------------------------
// explain

pub fn run_explain(a: ExplainArgs) -> ExitCode {
    done((|| {
        let plan = plan_source(&a.file, a.curriculum.as_deref())?;
        if plan.stages.is_empty() {
            eprintln!(
                "error: {} declares no curriculum to explain",
                a.file.display()
            );
            return Err(ExitCode::from(FOUND_ERRORS));
        }
        print!("{}", explain(&plan));
        Ok(())
    })())
}

fn fmt_transition(t: &Transition) -> String {
    match t {
        Transition::Episodes { episodes } => format!("{episodes} episodes"),
        Transition::Metric {
            metric,
            cmp,
            threshold,
            window,
            at_most,
        } => {
            let (m, c) = (metric.as_str(), cmp.symbol());
            format!(
                "until {m} {c} {} over {window}, at most {at_most} episodes",
                threshold.text
            )
        }
    }
}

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

fn fmt_origin(o: &Origin, root: &str, what: &str) -> String {
    match o {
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

fn fmt_ent(e: &EntCoef) -> String {
    match e {
        EntCoef::Fixed { value } => value.text.clone(),
        EntCoef::Auto { init } => format!("auto (from {})", init.text),
    }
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
    let rows: Vec<[String; 6]> = plan
        .stages
        .iter()
        .enumerate()
        .map(|(i, st)| {
            let next_sim = plan.stages.get(i + 1).map_or("—".to_string(), |n| {
                sim_of(plan, &st.task, &n.task).map_or("?".into(), |x| format!("{x:.3}"))
            });
            [
                (i + 1).to_string(),
                st.task.clone(),
                fmt_transition(&st.transition),
                format!("{}", st.max_steps),
                st.params.name.clone(),
                next_sim,
            ]
        })
        .collect();
    let header = ["#", "task", "length", "max steps", "params", "sim → next"];
    let mut w = header.map(str::len);
    for r in &rows {
        for (k, c) in r.iter().enumerate() {
            w[k] = w[k].max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut l = String::new();
        for (k, c) in cells.iter().enumerate() {
            let pad = w[k] - c.chars().count();
            if k == 0 || k == 3 {
                l.push_str(&" ".repeat(pad));
                l.push_str(c);
            } else {
                l.push_str(c);
                if k + 1 < cells.len() {
                    l.push_str(&" ".repeat(pad));
                }
            }
            if k + 1 < cells.len() {
                l.push_str("  ");
            }
        }
        l.trim_end().to_string()
    };
    let _ = writeln!(s, "{}", line(&header.map(String::from)));
    for r in &rows {
        let _ = writeln!(s, "{}", line(r));
    }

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
            let what = match p.field.as_str() {
                "length" => format!("after {} episodes", st.max_episodes),
                "at_most" => format!("at most {} episodes", st.max_episodes),
                _ => format!("params {}", st.params.name),
            };
            let _ = writeln!(s, "  {:<7} {}", p.field, fmt_origin(&p.origin, root, &what));
            if !p.filled_from_default.is_empty() {
                let _ = writeln!(
                    s,
                    "          not in `{}`, from the built-in default: {}",
                    st.params.name,
                    p.filled_from_default.join(", ")
                );
            }
        }
        let p = &st.params;
        let te = match &p.target_entropy {
            TargetEntropy::Auto => "auto".to_string(),
            TargetEntropy::Value { value } => value.text.clone(),
        };
        let hidden: Vec<String> = p.hidden.iter().map(u32::to_string).collect();
        let _ = writeln!(
            s,
            "          learning_rate {}, tau {}, gamma {}, ent_coef {}, target_entropy {te}, batch {}, buffer {}, \
             learning_starts {}, train_freq {}, gradient_steps {}, hidden [{}]",
            p.learning_rate.text,
            p.tau.text,
            p.gamma.text,
            fmt_ent(&p.ent_coef),
            p.batch_size,
            p.buffer_size,
            p.learning_starts,
            p.train_freq,
            p.gradient_steps,
            hidden.join(", ")
        );
        if p.n_step != 1 {
            let _ = writeln!(s, "          n_step {}", p.n_step);
        }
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

// ---------------------------------------------------------------------------------------
// similarity

fn vectors_of_plan(plan: &Plan) -> TaskVectors {
    TaskVectors::new(
        plan.basis.clone(),
        plan.tasks
            .iter()
            .map(|t| (t.name.as_str(), t.reward.as_slice())),
    )
}

pub fn run_similarity(a: SimilarityArgs) -> ExitCode {
    done((|| {
        let tv = if is_json(&a.file) {
            vectors_of_plan(&plan_source(&a.file, None)?)
        } else {
            load(&a.file)?.compilation.vectors()
        };
        let metric = Metric::from(a.metric);
        let matrix = tv.matrix(metric);
        let text = match a.format {
            Format::Json => similarity_json(&tv, &matrix),
            Format::Table => similarity_table(&tv, &matrix, metric),
        };
        print!("{text}");
        Ok(())
    })())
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
    plan::value_to_json(&v)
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

// ---------------------------------------------------------------------------------------
// generate

/// A generate request resolved from the flags and an optional block.
struct Request {
    target: String,
    from: Vec<String>,
    rules: String,
    max_stages: usize,
    /// What produced it, for the header and the emitted doc comment.
    origin: String,
}

fn resolve_request(a: &GenerateArgs, c: &Compilation) -> Result<Request, String> {
    let block = match &a.name {
        None => None,
        Some(n) => match c.generates.iter().find(|g| &g.name == n) {
            Some(g) => Some(g),
            None => {
                let names: Vec<&str> = c.generates.iter().map(|g| g.name.as_str()).collect();
                return Err(if names.is_empty() {
                    format!("no generate block `{n}`: the file declares none")
                } else {
                    format!(
                        "no generate block `{n}`; the file declares: {}",
                        names.join(", ")
                    )
                });
            }
        },
    };
    let target = a
        .target
        .clone()
        .or_else(|| block.map(|b| b.target.clone()))
        .ok_or("say which task to generate a curriculum for: --target TASK (or --name BLOCK)")?;
    if c.task(&target).is_none() {
        return Err(format!("no task `{target}` is declared"));
    }
    let from = if !a.from.is_empty() {
        a.from.clone()
    } else if let Some(b) = block.filter(|b| !b.from.is_empty()) {
        b.from.clone()
    } else {
        c.tasks
            .iter()
            .map(|t| t.name.clone())
            .filter(|t| *t != target)
            .collect()
    };
    for f in &from {
        if c.task(f).is_none() {
            return Err(format!("--from names task `{f}`, which is not declared"));
        }
    }
    let rules = match a
        .rules
        .clone()
        .or_else(|| block.and_then(|b| b.rules.clone()))
    {
        Some(r) => {
            if c.rule_set(&r).is_none() {
                return Err(format!("no rules `{r}` are declared"));
            }
            r
        }
        None => match c.rules.as_slice() {
            [only] => only.name.clone(),
            [] => return Err("the file declares no rules to time the stages with".into()),
            many => {
                let names: Vec<&str> = many.iter().map(|r| r.name.as_str()).collect();
                return Err(format!(
                    "the file declares several rules ({}): pick one with --rules R",
                    names.join(", ")
                ));
            }
        },
    };
    let max_stages = a
        .max_stages
        .or_else(|| block.and_then(|b| b.max_stages))
        .map_or(from.len() + 1, |n| n as usize);
    let origin = match block {
        Some(b) => format!("generate block `{}`", b.name),
        None => "the command line".to_string(),
    };
    Ok(Request {
        target,
        from,
        rules,
        max_stages,
        origin,
    })
}

fn chain_table(g: &Generated, req: &Request, metric: Metric) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "G({}) from {} · rules {} ({metric}) · at most {} stages",
        req.target,
        req.from.join(", "),
        req.rules,
        req.max_stages
    );
    let rows: Vec<[String; 6]> = g
        .chains
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let f3 = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:.3}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let eps: Vec<String> = c.episodes.iter().map(u32::to_string).collect();
            [
                (i + 1).to_string(),
                c.tasks.join(" → "),
                f3(&c.to_target),
                f3(&c.steps),
                eps.join(" + "),
                c.total.to_string(),
            ]
        })
        .collect();
    let header = [
        "rank",
        "chain",
        "sim to target",
        "transition sims",
        "episodes",
        "pre-training",
    ];
    let mut w = header.map(|h| h.chars().count());
    for r in &rows {
        for (k, c) in r.iter().enumerate() {
            w[k] = w[k].max(c.chars().count());
        }
    }
    let fmt_row = |cells: &[String]| {
        let mut l = String::new();
        for (k, c) in cells.iter().enumerate() {
            let pad = " ".repeat(w[k] - c.chars().count());
            if k == 0 || k == 5 {
                let _ = write!(l, "{pad}{c}");
            } else {
                let _ = write!(l, "{c}{pad}");
            }
            if k + 1 < cells.len() {
                l.push_str("  ");
            }
        }
        l.trim_end().to_string()
    };
    let _ = writeln!(s, "{}", fmt_row(&header.map(String::from)));
    for r in &rows {
        let _ = writeln!(s, "{}", fmt_row(r));
    }
    let shown = g.chains.len();
    let _ = write!(
        s,
        "{shown} chain(s) shown of {} valid chain(s) met",
        g.chains_seen
    );
    if g.pruned > 0 {
        let _ = write!(
            s,
            "; {} branch(es) cut (could not reach the top {shown})",
            g.pruned
        );
    }
    let _ = writeln!(s);
    for r in &g.rejected {
        let _ = writeln!(s, "note: {}: {}", r.task, r.reason);
    }
    s
}

/// A name no declaration uses yet.
fn fresh_name(c: &Compilation, base: &str) -> String {
    let taken = |n: &str| {
        c.curricula.iter().any(|x| x.name == n)
            || c.generates.iter().any(|x| x.name == n)
            || c.tasks.iter().any(|x| x.name == n)
            || c.params.iter().any(|x| x.name == n)
            || c.rules.iter().any(|x| x.name == n)
            || c.components.iter().any(|x| x.name == n)
    };
    if !taken(base) {
        return base.to_string();
    }
    (2..)
        .map(|k| format!("{base}_{k}"))
        .find(|n| !taken(n))
        .expect("some suffix is free")
}

/// The best chain as a curriculum: derived stages, then the target for `final_episodes`.
pub fn chain_curriculum(
    chain: &Chain,
    rules: &RuleSet,
    name: &str,
    final_episodes: u32,
    origin: &str,
) -> CurriculumSpec {
    // Written by no one: its explicit values (the target's length) have line 0.
    let at = kcac::analysis::At::default();
    let last = chain.tasks.len() - 1;
    CurriculumSpec {
        name: name.to_string(),
        doc: Some(format!(
            "Generated by `kcacc generate` ({origin}): the best-ranked chain for `{}`,\n{} episodes of pre-training under rules `{}`.",
            chain.tasks[last], chain.total, rules.name
        )),
        at,
        rules: Some(kcac::analysis::Named {
            name: rules.name.clone(),
            at,
        }),
        default: None,
        stages: chain
            .tasks
            .iter()
            .enumerate()
            .map(|(i, t)| StageSpec {
                task: t.clone(),
                at,
                length: (i == last).then_some(LengthSpec::Episodes {
                    episodes: final_episodes,
                    at,
                }),
                params: None,
                transfer: None,
            })
            .collect(),
        transfer: None,
        seeds: plan::DEFAULT_SEEDS.to_vec(),
        evaluation: plan::DEFAULT_EVALUATION,
    }
}

/// The curriculum's .kcac text; every value in it is either derived (commented) or the
/// target's length.
pub fn chain_kcac(
    chain: &Chain,
    rules: &RuleSet,
    name: &str,
    final_episodes: u32,
    origin: &str,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/// Generated by `kcacc generate` ({origin}): the best-ranked chain for `{}`,",
        chain.tasks.last().expect("non-empty")
    );
    let _ = writeln!(
        s,
        "/// {} episodes of pre-training under rules `{}`.",
        chain.total, rules.name
    );
    let _ = writeln!(s, "curriculum {name} {{");
    let _ = writeln!(s, "  rules {}", rules.name);
    let width = chain.tasks.iter().map(|t| t.len()).max().unwrap_or(0);
    for (i, t) in chain.tasks.iter().enumerate() {
        if i + 1 < chain.tasks.len() {
            let _ = writeln!(
                s,
                "  stage {t:<width$}  // sim({t}, {}) = {:.3} → after {} episodes",
                chain.tasks[i + 1],
                chain.steps[i],
                chain.episodes[i]
            );
        } else {
            let _ = writeln!(s, "  stage {t} for {final_episodes} episodes");
        }
    }
    let _ = writeln!(s, "}}");
    s
}

/// `import "…"` of `source` as seen from the directory of `output`.
fn import_path(source: &Path, output: &Path) -> String {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let src = abs(source);
    let out_dir = output
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .map_or_else(|| abs(Path::new(".")), abs);
    let rel = relative(&src, &out_dir);
    rel.to_string_lossy().replace('\\', "/")
}

fn relative(path: &Path, base: &Path) -> PathBuf {
    let p: Vec<_> = path.components().collect();
    let b: Vec<_> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c);
    }
    out
}

pub fn run_generate(a: GenerateArgs) -> ExitCode {
    done((|| {
        let loaded = load(&a.file)?;
        let c = &loaded.compilation;
        let req = resolve_request(&a, c).map_err(|m| {
            eprintln!("error: {m}");
            ExitCode::from(USAGE)
        })?;
        let rules = c.rule_set(&req.rules).expect("resolved above");
        let tv = c.vectors();
        let outcome = generate(
            &tv,
            &GenerateRequest {
                target: &req.target,
                candidates: req.from.clone(),
                rules,
                max_stages: req.max_stages,
                top: a.top.max(1),
            },
        );
        let g = match outcome {
            Ok(g) => g,
            Err(e @ GenerateError::NoChain { .. }) => {
                eprintln!("error: {e}");
                return Err(ExitCode::from(FOUND_ERRORS));
            }
            Err(e) => {
                eprintln!("error: {e}");
                return Err(ExitCode::from(USAGE));
            }
        };
        let table = chain_table(&g, &req, rules.metric);
        let best = &g.chains[0];
        let base = match &a.name {
            Some(block) => format!("{block}_curriculum"),
            None => format!("{}_generated", req.target),
        };
        let name = a.as_name.clone().unwrap_or_else(|| fresh_name(c, &base));
        match a.emit {
            None => {
                print!("{table}");
                Ok(())
            }
            Some(emit) => {
                // With the emitted text on stdout, the table goes to stderr.
                if a.output.is_some() {
                    print!("{table}");
                } else {
                    eprint!("{table}");
                }
                let text = match emit {
                    Emit::Kcac => {
                        let body = chain_kcac(best, rules, &name, a.final_episodes, &req.origin);
                        match &a.output {
                            Some(out) => {
                                format!("import \"{}\"\n\n{body}", import_path(&a.file, out))
                            }
                            None => body,
                        }
                    }
                    Emit::Plan => {
                        let mut with = c.clone();
                        with.curricula.push(chain_curriculum(
                            best,
                            rules,
                            &name,
                            a.final_episodes,
                            &req.origin,
                        ));
                        match with.plan(Some(&name)) {
                            Ok(p) => plan::plan_to_json(&p),
                            Err(e) => {
                                eprintln!("error: {e}");
                                return Err(ExitCode::from(FOUND_ERRORS));
                            }
                        }
                    }
                };
                write_output(a.output.as_deref(), &text)?;
                if let Some(out) = &a.output {
                    eprintln!("wrote curriculum `{name}` to {}", out.display());
                }
                Ok(())
            }
        }
    })())
}
