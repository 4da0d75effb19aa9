//! Any text as a `.kcac` root file: the parser and checker never panic; every diagnostic
//! renders; a file that checks compiles every curriculum it declares, and each plan's JSON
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
    let (program, diagnostics) = kcac::check::check_source(path, text);
    for d in &diagnostics {
        let mut out = String::new();
        miette::GraphicalReportHandler::new()
            .render_report(&mut out, d.to_report().as_ref())
            .expect("every diagnostic renders");
    }
    let Some(program) = program else {
        assert!(
            diagnostics.iter().any(|d| d.is_error()),
            "no program but no error"
        );
        return;
    };
    let names: Vec<String> = program.curricula.iter().map(|c| c.name.clone()).collect();
    let compilation = kcac::plan::Compilation::new(program, "root.kcac");
    for name in names {
        // A curriculum that checks may still fail to schedule; it must fail as data.
        if let Ok(plan) = compilation.plan(Some(&name)) {
            let json = kcac::plan::plan_to_json(&plan);
            let back = kcac::plan::parse_plan(&json, Path::new("root.json"))
                .expect("a plan's own JSON loads back");
            assert_eq!(kcac::plan::plan_to_json(&back), json, "the JSON round trip is exact");
        }
    }
});
