//! `kcacc check FILE...`: parse and check every file (with its imports), schedule every
//! curriculum and sweep grid point of each file that checks, and report every diagnostic. Exit 0 when clean (warnings allowed unless `--deny-warnings`), 1 when any
//! error, 2 when an input cannot be read.

use super::diagnostics::{self, Format};
use super::{Exit, Failure, Outcome};
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The .kcac files to check (imports are followed).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// `human` (boxes on stderr) or `json` (one object per diagnostic per line on stdout).
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Treat warnings as errors (exit 1 when there are any).
    #[arg(long)]
    pub deny_warnings: bool,
}

pub fn run(args: Args) -> Outcome {
    let out = kcac::plan::check_and_schedule(&args.files);
    diagnostics::emit(&out.diagnostics, args.format);
    let (errors, warnings) = (out.error_count(), out.warning_count());
    if args.format == Format::Human {
        let n = args.files.len();
        let _ = writeln!(
            std::io::stderr(),
            "checked {n} file{}: {}",
            if n == 1 { "" } else { "s" },
            diagnostics::counts(errors, warnings)
        );
    }
    if !out.io_errors.is_empty() {
        Err(Failure::said(Exit::Usage))
    } else if errors > 0 || (args.deny_warnings && warnings > 0) {
        Err(Failure::said(Exit::Findings))
    } else {
        Ok(())
    }
}
