use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct PlanArgs {
    pub file: PathBuf,
}
#[derive(clap::Args)]
pub struct ExplainArgs {
    pub file: PathBuf,
}
#[derive(clap::Args)]
pub struct SimilarityArgs {
    pub file: PathBuf,
}
#[derive(clap::Args)]
pub struct GenerateArgs {
    pub file: PathBuf,
}

pub fn run_plan(_a: PlanArgs) -> ExitCode {
    super::not_built("plan")
}
pub fn run_explain(_a: ExplainArgs) -> ExitCode {
    super::not_built("explain")
}
pub fn run_similarity(_a: SimilarityArgs) -> ExitCode {
    super::not_built("similarity")
}
pub fn run_generate(_a: GenerateArgs) -> ExitCode {
    super::not_built("generate")
}
