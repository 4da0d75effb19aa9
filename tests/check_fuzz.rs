//! Seeded mutations of the curricula/ files (byte flips, truncations, duplications,
//! deletions, inserted tokens): the checker never panics, and every file it rejects gets
//! at least one error located inside the text (so it renders), or an I/O error.

mod fuzz_support;

use fuzz_support::mutate;
use kcac::check;
use miette::{GraphicalReportHandler, GraphicalTheme};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

#[test]
fn mutated_curricula_never_crash_and_errors_are_located() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula");
    let sources = fuzz_support::sources();
    let handler =
        GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor()).with_width(80);
    let scratch = tempfile::tempdir().expect("tempdir");
    // The mutated file lives beside a pristine copy of paper.kcac, so imports resolve.
    std::fs::copy(dir.join("paper.kcac"), scratch.path().join("paper.kcac")).expect("copy");
    let (mut rejected, mut accepted) = (0, 0);
    let cases = 2000;
    for case in 0..cases {
        let mut rng = ChaCha8Rng::seed_from_u64(case);
        let (name, src) = &sources[rng.random_range(0..sources.len())];
        let bytes = mutate(&mut rng, src);
        let path = scratch.path().join(format!("case_{name}"));
        std::fs::write(&path, &bytes).expect("write");
        let out = check::check_files(std::slice::from_ref(&path));
        let errors: Vec<_> = out.diagnostics.iter().filter(|d| d.is_error()).collect();
        if out.files[0].program.is_some() {
            accepted += 1;
            assert!(errors.is_empty());
            continue;
        }
        rejected += 1;
        assert!(
            !errors.is_empty(),
            "case {case} ({name}): no program and no error"
        );
        for d in &errors {
            let file = d
                .file
                .as_ref()
                .unwrap_or_else(|| panic!("case {case}: unlocated {d}"));
            let label = d
                .primary
                .as_ref()
                .unwrap_or_else(|| panic!("case {case}: no span {d}"));
            assert!(
                label.span.end <= file.text.len(),
                "case {case}: span past the end: {d}"
            );
            assert!(
                file.text.is_char_boundary(label.span.start)
                    && file.text.is_char_boundary(label.span.end),
                "case {case}: {d}"
            );
        }
        let mut s = String::new();
        handler
            .render_report(&mut s, errors[0].to_report().as_ref())
            .expect("renders");
    }
    // The mutations must actually exercise both outcomes.
    assert!(
        rejected > cases / 2 && accepted > 0,
        "rejected {rejected}, accepted {accepted}"
    );
}
