//! `kcacc check` as a user runs it: exit codes, JSON lines, one-line I/O errors, and
//! hostile inputs that must give a located diagnostic and a non-zero exit, never a crash.

mod cli_support;
mod fuzz_support;
use cli_support::{kcacc, stderr};

use std::path::{Path, PathBuf};
use std::process::Output;

fn code(o: &Output) -> i32 {
    o.status.code().expect("exited, not killed by a signal")
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write temp file");
    p
}

#[test]
fn clean_files_exit_zero() {
    let o = kcacc(&[
        "check",
        "curricula/paper.kcac",
        "curricula/three_stage.kcac",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("checked 2 files: 0 errors, 0 warnings"));
}

#[test]
fn errors_exit_one_and_all_files_are_reported() {
    let o = kcacc(&[
        "check",
        "tests/diagnostics/type-field.kcac",
        "curricula/paper.kcac",
        "tests/diagnostics/name-unknown.kcac",
    ]);
    assert_eq!(code(&o), 1);
    let e = stderr(&o);
    assert!(
        e.contains("kcac::type::field") && e.contains("kcac::name::unknown"),
        "{e}"
    );
    assert!(e.contains("tests/diagnostics/type-field.kcac:1:"), "{e}");
    assert!(e.contains("checked 3 files: 2 errors, 0 warnings"), "{e}");
}

#[test]
fn warnings_pass_unless_denied() {
    let f = "tests/diagnostics/unused-component.kcac";
    assert_eq!(code(&kcacc(&["check", f])), 0);
    assert_eq!(code(&kcacc(&["check", "--deny-warnings", f])), 1);
}

#[test]
fn json_lines_carry_the_location() {
    let o = kcacc(&[
        "check",
        "--format",
        "json",
        "tests/diagnostics/type-field.kcac",
    ]);
    assert_eq!(code(&o), 1);
    let out = String::from_utf8(o.stdout).expect("utf-8");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1, "{out}");
    let v: serde_json::Value = serde_json::from_str(lines[0]).expect("json");
    assert_eq!(v["code"], "kcac::type::field");
    assert_eq!(v["severity"], "error");
    assert_eq!(v["file"], "tests/diagnostics/type-field.kcac");
    assert_eq!(
        (v["line"].as_u64(), v["column"].as_u64()),
        (Some(1), Some(25))
    );
    assert_eq!(
        (v["offset"].as_u64(), v["length"].as_u64()),
        (Some(24), Some(1))
    );
    assert!(v["help"].as_str().unwrap_or("").contains(".x"));
    assert!(o.stderr.is_empty(), "json mode keeps stderr quiet");
}

#[test]
fn a_missing_file_is_one_line_and_exit_two() {
    let o = kcacc(&["check", "no/such/file.kcac"]);
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    assert!(
        e.starts_with("error: no/such/file.kcac: no such file\n"),
        "{e}"
    );
    assert!(!e.contains("panicked") && !e.contains("backtrace"));
    // A directory is an I/O error too.
    assert_eq!(code(&kcacc(&["check", "curricula"])), 2);
}

#[test]
fn usage_errors_exit_two() {
    assert_eq!(code(&kcacc(&["check"])), 2);
    assert_eq!(
        code(&kcacc(&[
            "check",
            "--format",
            "xml",
            "curricula/paper.kcac"
        ])),
        2
    );
}

/// Each input must exit 1 with a located diagnostic (file:line:col in the output).
#[test]
fn hostile_inputs_are_located_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let cases = fuzz_support::hostile();
    for (name, bytes, want) in cases {
        let p = write(d, name, &bytes);
        let o = kcacc(&["check", p.to_str().expect("utf-8 path")]);
        let e = stderr(&o);
        assert_eq!(code(&o), 1, "{name}: {e}");
        assert!(e.contains(want), "{name}: wanted {want}: {e}");
        assert!(e.contains(&format!("{name}:")), "{name}: not located: {e}");
    }
    // CRLF line endings: the located line is the right one.
    let o = kcacc(&[
        "check",
        "--format",
        "json",
        d.join("crlf_error.kcac").to_str().expect("utf-8"),
    ]);
    let v: serde_json::Value =
        serde_json::from_slice(o.stdout.split(|b| *b == b'\n').next().expect("a line"))
            .expect("json");
    assert_eq!(
        (v["line"].as_u64(), v["column"].as_u64()),
        (Some(2), Some(23))
    );
}

#[test]
fn empty_and_comment_only_files_are_clean() {
    let dir = tempfile::tempdir().expect("tempdir");
    let a = write(dir.path(), "empty.kcac", b"");
    let b = write(
        dir.path(),
        "comments.kcac",
        b"// nothing\r\n/* at all */\r\n",
    );
    let o = kcacc(&[
        "check",
        a.to_str().expect("utf-8"),
        b.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

#[test]
fn a_50_mb_file_is_refused_quickly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let line = b"component c = dist(tips, block_2) // padding padding padding padding\n";
    let mut big = Vec::with_capacity(50 << 20);
    while big.len() < 50 << 20 {
        big.extend_from_slice(line);
    }
    let p = write(dir.path(), "big.kcac", &big);
    let o = kcacc(&["check", p.to_str().expect("utf-8")]);
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    assert!(
        e.contains("file too large (50.0 MiB; the limit is 16 MiB)"),
        "{e}"
    );
}
