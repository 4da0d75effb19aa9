//! Any text as a `.kcac` root file: the parser, checker and schedule never panic; every
//! diagnostic renders; a file that checks clean (`kcac::plan::check_and_schedule_source`,
//! what `kcacc check` runs) compiles every curriculum it declares, and each plan's JSON
//! loads back (validated) as the same plan. `cargo fuzz run check fuzz/corpus` (see
//! fuzz/README.md).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // A path that resolves no import: imports are read from disk, and the corpus should
    // not depend on which files happen to exist.
    let path = Path::new("fuzz-input/none/root.kcac");
    let (compilation, diagnostics) = kcac::plan::check_and_schedule_source(path, text);
    for d in &diagnostics {
        let mut out = String::new();
        miette::GraphicalReportHandler::new()
            .render_report(&mut out, d.to_report().as_ref())
            .expect("every diagnostic renders");
    }
    let errors = diagnostics.iter().any(|d| d.is_error());
    let Some(compilation) = compilation else {
        assert!(errors, "no program but no error");
        return;
    };
    for name in compilation.curriculum_names() {
        // A curriculum of a file with errors may fail to schedule, as data; one of a clean
        // file must plan (what `kcacc check` calls clean, `kcacc plan` compiles).
        match compilation.plan(Some(&name)) {
            Ok(plan) => {
                let json = kcac::plan::plan_to_json(&plan);
                let back = kcac::plan::parse_plan(&json, Path::new("root.json"))
                    .expect("a plan's own JSON loads back");
                assert_eq!(kcac::plan::plan_to_json(&back), json, "the JSON round trip is exact");
            }
            Err(e) => assert!(errors, "checked clean, but `{name}` does not plan: {e}"),
        }
    }
});
