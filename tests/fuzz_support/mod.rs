//! The seeded mutation generator of the curricula/ files (byte flips, truncations,
//! duplications, deletions, inserted tokens), shared by the checker's fuzz test, the
//! formatter's properties and the language server's hostile-input test.
#![allow(dead_code)] // each test binary uses its own subset

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

pub const TOKENS: &[&str] = &[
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

pub fn mutate(rng: &mut ChaCha8Rng, src: &[u8]) -> Vec<u8> {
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

/// The shipped curricula, (file name, bytes), sorted by name.
pub fn sources() -> Vec<(String, Vec<u8>)> {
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
    sources
}

/// Mutation case `case`: which curriculum it mutates and the mutated bytes (the same
/// sequence as tests/check_fuzz.rs draws).
pub fn case(sources: &[(String, Vec<u8>)], case: u64) -> (String, Vec<u8>) {
    let mut rng = ChaCha8Rng::seed_from_u64(case);
    let (name, src) = &sources[rng.random_range(0..sources.len())];
    (name.clone(), mutate(&mut rng, src))
}

/// Hostile inputs, (file name, bytes, the code each must give): random bytes, Latin-1, deep
/// nesting, long sums, out-of-range numbers, unclosed comments, CRLF. `tests/check_cli.rs`
/// runs `kcacc check` on each; `tests/check_plans.rs` holds the front door's promise on them.
pub fn hostile() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let mut garbage = Vec::new();
    let mut x: u32 = 12345;
    for _ in 0..4096 {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        garbage.push((x >> 16) as u8);
    }
    vec![
        ("binary.kcac", garbage, "kcac::"),
        (
            "latin1.kcac",
            b"component caf\xe9 = 1\n".to_vec(),
            "kcac::io::utf8",
        ),
        (
            "deep.kcac",
            format!(
                "component c = {}1{}",
                "(".repeat(100_000),
                ")".repeat(100_000)
            )
            .into_bytes(),
            "kcac::limit::too_deep",
        ),
        (
            "unary.kcac",
            format!("component c = {}1", "-".repeat(100_000)).into_bytes(),
            "kcac::limit::too_deep",
        ),
        (
            "long_sum.kcac",
            format!("component c = 1{}", " + 1".repeat(100_000)).into_bytes(),
            "kcac::limit::too_deep",
        ),
        (
            "huge.kcac",
            b"component c = 1e400".to_vec(),
            "kcac::parse::number",
        ),
        (
            "hex.kcac",
            b"component c = 0x1F".to_vec(),
            "kcac::parse::syntax",
        ),
        (
            "comment.kcac",
            b"component c = 1 /* and then".to_vec(),
            "kcac::parse::unterminated_comment",
        ),
        (
            "crlf_error.kcac",
            b"component a = 1\r\ncomponent b = block_2.q\r\n".to_vec(),
            "kcac::type::field",
        ),
    ]
}
