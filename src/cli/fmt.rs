//! `kcacc fmt FILE...`: rewrite files in the canonical layout (docs/editors.md); `--check`
//! lists the files that would change and exits 1; `-` formats standard input to standard
//! output. A file with errors (syntax or checker) is left untouched and its diagnostics are
//! printed; `-` (editors) needs only valid syntax. Exit 0 when done (or nothing to change), 1
//! for errors or `--check` changes, 2 when
//! a file cannot be read or written.

use super::diagnostics::{self, Format};
use super::{Exit, Failure, Outcome};
use kcac::fmt::{FileOutcome, Mode};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// The .kcac files to format, or `-` for standard input to standard output.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Change nothing: list the files whose layout would change and exit 1 if any.
    #[arg(long)]
    pub check: bool,
    /// How syntax errors are printed: `human` (stderr) or `json` (stdout lines).
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
}

pub fn run(args: Args) -> Outcome {
    if args.files.iter().any(|p| p == Path::new("-")) {
        if args.files.len() > 1 {
            return Err(Failure::usage(
                "`-` (standard input) cannot be mixed with file names",
            ));
        }
        return run_stdin(&args);
    }
    let mode = if args.check { Mode::Check } else { Mode::Write };
    let report = kcac::fmt::format_files(&args.files, mode);
    let mut out = std::io::stdout().lock();
    for (path, outcome) in &report.files {
        match outcome {
            FileOutcome::Unchanged => {}
            FileOutcome::Changed if args.check => {
                let _ = writeln!(out, "{}", path.display());
            }
            FileOutcome::Changed => {}
            FileOutcome::Rejected(diags) => {
                diagnostics::emit(diags, args.format);
                eprintln!("{}: not formatted (it has errors)", path.display());
            }
            FileOutcome::Io(message) => eprintln!("error: {message}"),
        }
    }
    if args.format == Format::Human {
        eprintln!("{}", report.tally(mode));
    }
    let changed = report.changed().count();
    if report.has_io_errors() {
        Err(Failure::said(Exit::Usage))
    } else if report.has_rejections() || (args.check && changed > 0) {
        Err(Failure::said(Exit::Findings))
    } else {
        Ok(())
    }
}

fn run_stdin(args: &Args) -> Outcome {
    let mut bytes = Vec::new();
    std::io::stdin()
        .lock()
        .read_to_end(&mut bytes)
        .map_err(|e| Failure::usage(format!("cannot read standard input: {e}")))?;
    match kcac::fmt::format_bytes(Path::new("<stdin>"), bytes) {
        Ok((true, _)) if args.check => {
            println!("<stdin>");
            Err(Failure::said(Exit::Findings))
        }
        Ok(_) if args.check => Ok(()),
        Ok((_, text)) => {
            let mut out = std::io::stdout().lock();
            (out.write_all(text.as_bytes()).and_then(|_| out.flush()))
                .map_err(|_| Failure::said(Exit::Usage))
        }
        Err(diags) => {
            diagnostics::emit(&diags, args.format);
            Err(Failure::said(Exit::Findings))
        }
    }
}
