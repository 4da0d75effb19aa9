//! `kcacc sweep FILE NAME --list | --local | --slurm DIR`: expand a sweep into jobs (each a
//! plan and a seed) and list them, run them here, or write a Slurm job array.
//! Exit 0 when every job is fine, 1 when the file has errors, a job's values make an
//! invalid curriculum, or a job failed; 2 for usage and I/O problems.

use super::diagnostics::{self, Format};
use super::{Exit, Failure, Outcome};
use kcac::plan::Compilation;
use kcac::sweep::layout::SweepDir;
use kcac::sweep::slurm::{SlurmError, ARRAY_SCRIPT, COLLECT_SCRIPT};
use kcac::sweep::spec::settings_text;
use kcac::sweep::{
    combined_report, expand, load_sweep, run_finished, run_local, write_slurm, Event,
    FromCompilation, JobOutcome, LoadError, ProcessRunner, SlurmOptions,
};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("mode").required(true).args(["list", "local", "slurm"])))]
pub struct Args {
    /// The .kcac file that declares the sweep.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// The sweep's name.
    #[arg(value_name = "NAME")]
    pub name: String,
    /// Print one line per job: index, job id, seed, axis values.
    #[arg(long)]
    pub list: bool,
    /// Run every job here: complete ones are skipped, interrupted ones resumed; then the
    /// combined report.
    #[arg(long)]
    pub local: bool,
    /// Write the jobs' plans, a manifest and an sbatch job-array script into DIR.
    #[arg(long, value_name = "DIR")]
    pub slurm: Option<PathBuf>,
    /// With --local: jobs run at once, each one process [default: 1].
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,
    /// With --local: the sweep directory [default: runs/NAME].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// With --slurm: the partition to submit to.
    #[arg(long, value_name = "P", requires = "slurm")]
    pub partition: Option<String>,
    /// With --slurm: each task's time limit (minutes, HH:MM:SS, D-HH:MM:SS, ...).
    #[arg(long, value_name = "T", requires = "slurm")]
    pub time: Option<String>,
    /// With --slurm: CPUs per task.
    #[arg(long, value_name = "C", requires = "slurm")]
    pub cpus_per_task: Option<u32>,
    /// With --slurm: GPUs per task (`N` or `TYPE:N`).
    #[arg(long, value_name = "G", requires = "slurm")]
    pub gpus: Option<String>,
    /// With --slurm: memory per task (e.g. 4G).
    #[arg(long, value_name = "M", requires = "slurm")]
    pub mem: Option<String>,
    /// With --slurm: at most this many tasks at once (`--array=0-N%K`).
    #[arg(long, value_name = "K", requires = "slurm")]
    pub max_parallel: Option<u32>,
    /// With --slurm: the kcacc binary the tasks run [default: this one].
    #[arg(long, value_name = "PATH", requires = "slurm")]
    pub kcacc: Option<PathBuf>,
}

/// The checked compilation the jobs are built from; the root file is named as given, as
/// `kcacc plan` names it.
fn compilation(program: kcac::check::Program, file: &std::path::Path) -> Compilation {
    Compilation::new(program, &file.to_string_lossy().replace('\\', "/"))
}

