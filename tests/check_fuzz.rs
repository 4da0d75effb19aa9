//! Seeded mutations of the curricula/ files (byte flips, truncations, duplications,
//! deletions, inserted tokens): the checker never panics, and every file it rejects gets
//! at least one error located inside the text (so it renders), or an I/O error.

use kcac::check;
use miette::{GraphicalReportHandler, GraphicalTheme};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    "=",
    "=>",
    "-",
    "+",
    "*",
    "/",
    ".",
    "..",
    "..=",
    "<",
    ">=",
    "==",
    "\"",
    "//",
    "/*",
    "*/",
    "///",
    "\r\n",
    "\n",
    " ",
    "0",
    "1e400",
    "0.45",
    "007",
    "when ",
    "else ",
    "not ",
    "and ",
    "component ",
    "task ",
    "extends ",
    "reward ",
    "success ",
    "episode ",
    "params ",
    "rules ",
    "similarity ",
    "curriculum ",
    "stage ",
    "for ",
    "until ",
    "at most ",
    "with ",
    "transfer ",
    "seeds ",
    "generate ",
    "import ",
    "scene ",
    "block_2",
    "tips",
    "goal1",
    "dist(",
    "overlap(",
    "init(",
    "delta(",
    "x",
    "\u{e9}",
    "\u{FEFF}",
];

fn mutate(rng: &mut ChaCha8Rng, src: &[u8]) -> Vec<u8> {
    let mut v = src.to_vec();
    for _ in 0..rng.random_range(1..=4) {
        let len = v.len().max(1);
        let at = rng.random_range(0..len).min(v.len());
        match rng.random_range(0..7) {
            0 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] ^= 1 << rng.random_range(0..8);
            }
            1 => v.truncate(at),
            2 => {
                let end = (at + rng.random_range(1..200)).min(v.len());
                let chunk = v[at..end].to_vec();
                let to = rng.random_range(0..=v.len());
                v.splice(to..to, chunk);
            }
            3 => {
                let end = (at + rng.random_range(1..40)).min(v.len());
                v.drain(at..end);
            }
            4 => {
                let t = TOKENS[rng.random_range(0..TOKENS.len())].as_bytes();
                v.splice(at..at, t.iter().copied());
            }
            5 => {
                let t = TOKENS[rng.random_range(0..TOKENS.len())].as_bytes();
                let end = (at + rng.random_range(1..8)).min(v.len());
                v.splice(at..end, t.iter().copied());
            }
            _ => v.insert(at, rng.random::<u8>()),
        }
    }
    v
}

#[test]
fn mutated_curricula_never_crash_and_errors_are_located() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula");
    let mut sources: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .expect("curricula/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "kcac"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).expect("read"),
            )
        })
        .collect();
    sources.sort();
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
