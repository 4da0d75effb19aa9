//! Shared by the sweep tests: hand-built plans and a fake compiler, so that expansion, ids,
//! layout and the runners are tested without the language front end.
#![allow(dead_code)]

use kcac::check::model::{Loc, Sweep, SweepAxis, SweepAxisKind};
use kcac::num::Num;
use kcac::plan::*;
use kcac::reward::{Entity, Expr, RewardItem};
use kcac::sweep::{AxisValue, GridPoint};

pub fn num(t: &str) -> Num {
    Num::parse(t).unwrap()
}

/// The built-in default with another name and learning rate.
pub fn params(name: &str, lr: &str) -> Params {
    Params {
        name: name.into(),
        learning_rate: num(lr),
        ..kcac::check::model::builtin_default()
    }
}

fn task(name: &str) -> Task {
    Task {
        name: name.into(),
        doc: Some(format!("the {name} task")),
        presence: vec![1],
        placements: vec![],
        reward: vec![RewardItem::Term {
            weight: num("1"),
            component: "c".into(),
        }],
        reward_scale: 0.012,
        success: Success {
            expr: Expr::Entity {
                entity: Entity::Block2,
            },
            reduce: Reduce::Last,
            solved_above: num("0.9"),
        },
        episode_steps: 1666,
    }
}

/// A stage as the fake compiler builds it: (task, episodes, params set, learning rate).
pub fn stage(task: &str, episodes: u32, params_name: &str, lr: &str, line: u32) -> Stage {
    Stage {
        task: task.into(),
        transition: Transition::Episodes { episodes },
        max_episodes: episodes,
        max_steps: u64::from(episodes) * 1666,
        params: params(params_name, lr),
        transfer: Transfer::default(),
        provenance: vec![Provenance {
            field: "length".into(),
            origin: Origin::Explicit { line, file: None },
            filled_from_default: vec![],
        }],
    }
}

pub fn plan(stages: Vec<Stage>, seeds: Vec<u64>) -> Plan {
    Plan {
        kcac_plan: PLAN_VERSION,
        source: Source {
            file: "curricula/x.kcac".into(),
            sha256: "ab".repeat(32),
        },
        curriculum: "grasp_stack".into(),
        doc: None,
        scene: Scene {
            physics_hz: 250,
            skip_frame: 3,
            control_dt: 0.012,
            action: Default::default(),
            action_rate: None,
        },
        basis: vec!["c".into()],
        components: vec![Component {
            name: "c".into(),
            doc: None,
            expr: Expr::Num { value: num("1") },
        }],
        tasks: vec![task("grasp"), task("stack")],
        similarity: Similarity {
            metric: "cosine".into(),
            tasks: vec!["grasp".into(), "stack".into()],
            matrix: vec![vec![1.0, 0.4], vec![0.4, 1.0]],
        },
        stages,
        seeds,
        evaluation: Evaluation {
            every_episodes: 0,
            episodes: 0,
        },
    }
}

/// The learning rate a fake params set stands for.
pub fn lr_of(set: &str) -> &'static str {
    match set {
        "lr_1e4" => "1e-4",
        "lr_5e5" => "5e-5",
        "lr_1e5" => "1e-5",
        _ => "1e-4",
    }
}

/// The Figures 6–8 grid: grasp length × stack params, seeds 0..3.
pub fn grasp_stack_spec(lengths: Vec<u32>, sets: &[&str], seeds: Vec<u64>) -> Sweep {
    Sweep {
        name: "grasp_stack_grid".into(),
        doc: None,
        loc: Loc::line(10),
        curriculum: "grasp_stack".into(),
        axes: vec![
            SweepAxis {
                loc: Loc::line(12),
                kind: SweepAxisKind::StageEpisodes {
                    stage: 0,
                    task: "grasp".into(),
                    values: lengths,
                },
            },
            SweepAxis {
                loc: Loc::line(13),
                kind: SweepAxisKind::StageParams {
                    stage: 1,
                    task: "stack".into(),
                    values: sets.iter().map(|s| s.to_string()).collect(),
                },
            },
        ],
        seeds: Some(seeds),
    }
}

/// A compiler for two-stage grasp → stack curricula: stage lengths and params from the
/// point; a length of 0 is refused the way the real compiler would.
pub fn fake_compile(spec: &Sweep, point: &GridPoint) -> Result<Plan, Vec<String>> {
    let mut grasp = 60u32;
    let mut stack_set = "lr_1e4".to_string();
    for (axis, value) in spec.axes.iter().zip(&point.values) {
        match (&axis.kind, value) {
            (SweepAxisKind::StageEpisodes { .. }, AxisValue::Episodes(n)) => grasp = *n,
            (SweepAxisKind::StageParams { .. }, AxisValue::Params(p)) => stack_set = p.clone(),
            _ => {}
        }
    }
    if grasp == 0 {
        return Err(vec![
            "line 12: stage `grasp` runs for 0 episodes; a stage needs at least one".into(),
        ]);
    }
    Ok(plan(
        vec![
            stage("grasp", grasp, "lr_1e4", "1e-4", 3),
            stage("stack", 2500, &stack_set, lr_of(&stack_set), 4),
        ],
        spec.seeds.clone().unwrap_or_else(|| vec![0]),
    ))
}
