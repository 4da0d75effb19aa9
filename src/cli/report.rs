//! `kcacc report RUN_DIR... [--out DIR]`: plots and tables from run directories.

use kcac::report::{self, Band, ReportOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Run directories written by `kcacc run` (one line per curriculum in the plots).
    #[arg(required = true, value_name = "RUN_DIR")]
    pub runs: Vec<PathBuf>,
    /// Where to write the plots and summary.md [default: RUN_DIR/report for one run,
    /// ./report for several].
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
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum BandArg {
    Std,
    Minmax,
}

pub fn run(args: Args) -> ExitCode {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| report::default_out(&args.runs));
    let opts = ReportOptions {
        out: out.clone(),
        window: args.window,
        smooth: args.smooth,
        band: match args.band {
            BandArg::Std => Band::Std,
            BandArg::Minmax => Band::MinMax,
        },
    };
    match report::report(&args.runs, &opts) {
        Ok(r) => {
            println!("{}", r.markdown);
            let names: Vec<String> = r
                .files
                .iter()
                .map(|f| {
                    f.file_name()
                        .map(|n| n.to_string_lossy().to_string())
                        .unwrap_or_default()
                })
                .collect();
            eprintln!(
                "kcacc report: wrote {} in {}",
                names.join(", "),
                out.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
