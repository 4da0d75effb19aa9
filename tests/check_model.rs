//! The checked model's semantics, file by file: lowering of rewards and expressions,
//! `extends`, rule coverage at the boundaries, transfer placement, units, imports.

use kcac::check::{self, model, Diagnostic, Program};
use kcac::reward::{Expr, RewardItem};
use std::path::{Path, PathBuf};

const LIB: &str = "component end = delta(dist(tips, block_2))\n\
                   component goal2 = overlap(block_2, goal_2)\n\
                   component hori = delta(dist_xy(block_2, goal_2))\n";

fn check(text: &str) -> (Option<Program>, Vec<Diagnostic>) {
    check::check_source(Path::new("test.kcac"), text)
}

fn ok(text: &str) -> Program {
    let (p, d) = check(text);
    let shown: Vec<String> = d.iter().map(|d| d.to_string()).collect();
    assert!(d.iter().all(|d| !d.is_error()), "{shown:#?}");
    p.expect("a program")
}

fn codes(text: &str) -> Vec<(&'static str, String)> {
    check(text)
        .1
        .into_iter()
        .map(|d| (d.code, d.message))
        .collect()
}

fn weights(items: &[RewardItem]) -> Vec<String> {
    let mut out = Vec::new();
    for i in items {
        match i {
            RewardItem::Term { weight, component } => {
                out.push(format!("{} {component}", weight.text))
            }
            RewardItem::Gate {
                then, otherwise, ..
            } => out.push(format!(
                "when[{}]else[{}]",
                weights(then).join(" "),
                weights(otherwise).join(" ")
            )),
        }
    }
    out
}

#[test]
fn reward_terms_and_negated_gates_lower_to_signed_weights() {
    let p = ok(&format!(
        "{LIB}task t {{ reward = -750 end - 2 * goal2 + goal2 * 0.5 + goal2 - when end > 0 {{ 125 hori }} else {{ -1 end - when end < 1 {{ 3 hori }} }}\n success = goal2 }}"
    ));
    let t = p.task("t").unwrap();
    assert_eq!(
        weights(&t.reward),
        [
            "-750 end",
            "-2 goal2",
            "0.5 goal2",
            "1 goal2",
            "when[-125 hori]else[1 end when[3 hori]else[]]"
        ]
    );
}

#[test]
fn expressions_lower_with_numbers_as_written_and_components_inlined() {
    let p = ok("component a = -0.5 * block_2.z\ncomponent b = a + 1e-3\n");
    let a = &p.component("a").unwrap().expr;
    let b = &p.component("b").unwrap().expr;
    // b = a + 1e-3, with a inlined.
    let Expr::Binary { lhs, rhs, .. } = b else {
        panic!("{b:?}")
    };
    assert_eq!(lhs.as_ref(), a);
    assert!(matches!(rhs.as_ref(), Expr::Num { value } if value.text == "1e-3"));
    // a = -0.5 * block_2.z, with the literal folded into the number -0.5 as written.
    let Expr::Binary { lhs, .. } = a else {
        panic!("{a:?}")
    };
    assert!(
        matches!(lhs.as_ref(), Expr::Num { value } if value.text == "-0.5" && value.value == -0.5)
    );
}

#[test]
fn extends_replaces_placements_in_place_and_inherits_the_rest() {
    let p = ok(&format!(
        "{LIB}task a {{ block_1 = goal_1  goal_2 = [0, 0, 0.1]  reward = 1 goal2  success = goal2 mean solved above 0.5  episode 1666 steps }}\n\
         task b extends a {{ block_2 = [0.01, 0.08, 0.0325] jitter 0.02  goal_2 = init(block_2) }}\n\
         task c extends b {{ reward = -750 end  episode 2 s }}"
    ));
    let c = p.task("c").unwrap();
    let entities: Vec<&str> = c.placements.iter().map(|x| x.entity.name()).collect();
    assert_eq!(entities, ["block_1", "goal_2", "block_2"]);
    assert!(
        matches!(c.placements[1].position, Expr::Call { .. }),
        "b's goal_2 replaced a's"
    );
    assert_eq!(
        c.placements[2].jitter.as_ref().map(|j| j.text.as_str()),
        Some("0.02")
    );
    assert_eq!(weights(&c.reward), ["-750 end"]);
    assert_eq!(c.success.reduce, model::Reduce::Mean);
    assert_eq!(c.success.solved_above.text, "0.5");
    assert_eq!(c.episode.control_steps(&p.scene), 166, "2 s at 83.3 Hz");
    assert_eq!(p.task("b").unwrap().episode.control_steps(&p.scene), 1666);
    assert_eq!(p.task("b").unwrap().extends.as_deref(), Some("a"));
}

