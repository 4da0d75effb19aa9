//! Hand-built plans for the simulator tests (no compiler needed).
#![allow(dead_code)]

use kcac::num::Num;
use kcac::plan::*;
use kcac::reward::{Axis, BinaryOp, Builtin, Entity, Expr, RewardItem, UnaryOp};

pub fn num(x: &str) -> Expr {
    Expr::Num {
        value: Num::parse(x).unwrap(),
    }
}
pub fn ent(e: Entity) -> Expr {
    Expr::Entity { entity: e }
}
pub fn call(c: Builtin, args: Vec<Expr>) -> Expr {
    Expr::Call { call: c, args }
}
pub fn bin(op: BinaryOp, l: Expr, r: Expr) -> Expr {
    Expr::Binary {
        binary: op,
        lhs: Box::new(l),
        rhs: Box::new(r),
    }
}
pub fn vec3(x: &str, y: &str, z: &str) -> Expr {
    Expr::Vec3 {
        items: vec![num(x), num(y), num(z)],
    }
}
pub fn field(e: Expr, axis: Axis) -> Expr {
    Expr::Field {
        of: Box::new(e),
        axis,
    }
}
pub fn term(w: &str, c: &str) -> RewardItem {
    RewardItem::Term {
        weight: Num::parse(w).unwrap(),
        component: c.to_string(),
    }
}
pub fn place(entity: Entity, position: Expr) -> Placement {
    Placement {
        entity,
        position,
        jitter_xy: None,
        yaw_deg: None,
    }
}

/// The paper's reward basis (Eq. 6), as the language draft writes it.
pub fn components() -> Vec<Component> {
    let c = |name: &str, expr: Expr| Component {
        name: name.into(),
        doc: None,
        expr,
    };
    let b2 = || ent(Entity::Block2);
    let g2 = || ent(Entity::Goal2);
    vec![
        c(
            "end",
            call(
                Builtin::Delta,
                vec![call(Builtin::Dist, vec![ent(Entity::Tips), b2()])],
            ),
        ),
        c(
            "vert",
            call(
                Builtin::Delta,
                vec![call(
                    Builtin::Abs,
                    vec![bin(
                        BinaryOp::Sub,
                        field(b2(), Axis::Z),
                        field(g2(), Axis::Z),
                    )],
                )],
            ),
        ),
        c(
            "hori",
            call(
                Builtin::Delta,
                vec![call(Builtin::DistXy, vec![b2(), g2()])],
            ),
        ),
        c(
            "goal1",
            call(
                Builtin::Overlap,
                vec![ent(Entity::Block1), ent(Entity::Goal1)],
            ),
        ),
        c("goal2", call(Builtin::Overlap, vec![b2(), g2()])),
        c(
            "vel",
            Expr::Unary {
                unary: UnaryOp::Neg,
                arg: Box::new(call(
                    Builtin::Norm,
                    vec![call(Builtin::Delta, vec![ent(Entity::JointVel)])],
                )),
            },
        ),
    ]
}

pub fn task(name: &str, placements: Vec<Placement>, episode_steps: u32) -> Task {
    Task {
        name: name.into(),
        doc: None,
        presence: vec![1, 1, 1, 1, 1, 1],
        placements,
        reward: vec![
            term("-750", "end"),
            term("-250", "vert"),
            term("-125", "hori"),
            term("0.5", "goal1"),
            term("1", "goal2"),
            term("0.005", "vel"),
        ],
        reward_scale: 0.012,
        success: Success {
            expr: call(
                Builtin::Overlap,
                vec![ent(Entity::Block2), ent(Entity::Goal2)],
            ),
            reduce: Reduce::Last,
            solved_above: Num::parse("0.9").unwrap(),
        },
        episode_steps,
    }
}

/// The paper's stack task (curricula/paper.kcac): block_1 on goal_1, goal_2 one block above.
pub fn stack_task(episode_steps: u32) -> Task {
    task(
        "stack",
        vec![
            place(Entity::Block1, ent(Entity::Goal1)),
            place(
                Entity::Goal2,
                bin(BinaryOp::Add, ent(Entity::Goal1), vec3("0", "0", "0.065")),
            ),
        ],
        episode_steps,
    )
}

pub fn plan_with(tasks: Vec<Task>) -> Plan {
    let names: Vec<String> = tasks.iter().map(|t| t.name.clone()).collect();
    Plan {
        kcac_plan: PLAN_VERSION,
        source: Source {
            file: "hand-built".into(),
            sha256: String::new(),
        },
        curriculum: "test".into(),
        doc: None,
        scene: Scene {
            physics_hz: 250,
            skip_frame: 3,
            control_dt: 0.012,
            action: Default::default(),
            action_rate: None,
        },
        basis: components().into_iter().map(|c| c.name).collect(),
        components: components(),
        similarity: Similarity {
            metric: "cosine".into(),
            tasks: names.clone(),
            matrix: vec![vec![1.0; names.len()]; names.len()],
        },
        tasks,
        stages: vec![],
        seeds: vec![0],
        evaluation: Evaluation {
            every_episodes: 0,
            episodes: 0,
        },
    }
}

pub fn stack_plan(episode_steps: u32) -> Plan {
    plan_with(vec![stack_task(episode_steps)])
}
