//! Running the `kcacc` binary from integration tests, as a user would from the project root.
#![allow(dead_code)] // each test binary uses its own subset

use std::process::{Command, Output};

/// `kcacc ARGS` in the project root, without colour.
pub fn kcacc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kcacc"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .output()
        .expect("kcacc runs")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Both streams, for assertion messages and searches.
pub fn text(o: &Output) -> String {
    format!("{}{}", stdout(o), stderr(o))
}
