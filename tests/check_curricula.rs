//! Every file in curricula/ checks clean, and the paper's model has the paper's numbers.

use kcac::check::{self, model};
use std::path::{Path, PathBuf};

fn curricula() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("curricula/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "kcac"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_curriculum_file_checks_clean() {
    let files = curricula();
    assert!(files.len() >= 7, "{files:?}");
    let out = check::check_files(&files);
    let shown: Vec<String> = out.diagnostics.iter().map(|d| d.to_string()).collect();
    assert!(out.diagnostics.is_empty(), "{shown:#?}");
    assert!(out.files.iter().all(|f| f.program.is_some()));
}

fn cosine(a: &[u8], b: &[u8]) -> f64 {
    let dot: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (*x as f64) * (*y as f64))
        .sum();
    let na: f64 = a.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
    let nb: f64 = b.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
    dot / (na * nb)
}

#[test]
fn the_paper_presence_vectors_and_similarities() {
    let p =
        check::load_program(&Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/paper.kcac"))
            .expect("paper.kcac checks");
    let names: Vec<&str> = p.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names[..8],
        ["end", "move", "vert", "goal1", "goal2", "dist", "hori", "vel"]
    );
    let presence = |task: &str| -> Vec<u8> {
        let used = p.task(task).expect("task").used_components();
        names.iter().map(|n| used.contains(n) as u8).collect()
    };
    // The paper's V_G, V_P, V_S (section 4.2) on the first eight components.
    assert_eq!(presence("grasp")[..8], [1, 1, 0, 1, 0, 1, 0, 0]);
    assert_eq!(presence("pick")[..8], [1, 0, 1, 1, 1, 0, 0, 0]);
    assert_eq!(presence("stack")[..8], [1, 0, 1, 1, 1, 0, 1, 1]);
    let r = |x: f64| (x * 1000.0).round() / 1000.0;
    assert_eq!(r(cosine(&presence("grasp"), &presence("stack"))), 0.408);
    assert_eq!(r(cosine(&presence("grasp"), &presence("pick"))), 0.5);
    assert_eq!(r(cosine(&presence("pick"), &presence("stack"))), 0.816);
    // The gated reward's negated inner gate carries a negative weight.
    let gated = p.task("stack_gated").expect("stack_gated");
    let text = format!("{:?}", gated.reward);
    assert!(text.contains("text: \"-125\""), "{text}");
    // Inherited fields: pick keeps grasp's success and episode, overrides goal_2.
    let pick = p.task("pick").expect("pick");
    assert_eq!(pick.episode.control_steps(&p.scene), 1666);
    assert_eq!(pick.placements.len(), 2);
    assert_eq!(pick.placements[0].entity, kcac::reward::Entity::Block1);
    // Rules: the paper's three arms, M(0.5) is the medium arm.
    let rules = p.rules_named("paper").expect("rules");
    let arm = &rules.arms[rules.arm_for(0.5).expect("covered")];
    assert_eq!(arm.after_episodes, Some(300));
    assert_eq!(
        arm.text,
        "similarity in 0.45..0.65 => after 300 episodes, next lr_1e4"
    );
    let lr = p.params_set("lr_1e4").expect("params");
    assert_eq!(lr.batch_size, Some(1024));
    assert_eq!(lr.buffer_size, Some(1_000_000));
    assert_eq!(
        lr.learning_rate.as_ref().map(|n| n.text.as_str()),
        Some("1e-4")
    );
    assert_eq!(
        lr.ent_coef,
        Some(model::EntCoef::Fixed {
            value: kcac::num::Num::parse("1e-3").unwrap()
        })
    );
}

#[test]
fn the_three_stage_curricula_resolve() {
    let p = check::load_program(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("curricula/three_stage.kcac"),
    )
    .expect("checks");
    assert_eq!(p.files.len(), 2);
    assert!(p.files[1].path.ends_with("paper.kcac"));
    let c = p
        .curriculum("grasp_pick_stack_by_rules")
        .expect("curriculum");
    assert_eq!(c.stages.len(), 3);
    assert!(c.stages[0].length.is_none());
    assert!(matches!(
        c.stages[2].length,
        Some(model::Length::Until {
            at_most: Some(2500),
            window: 50,
            ..
        })
    ));
    assert_eq!(c.seeds, [0, 1, 2, 3, 4]);
    let g = p.generate("for_stack").expect("generate");
    assert_eq!(
        (g.target.as_str(), g.from.len(), g.max_stages),
        ("stack", 2, Some(3))
    );
}
