//! Sweeps: the paper's experiment grids (Figures 6–15) as one declaration.
//!
//! A `sweep` block names a base curriculum and axes to vary — a stage's length, a stage's
//! params set, the rules — and the seeds. [`expand`] turns it into jobs: every grid point
//! is compiled from the base curriculum with its values applied before M runs, then split
//! into one job per seed, each with a stable id derived from what it runs ([`id`]).
//! [`layout`] writes the jobs' plans and a manifest into a sweep directory; [`local`] runs
//! the jobs on this machine; [`slurm`] writes a job-array script for a Slurm cluster.
//!
//! Nothing here prints: progress comes back as events, failures as data.

pub mod compile;
pub mod expand;
pub mod front;
pub mod id;
pub mod layout;
pub mod local;
pub mod process;
pub mod slurm;
pub mod spec;

pub use compile::FromCompilation;
pub use expand::{expand, ExpandError, Expansion, Job, PlanCompiler, PointFailure};
pub use front::{load_sweep, prepare, LoadError, PrepareError};
pub use id::{job_id, JobId};
pub use layout::{JobPaths, Manifest, ManifestJob, SweepDir};
pub use local::{
    combined_report, run_local, sweep_here, Event, HereRun, JobOutcome, JobRunner, LocalSummary,
};
pub use process::{run_finished, ProcessRunner};
pub use slurm::{write_slurm, write_sweep_slurm, SlurmError, SlurmFiles, SlurmOptions};
pub use spec::{settings_text, AxisValue, GridPoint, Setting};