#[test]
fn yaw_is_a_turn_in_degrees_from_0_to_180() {
    let p = ok(&format!(
        "{LIB}task a {{ block_2 = init(block_2) jitter 0.02 yaw 45  reward = 1 goal2  success = goal2 }}\n\
         task b {{ goal_2 = [0, 0, 0.1] yaw 180  reward = 1 goal2  success = goal2 }}"
    ));
    let a = &p.task("a").unwrap().placements[0];
    assert_eq!(a.jitter.as_ref().map(|j| j.text.as_str()), Some("0.02"));
    assert_eq!(a.yaw.as_ref().map(|y| y.text.as_str()), Some("45"));
    let b = &p.task("b").unwrap().placements[0];
    assert_eq!(
        (b.jitter.as_ref(), b.yaw.as_ref().map(|y| y.value)),
        (None, Some(180.0))
    );
    // A minus sign parses, so a negative turn is a range error, not a syntax one.
    for bad in ["-5", "181"] {
        let found = codes(&format!(
            "{LIB}task a {{ block_2 = init(block_2) yaw {bad}  reward = 1 goal2  success = goal2 }}"
        ));
        assert!(
            found
                .iter()
                .any(|(code, m)| *code == "kcac::value::range" && m.contains("`yaw`")),
            "{bad}: {found:?}"
        );
    }
    let found = codes(&format!(
        "{LIB}task a {{ block_2 = init(block_2) jitter -0.01  reward = 1 goal2  success = goal2 }}"
    ));
    assert!(
        found
            .iter()
            .any(|(code, m)| *code == "kcac::value::range" && m.contains("`jitter`")),
        "{found:?}"
    );
    // `yaw` comes after `jitter`, as the grammar writes it.
    let found = codes(&format!(
        "{LIB}task a {{ block_2 = init(block_2) yaw 5 jitter 0.02  reward = 1 goal2  success = goal2 }}"
    ));
    assert!(
        found
            .iter()
            .any(|(code, _)| code.starts_with("kcac::parse")),
        "{found:?}"
    );
}

#[test]
fn the_scene_sets_the_control_rate() {
    let p = ok(&format!("scene {{ physics_hz 500 skip_frame 5 }}\n{LIB}task t {{ reward = 1 goal2 success = goal2 }}"));
    assert_eq!((p.scene.physics_hz, p.scene.skip_frame), (500, 5));
    assert_eq!(
        p.task("t").unwrap().episode.control_steps(&p.scene),
        2000,
        "default 20 s at 100 Hz"
    );
}

fn rules(arms: &str) -> Vec<(&'static str, String)> {
    codes(&format!("params p {{ }}\nrules r {{ {arms} }}"))
}

#[test]
fn rule_coverage_at_the_boundaries() {
    assert!(rules("similarity <= 0.5 => next p  similarity > 0.5 => next p").is_empty());
    assert!(rules("similarity in [0, 1] => after 5 episodes").is_empty());
    assert!(rules("similarity in [0, 0.3) => next p  similarity in [0.3, 0.6] => next p  similarity in (0.6, 1] => next p").is_empty());
    assert_eq!(
        rules("similarity <= 0.5 => next p  similarity >= 0.5 => next p"),
        [(
            "kcac::rules::overlap",
            "similarity in {0.5} is covered by two arms of `r`".to_string()
        )]
    );
    assert_eq!(
        rules("similarity < 0.5 => next p  similarity > 0.5 => next p"),
        [(
            "kcac::rules::gap",
            "similarity in {0.5} is not covered by any arm of `r`".to_string()
        )]
    );
    assert_eq!(
        rules("similarity > 0 => next p"),
        [(
            "kcac::rules::gap",
            "similarity in {0} is not covered by any arm of `r`".to_string()
        )]
    );
    assert_eq!(
        rules("similarity < 0.9 => next p"),
        [(
            "kcac::rules::gap",
            "similarity in [0.9, 1] is not covered by any arm of `r`".to_string()
        )]
    );
    assert_eq!(
        rules("similarity < 1.5 => next p")[0].0,
        "kcac::value::range"
    );
    let both = rules(
        "similarity < 0.4 => next p  similarity in 0.3..0.7 => next p  similarity >= 0.8 => next p",
    );
    assert_eq!(
        both,
        [
            (
                "kcac::rules::overlap",
                "similarity in [0.3, 0.4) is covered by two arms of `r`".to_string()
            ),
            (
                "kcac::rules::gap",
                "similarity in [0.7, 0.8) is not covered by any arm of `r`".to_string()
            ),
        ]
    );
}

