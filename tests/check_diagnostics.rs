//! One failing example per diagnostic code (tests/diagnostics/<group>-<name>.kcac is an
//! example of `kcac::<group>::<name>`), each checked and scheduled as `kcacc check` does
//! (`plan::check_and_schedule`), rendered by miette and pinned as a snapshot.

mod golden_support;
use kcac::check::codes::CODES;
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::path::{Path, PathBuf};

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The fixture's path relative to the crate root, so snapshots do not depend on where the
/// checkout lives.
fn relative(path: &Path) -> PathBuf {
    path.strip_prefix(manifest()).unwrap_or(path).to_path_buf()
}

fn expected_code(path: &Path) -> String {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .expect("utf-8 name");
    format!("kcac::{}", stem.replacen('-', "::", 1))
}

fn render(path: &Path) -> (String, Vec<&'static str>) {
    let out = kcac::plan::check_and_schedule(&[path.to_path_buf()]);
    let handler =
        GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor()).with_width(80);
    let mut text = String::new();
    for d in &out.diagnostics {
        handler
            .render_report(&mut text, d.to_report().as_ref())
            .expect("renders");
    }
    (text, out.diagnostics.iter().map(|d| d.code).collect())
}

#[test]
fn each_fixture_shows_its_code() {
    // Paths are given relative to the crate root (the test's working directory).
    golden_support::assert_in_crate_root();
    golden_support::snapshots();
    insta::glob!("diagnostics/*.kcac", |abs| {
        let path = relative(abs);
        let (text, codes) = render(&path);
        let want = expected_code(&path);
        assert!(
            codes.contains(&want.as_str()),
            "{} should report {want}, got {codes:?}\n{text}",
            path.display()
        );
        insta::assert_snapshot!(text);
    });
}

#[test]
fn every_code_has_a_fixture_and_every_fixture_a_code() {
    let dir = manifest().join("tests/diagnostics");
    let fixtures: Vec<String> = std::fs::read_dir(&dir)
        .expect("fixtures")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "kcac"))
        .map(|p| expected_code(&p))
        .collect();
    for (code, _) in CODES {
        // An unreadable root file cannot be a fixture; tests/check_cli.rs covers it.
        if *code == "kcac::io::read" {
            continue;
        }
        assert!(fixtures.iter().any(|f| f == code), "no fixture for {code}");
    }
    for f in &fixtures {
        assert!(
            CODES.iter().any(|(c, _)| c == f),
            "fixture for unlisted code {f}"
        );
    }
}
