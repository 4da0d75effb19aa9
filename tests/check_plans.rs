//! The front door's promise (`plan::check_and_schedule`, what `kcacc check` and the language
//! server run): every file it calls clean plans every one of its curricula — by the path
//! `kcacc plan` takes (`plan::load_compilation`, then each curriculum's plan) — and
//! schedules every grid point of every sweep; and what it does not call clean, `kcacc plan`
//! refuses. Held over the shipped curricula (`curricula/`), every `.kcac` file the tests
//! hold (failing examples, golden cases, sweep errors, fixtures), the fuzz corpus when one
//! is on disk (`fuzz/corpus/`, `fuzz/artifacts/`: seeded from the first two, not
//! committed), the hostile inputs of `tests/check_cli.rs`, and seeded mutations of the
//! curricula (the generator of `tests/check_fuzz.rs` and the language server's
//! hostile-input test).

mod cli_support;
mod fuzz_support;

use kcac::plan;
use std::path::{Path, PathBuf};

#[derive(Debug, Default)]
struct Tally {
    files: usize,
    clean: usize,
    /// Passed by the checker, stopped by the schedule (what `check` used to call clean).
    by_schedule: usize,
    curricula: usize,
    points: usize,
}

/// The promise for one file; `Err` says how it is broken.
fn holds(path: &Path, tally: &mut Tally) -> Result<(), String> {
    let shown = path.display();
    let out = plan::check_and_schedule(&[path.to_path_buf()]);
    tally.files += 1;
    let file = &out.files[0];
    let errors = out.error_count();
    if file.clean != (errors == 0) {
        return Err(format!(
            "{shown}: clean is {} with {errors} errors",
            file.clean
        ));
    }
    let loaded = plan::load_compilation(path);
    if file.compilation.is_some() && !file.clean {
        tally.by_schedule += 1;
    }
    if !file.clean {
        return match loaded {
            Err(_) => Ok(()),
            Ok(_) => Err(format!("{shown}: check reports errors, plan accepts it")),
        };
    }
    tally.clean += 1;
    let loaded = loaded.map_err(|f| format!("{shown}: checks clean, plan refuses it:\n{f}"))?;
    let c = &loaded.compilation;
    for name in c.curriculum_names() {
        loaded.plan(Some(&name)).map_err(|f| {
            format!("{shown}: checks clean, but curriculum `{name}` does not plan:\n{f}")
        })?;
        tally.curricula += 1;
    }
    for sweep in &c.program.sweeps {
        let base = c
            .program
            .curricula
            .iter()
            .find(|x| x.name == sweep.curriculum)
            .ok_or_else(|| format!("{shown}: sweep `{}` has no base", sweep.name))?;
        for point in sweep.points() {
            let mut cur = base.clone();
            plan::grid::apply(sweep, &point, &mut cur)
                .map_err(|e| format!("{shown}: sweep `{}`: {e:?}", sweep.name))?;
            c.schedule(&cur).map_err(|e| {
                format!(
                    "{shown}: checks clean, but sweep `{}` point {} does not schedule: {e}",
                    sweep.name, point.index
                )
            })?;
            tally.points += 1;
        }
    }
    Ok(())
}

/// Every `.kcac` file under `dir` (with `any`, every file: a fuzz corpus names its inputs
/// by content hash), recursively, sorted; none when `dir` is not there.
fn files_under(dir: &Path, any: bool) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if any || p.extension().is_some_and(|x| x == "kcac") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_file_that_checks_clean_plans_every_curriculum() {
    // Relative to the crate root, as a user types them (plans record the path as given).
    let mut files = files_under(Path::new("curricula"), false);
    let shipped = files.len();
    files.extend(files_under(Path::new("tests"), false));
    // What `scripts/fuzz.sh` left here, if it ran (not committed).
    files.extend(files_under(Path::new("fuzz/corpus"), true));
    files.extend(files_under(Path::new("fuzz/artifacts"), true));
    let mut tally = Tally::default();
    let failures: Vec<String> = files
        .iter()
        .filter_map(|f| holds(f, &mut tally).err())
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    eprintln!("on disk: {tally:?} ({shipped} shipped)");
    assert!(shipped >= 7 && tally.files >= shipped + 60, "{tally:?}");
    // Every shipped file is clean, and the suite has curricula and sweeps to plan.
    assert!(tally.curricula >= 40 && tally.points >= 30, "{tally:?}");
}

#[test]
fn hostile_and_mutated_inputs_keep_the_promise() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Mutations sit beside pristine copies of the curricula, so their imports resolve.
    let sources = fuzz_support::sources();
    for (name, bytes) in &sources {
        std::fs::write(dir.path().join(name), bytes).expect("write");
    }
    let mut tally = Tally::default();
    let mut failures = Vec::new();
    for (name, bytes, _) in fuzz_support::hostile() {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).expect("write");
        failures.extend(holds(&p, &mut tally).err());
    }
    let hostile = tally.files;
    let cases = 1000;
    for case in 0..cases {
        let (name, bytes) = fuzz_support::case(&sources, case);
        let p = dir.path().join(format!("case_{name}"));
        std::fs::write(&p, bytes).expect("write");
        failures.extend(
            holds(&p, &mut tally)
                .map_err(|e| format!("case {case}: {e}"))
                .err(),
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    eprintln!("hostile and mutated: {tally:?} ({hostile} hostile, {cases} mutations)");
    // The mutations must reach both sides of the promise.
    assert!(tally.clean > 50 && tally.curricula > 50, "{tally:?}");
}

/// The byte ranges of `WORD <digits> episodes` in `text` (with the `, ` that follows, for
/// `after`), so that a variant can drop one.
fn lengths(text: &str, word: &str) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = text[from..].find(word) {
        let start = from + k;
        let rest = &text[start + word.len()..];
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        if digits > 0 && rest[digits..].starts_with(" episodes") {
            let mut end = start + word.len() + digits + " episodes".len();
            if word == "after " && text[end..].starts_with(", ") {
                end += 2;
            }
            out.push(start..end);
        }
        from = start + word.len();
    }
    out
}

