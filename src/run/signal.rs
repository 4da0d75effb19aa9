//! The stop request shared by every seed: set by Ctrl-C / SIGTERM (installed by the CLI) or
//! programmatically; the executor checks it after every control step.
// The one layer of the library that talks to the terminal (see src/lib.rs).
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;

/// A cloneable "please stop" flag.
#[derive(Debug, Clone, Default)]
pub struct StopFlag {
    requested: Arc<AtomicBool>,
    signals: Arc<AtomicU32>,
}

impl StopFlag {
    pub fn new() -> StopFlag {
        StopFlag::default()
    }

    pub fn request(&self) {
        self.requested.store(true, Ordering::SeqCst);
    }

    pub fn is_requested(&self) -> bool {
        self.requested.load(Ordering::Relaxed)
    }

    /// Install a Ctrl-C / SIGTERM handler that requests a stop; a second signal exits the
    /// process at once (status 130) for a user who does not want to wait for the checkpoint.
    /// A process has one handler; installing again is an error.
    pub fn install_signal_handler(&self) -> Result<(), String> {
        let flag = self.clone();
        ctrlc::set_handler(move || {
            if flag.signals.fetch_add(1, Ordering::SeqCst) >= 1 {
                eprintln!("\nkcacc: second interrupt, exiting without a checkpoint");
                std::process::exit(130);
            }
            flag.request();
        })
        .map_err(|e| e.to_string())
    }
}
