//! `kcacc sweep FILE NAME --list | --local | --slurm DIR`: expand a sweep into jobs (each a
//! plan and a seed) and list them, run them here, or write a Slurm job array.
//! Exit 0 when every job is fine, 1 when the file has errors, a job's values make an
//! invalid curriculum, or a job failed; 2 for usage and I/O problems.

use super::diagnostics;
use super::{Exit, Failure, Outcome};
use kcac::sweep::{prepare, sweep_here, write_sweep_slurm, LoadError, PrepareError, SlurmOptions};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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
    let exp = match prepare(&args.file, &args.name) {
        Ok(exp) => exp,
        Err(PrepareError::Load(LoadError::Diagnostics(ds))) => {
            return Err(diagnostics::emit_with_counts(&args.file, &ds))
        }
        Err(e) => return Err(e.into()),
    };
    if args.list {
        print!("{}", exp.listing());
        eprintln!("{}", exp.summary());
        return Ok(());
    }
    let kcacc = args
        .kcacc
        .clone()
        .map(Ok)
        .unwrap_or_else(std::env::current_exe)
        .map_err(|e| Failure::usage(format!("cannot find this kcacc binary: {e}")))?;
    if let Some(dir) = &args.slurm {
        let options = SlurmOptions {
            partition: args.partition.clone(),
            time: args.time.clone(),
            cpus_per_task: args.cpus_per_task,
            gpus: args.gpus.clone(),
            mem: args.mem.clone(),
            max_parallel: args.max_parallel,
        };
        let files = write_sweep_slurm(&exp, dir, &kcacc, &options).map_err(Failure::usage)?;
        println!("{}", exp.summary());
        print!("{}", files.instructions());
        return Ok(());
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&exp.sweep));
    let jobs = args.jobs.unwrap_or(1) as usize;
    // Ctrl-C reaches the running jobs too (same process group); they checkpoint and stop.
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let say = |line: &str| eprintln!("{line}");
    let here = sweep_here(&exp, &dir, jobs, kcacc, &stop, &say).map_err(Failure::usage)?;
    if let Err(e) = &here.report {
        return Err(Failure::findings(format!(
            "the combined report failed: {e}"
        )));
    }
    if here.all_fine() {
        Ok(())
    } else {
        Err(Failure::said(Exit::Findings))
    }
}
