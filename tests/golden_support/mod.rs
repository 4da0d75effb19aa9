//! The one bless switch for every golden file: `KCAC_BLESS=1 cargo test` rewrites golden
//! plans and sweep listings and accepts changed insta snapshots; under `CI=true` it is
//! ignored (CI checks, it never rewrites what it checks). Review the diff before committing.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::Path;

/// Whether this run may rewrite golden files.
pub fn bless() -> bool {
    let ci = std::env::var_os("CI").is_some_and(|v| v == "true");
    let asked = std::env::var_os("KCAC_BLESS").is_some_and(|v| v == "1");
    if asked && ci {
        eprintln!("KCAC_BLESS=1 is ignored under CI=true");
    }
    asked && !ci
}

/// Call first in a test that asserts insta snapshots: under [`bless`], insta writes the new
/// snapshots in place (its `INSTA_UPDATE=always`), so the same switch covers them.
pub fn snapshots() {
    if bless() {
        // insta reads its settings once, at the first assertion of the process; every
        // snapshot test calls this before asserting.
        std::env::set_var("INSTA_UPDATE", "always");
    }
}

/// `actual` against the golden file at `path`, byte for byte (rewritten under [`bless`]).
pub fn assert_golden(path: &Path, actual: &str) {
    if bless() {
        std::fs::write(path, actual).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        return;
    }
    let expected = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with KCAC_BLESS=1)", path.display()));
    assert!(
        expected == actual,
        "{} differs (review, then bless with KCAC_BLESS=1 cargo test):\n{actual}",
        path.display()
    );
}

/// Plans record the root file as given, so tests name files relative to the crate root,
/// the working directory `cargo test` gives every test binary (no test changes it).
pub fn assert_in_crate_root() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let here = std::env::current_dir().expect("a working directory");
    assert_eq!(
        here.canonicalize().ok(),
        root.canonicalize().ok(),
        "run these tests through `cargo test` (they expect the crate root as working directory)"
    );
}
