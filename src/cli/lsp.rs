//! `kcacc lsp`: the language server on standard input and output (docs/editors.md). Exit 0
//! after the client's `shutdown` and `exit`, 2 when the protocol breaks down.

use super::{Failure, Outcome};

#[derive(clap::Args)]
pub struct Args {
    /// Speak LSP on standard input/output (the only transport; accepted for editors that
    /// pass it).
    #[arg(long)]
    pub stdio: bool,
}

pub fn run(_args: Args) -> Outcome {
    kcac::lsp::serve_stdio().map_err(|e| Failure::usage(format!("kcacc lsp: {e}")))
}
