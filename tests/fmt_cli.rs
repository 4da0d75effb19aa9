//! `kcacc fmt` from the command line: in place, `--check`, standard input, files with
//! errors left untouched, unreadable files.

mod cli_support;

use cli_support::{kcacc, stderr, stdout};
use std::io::Write;
use std::process::{Command, Stdio};

const MESSY: &str =
    "component  a=dist( tips,block_2 )\ntask t{reward=-1 a\nsuccess=a<0.1 // near\nepisode 2 s}\n";
const TIDY: &str = "component a = dist(tips, block_2)\ntask t { reward = -1 a\n  success = a < 0.1  // near\n  episode 2 s }\n";

#[test]
fn formats_in_place_and_check_lists_what_would_change() {
    let dir = tempfile::tempdir().unwrap();
    let messy = dir.path().join("messy.kcac");
    let tidy = dir.path().join("tidy.kcac");
    std::fs::write(&messy, MESSY).unwrap();
    std::fs::write(&tidy, TIDY).unwrap();
    let (m, t) = (messy.to_str().unwrap(), tidy.to_str().unwrap());

    let o = kcacc(&["fmt", "--check", m, t]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(stdout(&o), format!("{m}\n"));
    assert!(
        stderr(&o).contains("2 files: 1 would change"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        MESSY,
        "--check wrote"
    );

    let o = kcacc(&["fmt", m, t]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&messy).unwrap(), TIDY);
    assert_eq!(std::fs::read_to_string(&tidy).unwrap(), TIDY);
    // Nothing is left beside the files.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);

    let o = kcacc(&["fmt", "--check", m, t]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stdout(&o), "");
}

#[test]
fn standard_input_to_standard_output() {
    let o = fmt_stdin(&["fmt", "-"], MESSY);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stdout(&o), TIDY);
}

#[test]
fn a_file_with_errors_is_left_untouched_with_its_diagnostics() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.kcac");
    let text = "component  a = dist(tips,\n";
    std::fs::write(&bad, text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_kcacc"))
        .args(["fmt", "bad.kcac"])
        .current_dir(dir.path())
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(&bad).unwrap(), text);
    insta::assert_snapshot!("fmt_syntax_error", stderr(&o));

    // Standard input: nothing on stdout, the diagnostics on stderr, exit 1.
    let o = fmt_stdin(&["fmt", "-", "--format", "json"], text);
    assert_eq!(o.status.code(), Some(1));
    let line: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(line["code"], "kcac::parse::syntax");
    assert_eq!(line["file"], "<stdin>");
    assert_eq!(line["line"], 2);
}

#[test]
fn unreadable_inputs_exit_2() {
    let o = kcacc(&["fmt", "no/such/file.kcac"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("cannot read no/such/file.kcac"),
        "{}",
        stderr(&o)
    );
    let o = kcacc(&["fmt", "curricula"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("it is a directory"), "{}", stderr(&o));
    let o = kcacc(&["fmt", "-", "curricula/paper.kcac"]);
    assert_eq!(o.status.code(), Some(2));
    let dir = tempfile::tempdir().unwrap();
    let latin = dir.path().join("latin1.kcac");
    std::fs::write(&latin, b"// caf\xe9\ncomponent a = x\n").unwrap();
    let o = kcacc(&["fmt", latin.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("kcac::io::utf8"), "{}", stderr(&o));
}

#[test]
fn the_shipped_curricula_pass_the_check() {
    let mut args = vec!["fmt".to_string(), "--check".to_string()];
    let mut files: Vec<String> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/curricula"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "kcac"))
            .map(|p| format!("curricula/{}", p.file_name().unwrap().to_string_lossy()))
            .collect();
    files.sort();
    args.extend(files);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = kcacc(&args);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn a_file_with_checker_errors_is_left_untouched_but_stdin_still_formats() {
    // Valid syntax, an unknown name: the file is not rewritten and the diagnostic is shown;
    // an editor's buffer (`-`) is still formatted, as format-on-save wants.
    let messy_unknown = MESSY.replace("-1 a", "-1 nope");
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("unknown.kcac");
    std::fs::write(&f, &messy_unknown).unwrap();
    let o = kcacc(&["fmt", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("kcac::name::unknown"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not formatted (it has errors)"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&f).unwrap(), messy_unknown);

    let o = fmt_stdin(&["fmt", "-"], &messy_unknown);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stdout(&o), TIDY.replace("-1 a", "-1 nope"));
}

/// `kcacc ARGS` with `input` on standard input (stdout and stderr captured).
fn fmt_stdin(args: &[&str], input: &str) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_kcacc"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}