#[test]
fn rule_arms_keep_their_text_bounds_and_actions() {
    let p = ok("params p { }\nrules r {\n  similarity < 0.45 => after 60 episodes, next p // low\n  similarity >= 0.45 => next p\n}");
    let r = p.rules_named("r").unwrap();
    assert_eq!(
        r.arms[0].text,
        "similarity < 0.45 => after 60 episodes, next p"
    );
    assert_eq!(r.arms[0].loc.line, 3);
    assert!(!r.arms[0].hi.inclusive && r.arms[0].lo.inclusive);
    assert_eq!(r.arms[1].after_episodes, None);
    assert_eq!(r.arms[r.arm_for(0.45).unwrap()].loc.line, 4);
    assert_eq!(r.metric, model::SimilarityMetric::Cosine);
}

#[test]
fn transfer_on_the_stage_line_is_per_stage_and_on_its_own_line_curriculum_wide() {
    let p = ok(&format!(
        "{LIB}task t {{ reward = 1 goal2 success = goal2 }}\n\
         curriculum c {{\n  stage t for 5 episodes\n  stage t for 5 episodes transfer weights, buffer\n  transfer none\n  seeds [0, 3, 7]\n  evaluate never\n}}"
    ));
    let c = p.curriculum("c").unwrap();
    let per = c.stages[1].transfer.unwrap();
    assert!(per.weights && per.buffer && !per.alpha && !per.optimizer);
    let wide = c.transfer.unwrap();
    assert!(!wide.weights && !wide.buffer);
    assert_eq!(c.seeds, [0, 3, 7]);
    assert_eq!(c.evaluation.every_episodes, 0);
}

#[test]
fn params_values() {
    let p = ok("params p { ent_coef auto 0.1, target_entropy -9, learning_starts 0, hidden [64, 32, 16] }\nparams q { ent_coef auto }");
    let s = p.params_set("p").unwrap();
    assert_eq!(
        s.ent_coef,
        Some(model::EntCoef::Auto {
            init: kcac::num::Num::parse("0.1").unwrap()
        })
    );
    assert_eq!(
        s.target_entropy,
        Some(model::TargetEntropy::Value {
            value: kcac::num::Num::parse("-9").unwrap()
        })
    );
    assert_eq!(s.hidden, Some(vec![64, 32, 16]));
    assert_eq!(s.learning_starts, Some(0));
    assert_eq!(
        s.keys.iter().map(|(k, _)| k.as_str()).collect::<Vec<_>>(),
        ["ent_coef", "target_entropy", "learning_starts", "hidden"]
    );
    assert_eq!(
        p.params_set("q").unwrap().ent_coef,
        Some(model::EntCoef::Auto {
            init: kcac::num::Num::parse("1").unwrap()
        }),
        "`auto` alone starts at Stable-Baselines' 1"
    );
}

#[test]
fn several_errors_are_all_reported() {
    let found = codes(&format!(
        "{LIB}component bad = tips.z\ntask t {{ reward = 2 nope + dist(tips, block_1)\n success = block_2 }}\nparams p {{ gamma 1, tau 0 }}"
    ));
    let just: Vec<&str> = found.iter().map(|(c, _)| *c).collect();
    assert_eq!(
        just,
        [
            "kcac::type::mismatch",
            "kcac::name::unknown",
            "kcac::reward::term",
            "kcac::type::mismatch",
            "kcac::value::range",
            "kcac::value::range"
        ],
        "{found:#?}"
    );
}

