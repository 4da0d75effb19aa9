//! `kcacc report RUN_DIR... [--out DIR] [--threshold F] [--compare LABEL] [--budgets B,...]`:
//! plots, tables, `comparison.csv`, claim lines and the learnability figures (in
//! `summary.md`, printed) from run directories. A sweep directory (`kcacc sweep --local` or
//! `--slurm`) stands for its grid points.

use super::{Failure, Outcome};
use kcac::report::{self, Band, ReportOptions};
use kcac::sweep::layout::report_inputs;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Run directories written by `kcacc run` (one line per curriculum in the plots), or
    /// sweep directories (one line per grid point).
    #[arg(required = true, value_name = "RUN_DIR")]
    pub runs: Vec<PathBuf>,
    /// Where to write the plots, summary.md and comparison.csv [default: RUN_DIR/report for
    /// one run, ./report for several].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Episodes of the moving mean behind "to threshold" and "final success" [default: the
    /// target stage's success window, else 10].
    #[arg(long, value_name = "EPISODES")]
    pub window: Option<u32>,
    /// Episodes of the moving average applied to the plotted curves [default: the window].
    #[arg(long, value_name = "EPISODES")]
    pub smooth: Option<u32>,
    /// The spread drawn around each mean: one standard deviation, or min to max over seeds.
    #[arg(long, value_enum, default_value_t = BandArg::Std)]
    pub band: BandArg,
    /// The fraction of the last WINDOW target-stage episodes solved (success above the target
    /// task's `solved_above`) that counts as reaching the threshold, behind "to threshold"
    /// and "total episodes to threshold".
    #[arg(
        long,
        value_name = "FRACTION",
        default_value_t = report::DEFAULT_THRESHOLD,
        value_parser = super::fraction
    )]
    pub threshold: f64,
    /// The run the others are compared against in the claim lines: its label (as in the
    /// table) or its directory [default: the first run].
    #[arg(long, value_name = "BASELINE_LABEL")]
    pub compare: Option<String>,
    /// Budgets of target-stage environment steps, a comma list (e.g. 10000,20000,30000,60000),
    /// at which `## Learnability` gives the evaluation success of the last 10 evaluation
    /// rounds [default: 1/4, 1/2, 3/4 and all of the shortest seed's target-stage steps,
    /// rounded to a multiple of 1000].
    #[arg(long, value_name = "STEPS,...", value_delimiter = ',', value_parser = budget)]
    pub budgets: Option<Vec<u64>>,
    /// Label each run by its directory's name instead of its curriculum's (for runs of
    /// one curriculum under different settings, or renamed arms).
    #[arg(long)]
    pub label_by_dir: bool,
    /// Pool the seeds of runs of the same curriculum into one arm (an arm whose seeds ran in
    /// several directories); their stages must match and no seed may repeat.
    #[arg(long)]
    pub merge_seeds: bool,
    /// Compare final success and AUC seed against seed (the paired t over the seeds'
    /// differences) instead of as independent samples (Welch): for arms that ran the same
    /// seeds, whose seeds' outcomes go together (a shared first stage). Decide it before
    /// looking at the results.
    #[arg(long)]
    pub paired: bool,
    /// Leave out the animation of one evaluation episode per stage (`## What the policies
    /// do`): for large sweeps.
    #[arg(long)]
    pub no_render: bool,
}

fn budget(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(b) if b > 0 => Ok(b),
        _ => Err(format!(
            "`{s}` is not a positive number of environment steps"
        )),
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum BandArg {
    Std,
    Minmax,
}

pub fn run(args: Args) -> Outcome {
    let out = (args.out.clone()).unwrap_or_else(|| report::default_out(&args.runs));
    let runs = report_inputs(&args.runs).map_err(Failure::usage)?;
    let opts = ReportOptions {
        out: out.clone(),
        window: args.window,
        smooth: args.smooth,
        band: match args.band {
            BandArg::Std => Band::Std,
            BandArg::Minmax => Band::MinMax,
        },
        threshold: args.threshold,
        baseline: args.compare.clone(),
        label_by_dir: args.label_by_dir,
        merge_seeds: args.merge_seeds,
        pairing: if args.paired {
            report::Pairing::BySeed
        } else {
            report::Pairing::Independent
        },
        budgets: args.budgets.clone(),
    };
    let r = kcac::render::report::report_with_episodes(&runs, &opts, !args.no_render)?;
    println!("{}", r.markdown);
    let names: Vec<String> = (r.files.iter())
        .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().to_string()))
        .collect();
    eprintln!(
        "kcacc report: wrote {} in {}",
        names.join(", "),
        out.display()
    );
    Ok(())
}