/// Inputs aimed at the schedule: the shipped curricula with one rule arm's `after N
/// episodes` dropped (every file beside it checked, so its importers see the change), or one
/// stage's `for N episodes` dropped. Some of them the checker passes and only the schedule
/// stops — what `kcacc check` used to call clean and `kcacc plan` refused.
#[test]
fn curricula_without_a_written_or_derived_length_keep_the_promise() {
    let sources = fuzz_support::sources();
    let mut tally = Tally::default();
    let mut failures = Vec::new();
    let mut variants = 0;
    for (i, (name, bytes)) in sources.iter().enumerate() {
        let text = String::from_utf8(bytes.clone()).expect("utf-8");
        let drops = lengths(&text, "after ")
            .into_iter()
            .map(|r| (r, true))
            .chain(lengths(&text, " for ").into_iter().map(|r| (r, false)));
        for (range, importers) in drops {
            variants += 1;
            let dir = tempfile::tempdir().expect("tempdir");
            for (j, (other, b)) in sources.iter().enumerate() {
                if j != i {
                    std::fs::write(dir.path().join(other), b).expect("write");
                }
            }
            let variant = format!("{}{}", &text[..range.start], &text[range.end..]);
            std::fs::write(dir.path().join(name), variant).expect("write");
            let checked: Vec<PathBuf> = if importers {
                sources.iter().map(|(n, _)| dir.path().join(n)).collect()
            } else {
                vec![dir.path().join(name)]
            };
            for p in checked {
                if let Err(e) = holds(&p, &mut tally) {
                    failures.push(format!("{name} without `{}`: {e}", &text[range.clone()]));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    eprintln!("{variants} variants: {tally:?}");
    assert!(tally.by_schedule > 0 && tally.clean > 0, "{tally:?}");
}

/// The reproduction of the defect: a rules arm without `after` fires for a stage without a
/// length. `kcacc check` and `kcacc plan` now refuse it alike, with the same typed code.
#[test]
fn check_and_plan_agree_on_an_arm_without_a_length() {
    let file = "tests/diagnostics/schedule-no_length.kcac";
    let check = cli_support::kcacc(&["check", file]);
    let plan_ = cli_support::kcacc(&["plan", file]);
    for (what, o) in [("check", &check), ("plan", &plan_)] {
        let e = cli_support::stderr(o);
        assert_eq!(o.status.code(), Some(1), "{what}: {e}");
        assert!(e.contains("kcac::schedule::no_length"), "{what}: {e}");
        assert!(!e.contains("kcac::plan::schedule"), "{what}: {e}");
    }
    assert!(cli_support::stderr(&check).contains("checked 1 file: 1 error, 0 warnings"));
}

/// A sweep whose base curriculum schedules, but one of whose grid points does not.
#[test]
fn a_grid_point_that_does_not_schedule_is_reported_by_check() {
    let dir = tempfile::tempdir().expect("tempdir");
    let lib = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/diagnostics/support/lib.kcac");
    std::fs::copy(lib, dir.path().join("lib.kcac")).expect("copy");
    let text = "import \"lib.kcac\"
rules late {
  similarity < 0.5 => after 60 episodes
  similarity >= 0.5 => next lr
}
curriculum c {
  rules paper
  stage grasp
  stage stack for 100 episodes
}
sweep g {
  curriculum c
  stage stack for [100, 200] episodes
  rules [paper, late]
}
";
    let path = dir.path().join("grid.kcac");
    std::fs::write(&path, text).expect("write");
    let out = plan::check_and_schedule(std::slice::from_ref(&path));
    let shown: Vec<String> = out
        .diagnostics
        .iter()
        .map(|d| format!("{}: {}", d.code, d.message))
        .collect();
    assert_eq!(out.error_count(), 1, "{shown:#?}");
    let d = out
        .diagnostics
        .iter()
        .find(|d| d.is_error())
        .expect("the error");
    assert_eq!(d.code, "kcac::schedule::no_length");
    assert!(
        d.message.starts_with(
            "sweep `g`, grid points `stack.episodes=100 rules=late`, `stack.episodes=200 rules=late`: stage `grasp` has no length"
        ),
        "{}",
        d.message
    );
    let labels: Vec<&str> = d
        .primary
        .iter()
        .chain(&d.secondary)
        .map(|l| l.text.as_str())
        .collect();
    assert_eq!(
        labels.len(),
        3,
        "the stage, the arm and the sweep: {labels:?}"
    );
    // The base curriculum itself plans; `kcacc plan` refuses the file as `check` does.
    assert!(plan::load_compilation(&path).is_err());
}
