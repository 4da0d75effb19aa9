//! `kcacc plan`, `explain`, `similarity` and `generate`: arguments, one library call each
//! (`kcac::plan`), and where the text goes.

use super::{diagnostics, Exit, Failure, Outcome};
use kcac::analysis::similarity::Metric;
use kcac::plan::explain::{explain, similarity_json, similarity_table};
use kcac::plan::generated::{self, generate_curriculum, GenerateFailure, GenerateQuery};
use kcac::plan::{self, CompileFailure, Plan, PlanSourceError};
use std::path::{Path, PathBuf};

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

impl From<Emit> for generated::Emit {
    fn from(e: Emit) -> generated::Emit {
        match e {
            Emit::Kcac => generated::Emit::Kcac,
            Emit::Plan => generated::Emit::Plan,
        }
    }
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

/// Render a compile failure's diagnostics; exit 2 for an unreadable root file, 1 for input
/// with errors (a failure without an error diagnostic still says what went wrong).
fn compile_failure(f: &CompileFailure) -> Failure {
    diagnostics::emit(f.diagnostics(), diagnostics::Format::Human);
    let said = f.diagnostics().iter().any(|d| d.is_error());
    Failure {
        code: Exit::usage_or_findings(f.is_io()),
        message: (!said).then(|| f.to_string()),
    }
}

fn source_failure(e: PlanSourceError) -> Failure {
    match e {
        PlanSourceError::Compile(f) => compile_failure(&f),
        PlanSourceError::Load(e) => e.into(),
    }
}

/// The plan of a `.kcac` file (compiled) or a plan `.json` (loaded and validated), for every
/// command that takes either; failures are rendered here.
pub fn plan_source(path: &Path, curriculum: Option<&str>) -> Result<Plan, Failure> {
    plan::plan_from_path(path, curriculum).map_err(source_failure)
}

/// Standard output, or the file (written atomically).
fn write_output(path: Option<&Path>, text: &str) -> Outcome {
    match path {
        None => {
            print!("{text}");
            Ok(())
        }
        Some(p) => kcac::atomic::write(p, text.as_bytes())
            .map_err(|e| Failure::usage(format!("cannot write {}: {e}", p.display()))),
    }
}

pub fn run_plan(a: PlanArgs) -> Outcome {
    let plan = plan_source(&a.file, a.curriculum.as_deref())?;
    write_output(a.output.as_deref(), &plan::plan_to_json(&plan))?;
    if let Some(out) = &a.output {
        let what = if plan.stages.is_empty() {
            "no curriculum".to_string()
        } else {
            format!("curriculum `{}`", plan.curriculum)
        };
        let (stages, tasks) = (plan.stages.len(), plan.tasks.len());
        eprintln!(
            "wrote {} ({what}, {stages} stage(s), {tasks} task(s))",
            out.display()
        );
    }
    Ok(())
}

pub fn run_explain(a: ExplainArgs) -> Outcome {
    let plan = plan_source(&a.file, a.curriculum.as_deref())?;
    if plan.stages.is_empty() {
        let file = a.file.display();
        return Err(Failure::findings(format!(
            "{file} declares no curriculum to explain"
        )));
    }
    print!("{}", explain(&plan));
    Ok(())
}

pub fn run_similarity(a: SimilarityArgs) -> Outcome {
    let (tv, warnings) = plan::vectors_from_path(&a.file).map_err(source_failure)?;
    diagnostics::emit(&warnings, diagnostics::Format::Human);
    let metric = Metric::from(a.metric);
    let matrix = tv.matrix(metric);
    print!(
        "{}",
        match a.format {
            Format::Json => similarity_json(&tv, &matrix),
            Format::Table => similarity_table(&tv, &matrix, metric),
        }
    );
    Ok(())
}

pub fn run_generate(a: GenerateArgs) -> Outcome {
    let loaded = plan::load_compilation(&a.file).map_err(|f| compile_failure(&f))?;
    diagnostics::emit(&loaded.warnings, diagnostics::Format::Human);
    let query = GenerateQuery {
        file: a.file.clone(),
        block: a.name,
        target: a.target,
        from: a.from,
        max_stages: a.max_stages,
        rules: a.rules,
        top: a.top,
        final_episodes: a.final_episodes,
        as_name: a.as_name,
        emit: a.emit.map(Into::into),
        output: a.output.clone(),
    };
    let out = generate_curriculum(&loaded.compilation, &query).map_err(|e| match e {
        GenerateFailure::Query(m) => Failure::usage(m),
        GenerateFailure::NoAnswer(m) => Failure::findings(m),
    })?;
    let Some(emitted) = out.emitted else {
        print!("{}", out.table);
        return Ok(());
    };
    // With the emitted text on stdout, the table goes to stderr.
    match &a.output {
        Some(_) => print!("{}", out.table),
        None => eprint!("{}", out.table),
    }
    write_output(a.output.as_deref(), &emitted.text)?;
    if let Some(path) = &a.output {
        eprintln!("wrote curriculum `{}` to {}", emitted.name, path.display());
    }
    Ok(())
}