#[test]
fn library_files_get_no_unused_warnings_but_entry_files_do() {
    assert!(check(&format!("{LIB}params p {{ }}")).1.is_empty());
    let found = codes(&format!("{LIB}task t {{ reward = 1 goal2 success = goal2 }}\ncurriculum c {{ stage t for 1 episode }}"));
    let just: Vec<&str> = found.iter().map(|(c, _)| *c).collect();
    // `end` and `hori` are declared here and used nowhere.
    assert_eq!(just, ["kcac::unused::component", "kcac::unused::component"]);
}

fn scratch(files: &[(&str, &str)]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in files {
        let p = dir.path().join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
    }
    let root = dir.path().join(files[0].0);
    (dir, root)
}

#[test]
fn imports_are_relative_loaded_once_and_ordered_first() {
    let (_d, root) = scratch(&[
        (
            "main.kcac",
            "import \"lib/a.kcac\"\nimport \"lib/b.kcac\"\ncomponent mine = time\n",
        ),
        ("lib/a.kcac", "import \"common.kcac\"\ncomponent a = time\n"),
        ("lib/b.kcac", "import \"common.kcac\"\ncomponent b = time\n"),
        ("lib/common.kcac", "component common = time\n"),
    ]);
    let p = check::load_program(&root).expect("checks");
    let names: Vec<&str> = p.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["common", "a", "b", "mine"]);
    assert_eq!(p.files.len(), 4);
    assert_eq!(p.files[0].path, root);
    let common = p.component("common").unwrap();
    assert!(p.file_of(common.loc).path.ends_with("lib/common.kcac"));
}

#[test]
fn a_name_declared_in_two_files_points_at_the_first() {
    let (_d, root) = scratch(&[
        ("main.kcac", "import \"lib.kcac\"\ncomponent x = time\n"),
        ("lib.kcac", "\ncomponent x = time\n"),
    ]);
    let d = check::load_program(&root).unwrap_err();
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].code, "kcac::name::duplicate");
    assert!(d[0].file.as_ref().unwrap().path.ends_with("main.kcac"));
    let help = d[0].help.as_deref().unwrap();
    assert!(help.contains("lib.kcac:2:11"), "{help}");
}

#[test]
fn errors_in_an_imported_file_are_reported_there_once() {
    let (_d, root) = scratch(&[
        ("a.kcac", "import \"lib.kcac\"\n"),
        ("b.kcac", "import \"lib.kcac\"\n"),
        ("lib.kcac", "component x = tips +\n"),
    ]);
    let out = check::check_files(&[root.clone(), root.with_file_name("b.kcac")]);
    assert_eq!(out.diagnostics.len(), 1, "{:?}", out.diagnostics);
    assert!(out.diagnostics[0]
        .file
        .as_ref()
        .unwrap()
        .path
        .ends_with("lib.kcac"));
    assert!(out.files.iter().all(|f| f.program.is_none()));
}

#[test]
fn import_paths_are_shown_without_dot_dot() {
    let (_d, root) = scratch(&[
        ("sub/main.kcac", "import \"../lib/x.kcac\"\n"),
        ("lib/x.kcac", "component x = time\n"),
    ]);
    let p = check::load_program(&root).expect("checks");
    let shown = p.files[1].name();
    assert!(
        shown.ends_with("/lib/x.kcac") && !shown.contains(".."),
        "{shown}"
    );
}

#[test]
fn contact_takes_two_different_blocks_and_is_a_vector() {
    ok(
        "component push = abs(contact(block_2, block_1).x) + abs(contact(block_2, block_1).y)\n\
        component weight = norm(contact(block_1, block_2))\n",
    );
    let bad = |text: &str| {
        let found = codes(text);
        assert!(
            found.iter().any(|(c, _)| *c == "kcac::type::mismatch"),
            "{text}: {found:?}"
        );
        found
    };
    let same = bad("component c = norm(contact(block_1, block_1))\n");
    assert!(
        same.iter().any(|(_, m)| m.contains("two different blocks")),
        "{same:?}"
    );
    let goal = bad("component c = norm(contact(block_2, goal_1))\n");
    assert!(
        goal.iter().any(|(_, m)| m.contains("argument 2")),
        "{goal:?}"
    );
    // A vector is not a reward term's scalar.
    bad("component c = contact(block_2, block_1) + 1\n");
}
