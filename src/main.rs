//! `kcacc`: the command-line edge. Parses arguments (clap), calls the library, renders
//! diagnostics (miette); `cli::finish` chooses the exit code: 0 clean, 1 errors found, 2
//! usage or I/O, 130 interrupted.

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "kcacc",
    version,
    about = "Compile and run .kcac cross-task curricula (KCAC)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and check .kcac files; print every diagnostic.
    Check(cli::check::Args),
    /// Compile a curriculum into a JSON plan.
    Plan(cli::plan::PlanArgs),
    /// Print a curriculum's plan for people: one row per stage with the why of each value.
    Explain(cli::plan::ExplainArgs),
    /// Print the tasks' presence vectors and similarity matrix.
    Similarity(cli::plan::SimilarityArgs),
    /// Enumerate and rank curricula for a target task (the paper's G).
    Generate(cli::plan::GenerateArgs),
    /// Run one episode of a task in the built-in simulator: scripted, random, zero or a trained policy.
    Sim(cli::sim::Args),
    /// Draw an episode as an animated GIF: run with a policy, or from a `sim --trace` file.
    Render(cli::render::Args),
    /// Train a curriculum: every stage, every seed.
    Run(cli::run::Args),
    /// Plots and tables from run directories.
    Report(cli::report::Args),
    /// Expand, run or submit a sweep of curricula.
    Sweep(cli::sweep::Args),
    /// Rules (the paper's M) from experiments: `kcacc rules fit SWEEP_DIR...`.
    Rules(cli::rules::Args),
    /// Rewrite .kcac files in the canonical layout (`--check` for CI, `-` for editors).
    Fmt(cli::fmt::Args),
    /// The language server (LSP over stdio) for editors: diagnostics, hover, navigation.
    Lsp(cli::lsp::Args),
}

fn main() -> ExitCode {
    // candle's thread pool spins on 2-core machines (7-9x slower); one thread per process,
    // parallelism across seeds instead. Set before any pool is created.
    for var in ["CANDLE_NUM_THREADS", "RAYON_NUM_THREADS"] {
        if std::env::var_os(var).is_none() {
            std::env::set_var(var, "1");
        }
    }
    let cli = Cli::parse();
    if prints_a_finished_text(&cli.command) {
        end_quietly_on_closed_stdout();
    }
    let outcome = match cli.command {
        Command::Check(a) => cli::check::run(a),
        Command::Plan(a) => cli::plan::run_plan(a),
        Command::Explain(a) => cli::plan::run_explain(a),
        Command::Similarity(a) => cli::plan::run_similarity(a),
        Command::Generate(a) => cli::plan::run_generate(a),
        Command::Sim(a) => cli::sim::run(a),
        Command::Render(a) => cli::render::run(a),
        Command::Run(a) => cli::run::run(a),
        Command::Report(a) => cli::report::run(a),
        Command::Sweep(a) => cli::sweep::run(a),
        Command::Rules(a) => cli::rules::run(a),
        Command::Fmt(a) => cli::fmt::run(a),
        Command::Lsp(a) => cli::lsp::run(a),
    };
    cli::finish(outcome)
}

/// Commands whose output is a finished text: nothing is lost when its reader stops early.
/// Training (`run`, `sweep`) and the language server keep Rust's disposition (SIGPIPE
/// ignored, a closed pipe is an I/O error), so that a closed pipe cannot end a run before
/// its checkpoint.
fn prints_a_finished_text(command: &Command) -> bool {
    !matches!(
        command,
        Command::Run(_) | Command::Sweep(_) | Command::Lsp(_)
    )
}

/// `kcacc plan f.kcac | head` ends the way any Unix filter does when its reader goes away
/// (SIGPIPE, silently), instead of a panic in `print!` on the broken pipe.
#[cfg(unix)]
fn end_quietly_on_closed_stdout() {
    // SAFETY: sets the default disposition of one signal, before any thread is started
    // (clap's parsing is single-threaded and no pool exists yet); no handler is installed.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn end_quietly_on_closed_stdout() {}