pub fn run(args: Args) -> Outcome {
    // (clap's `requires` counts a flag's implicit `false` as present, so say it here.)
    if !args.local && (args.jobs.is_some() || args.out.is_some()) {
        let which = if args.jobs.is_some() {
            "--jobs"
        } else {
            "--out"
        };
        return Err(Failure::usage(format!(
            "{which} goes with --local (the Slurm directory is the DIR of --slurm)"
        )));
    }
    let (program, spec) = match load_sweep(&args.file, &args.name) {
        Ok(x) => x,
        Err(LoadError::Diagnostics(ds)) => {
            diagnostics::emit(&ds, Format::Human);
            let errors = ds.iter().filter(|d| d.is_error()).count();
            eprintln!(
                "{}: {}",
                args.file.display(),
                diagnostics::counts(errors, ds.len() - errors)
            );
            return Err(Failure::said(Exit::Findings));
        }
        Err(e @ LoadError::NoSweep { .. }) => return Err(Failure::usage(e)),
    };
    let compilation = compilation(program, &args.file);
    let exp = expand(
        &spec,
        &FromCompilation {
            compilation: &compilation,
        },
    )
    .map_err(Failure::findings)?;
    let points = exp.jobs.last().map_or(0, |j| j.point + 1);
    let summary = format!(
        "sweep `{}`: {} job{} ({points} grid point{} × {} seed{})",
        exp.sweep,
        exp.jobs.len(),
        plural(exp.jobs.len()),
        plural(points),
        exp.seeds.len(),
        plural(exp.seeds.len())
    );

    if args.list {
        print!("{}", exp.listing());
        eprintln!("{summary}");
        return Ok(());
    }

    if let Some(dir) = &args.slurm {
        let options = SlurmOptions {
            partition: args.partition.clone(),
            time: args.time.clone(),
            cpus_per_task: args.cpus_per_task,
            gpus: args.gpus.clone(),
            mem: args.mem.clone(),
            max_parallel: args.max_parallel,
        };
        // Options first: a typo must not leave a half-written directory behind.
        options.validate().map_err(Failure::usage)?;
        let kcacc = args
            .kcacc
            .clone()
            .map(Ok)
            .unwrap_or_else(std::env::current_exe)
            .map_err(|e| Failure::usage(format!("cannot find this kcacc binary: {e}")))?;
        let sweep_dir = SweepDir::new(dir);
        let manifest = sweep_dir.write(&exp).map_err(Failure::usage)?;
        let files = write_slurm(&sweep_dir, &manifest, &kcacc, &options).map_err(|e| match e {
            SlurmError::Option(e) => Failure::usage(e),
            SlurmError::Layout(e) => Failure::usage(e),
        })?;
        let root = files
            .array
            .parent()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        println!("{summary}");
        println!("wrote {root}/: plans/, sweep.json, jobs.tsv, {ARRAY_SCRIPT}, {COLLECT_SCRIPT}, submit.sh");
        println!(
            "submit the array and the report after it:  {}",
            files.submit.display()
        );
        println!("or by hand:  sbatch {}", files.array.display());
        println!(
            "             sbatch --dependency=afterany:<array job id> {}",
            files.collect.display()
        );
        return Ok(());
    }

    run_here(&args, &exp, &summary)
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

fn run_here(args: &Args, exp: &kcac::sweep::Expansion, summary: &str) -> Outcome {
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&exp.sweep));
    let sweep_dir = SweepDir::new(&dir);
    let manifest = sweep_dir.write(exp).map_err(Failure::usage)?;
    let kcacc = std::env::current_exe()
        .map_err(|e| Failure::usage(format!("cannot find this kcacc binary: {e}")))?;
    let runner = ProcessRunner {
        kcacc,
        is_finished: run_finished,
    };
    // Ctrl-C reaches the running jobs too (same process group); they checkpoint and stop,
    // and no new job starts.
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let total = manifest.jobs.len();
    let done = AtomicUsize::new(0);
    let started = Instant::now();
    let jobs = args.jobs.unwrap_or(1) as usize;
    eprintln!("{summary}, {jobs} at a time, in {}", dir.display());
    let summary_run = run_local(&sweep_dir, &manifest, &runner, jobs, &stop, &|e| match e {
        Event::Started { job, resuming } => {
            eprintln!(
                "  start  #{} {} seed={} {}{}",
                job.index,
                job.id,
                job.seed,
                settings_text(&job.settings),
                if resuming { " (resuming)" } else { "" }
            );
        }
        Event::Finished { job, outcome } => {
            let n = done.fetch_add(1, Ordering::SeqCst) + 1;
            let what = match outcome {
                JobOutcome::Skipped => "complete already".to_string(),
                JobOutcome::Completed => "done".to_string(),
                JobOutcome::Stopped => "stopped".to_string(),
                JobOutcome::Failed(_) => format!("FAILED (log {})", job.log.display()),
            };
            eprintln!("  [{n}/{total}] #{} {}: {what}", job.index, job.id);
        }
    });
    let failed = summary_run.failed();
    let (skipped, completed, stopped) = (
        summary_run.count(|o| *o == JobOutcome::Skipped),
        summary_run.count(|o| *o == JobOutcome::Completed),
        summary_run.count(|o| *o == JobOutcome::Stopped),
    );
    eprintln!(
        "sweep `{}`: {completed} ran, {skipped} complete already, {} failed, {stopped} not run ({:.0} s)",
        exp.sweep,
        failed.len(),
        started.elapsed().as_secs_f64()
    );
    for (job, error) in &failed {
        eprintln!(
            "  job #{} {} ({} seed={}): {error}",
            job.index,
            job.id,
            settings_text(&job.settings),
            job.seed
        );
    }
    let mut outcome = if failed.is_empty() && stopped == 0 {
        Ok(())
    } else {
        Err(Failure::said(Exit::Findings))
    };
    if stopped > 0 {
        eprintln!("stopped; run the same command again to continue");
        return outcome;
    }
    match combined_report(&sweep_dir, &manifest, &summary_run, &runner) {
        Ok(Some(out)) => eprintln!("report: {}", out.display()),
        Ok(None) => eprintln!("no job is complete: no report"),
        Err(e) => {
            outcome = Err(Failure::findings(format!(
                "the combined report failed: {e}"
            )))
        }
    }
    outcome
}
