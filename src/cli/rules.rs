//! `kcacc rules fit SWEEP_DIR... [--objective total_to_threshold|auc|final] [--threshold F]
//! [--window W] [--budget N] [--edges E,...] [--name NAME] [--against RULES] [--format kcac|json]
//! [--out FILE]`:
//! the rules M fitted from sweeps' results (`kcac::fit`), printed or written.

use super::Outcome;
use kcac::fit::{self, FitOptions, Format, Objective};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: RulesCommand,
}

#[derive(clap::Subcommand)]
pub enum RulesCommand {
    /// Fit rules from sweeps: per similarity band, the pre-training length and next params
    /// that optimise the objective over seeds, each arm with its evidence as a comment.
    Fit(FitArgs),
}

#[derive(clap::Args)]
pub struct FitArgs {
    /// Sweep directories (`kcacc sweep --local` or `--slurm`), finished or partly finished.
    #[arg(required = true, value_name = "SWEEP_DIR")]
    pub sweeps: Vec<PathBuf>,
    /// What the best value optimises.
    #[arg(long, value_enum, default_value_t = ObjectiveArg::TotalToThreshold)]
    pub objective: ObjectiveArg,
    /// For total_to_threshold: the fraction of the last WINDOW target-stage episodes solved
    /// that counts as reaching the threshold.
    #[arg(long, value_name = "FRACTION", default_value_t = fit::DEFAULT_THRESHOLD, value_parser = super::fraction)]
    pub threshold: f64,
    /// Episodes of the moving window behind the threshold and `final` [default: the target
    /// stage's success window, else 10].
    #[arg(long, value_name = "EPISODES", value_parser = clap::value_parser!(u32).range(1..))]
    pub window: Option<u32>,
    /// For final: the budget of total episodes (pre-training included) [default: the
    /// shortest finished seed's total].
    #[arg(long, value_name = "EPISODES", value_parser = clap::value_parser!(u32).range(1..))]
    pub budget: Option<u32>,
    /// Band edges strictly inside (0, 1), increasing, a comma list [default: midpoints
    /// between the observed similarities].
    #[arg(long, value_name = "E,...", value_delimiter = ',')]
    pub edges: Option<Vec<String>>,
    /// The rules block's name.
    #[arg(long, default_value = "fitted")]
    pub name: String,
    /// A `rules` block of the sweeps' source files (e.g. the paper's M as typed in): each
    /// fitted arm's evidence then says which value those rules choose at its similarity,
    /// where that value ranks, and the chosen value against it.
    #[arg(long, value_name = "RULES")]
    pub against: Option<String>,
    #[arg(long, value_enum, default_value_t = FormatArg::Kcac)]
    pub format: FormatArg,
    /// Write here (atomically) instead of printing; a .kcac written here imports the sweeps'
    /// source files and checks on its own.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub out: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ObjectiveArg {
    #[value(name = "total_to_threshold")]
    TotalToThreshold,
    Auc,
    Final,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum FormatArg {
    Kcac,
    Json,
}

pub fn run(a: Args) -> Outcome {
    match a.command {
        RulesCommand::Fit(f) => run_fit(f),
    }
}

fn run_fit(a: FitArgs) -> Outcome {
    let opts = FitOptions {
        objective: match a.objective {
            ObjectiveArg::TotalToThreshold => Objective::TotalToThreshold,
            ObjectiveArg::Auc => Objective::Auc,
            ObjectiveArg::Final => Objective::Final,
        },
        threshold: a.threshold,
        window: a.window,
        budget: a.budget,
        edges: a.edges,
        name: a.name,
        against: a.against,
    };
    let format = match a.format {
        FormatArg::Kcac => Format::Kcac,
        FormatArg::Json => Format::Json,
    };
    let done = fit::fit_rules(&a.sweeps, &opts, format, a.out.as_deref())?;
    for w in &done.fit.warnings {
        eprintln!("warning: {w}");
    }
    match &done.written {
        Some(path) => {
            let (name, arms) = (&done.fit.name, done.fit.bands.len());
            eprintln!("wrote rules `{name}` ({arms} arms) to {}", path.display())
        }
        None => print!("{}", done.text),
    }
    Ok(())
}
