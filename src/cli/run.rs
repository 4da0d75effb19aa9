use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Inputs.
    pub files: Vec<std::path::PathBuf>,
}

pub fn run(_args: Args) -> ExitCode {
    super::not_built("run")
}
