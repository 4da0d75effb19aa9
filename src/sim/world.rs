//! The rapier3d world: floor, arena wall, three fingers (one 3-DoF multibody each), two
//! blocks; the benchmark's PD law applied as joint torques at every physics step.
//!
//! Rapier works in f32 with glam types; our kinematics and the snapshot are f64. The world is
//! rebuilt from scratch at every reset, which keeps replays bit-identical (rapier is
//! deterministic for the same insertion order on the same build).

use super::layout::{CubePose, Layout, BLOCK_MASS, BLOCK_SIZE, WALL_HEIGHT, WALL_INNER_RADIUS};
use super::robot::{self, FINGERS, JOINTS, JOINTS_PER_FINGER};
use crate::env::EnvError;
use crate::reward::{BlockState, GoalState, Observables};
use rapier3d::parry;
use rapier3d::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Timing of the world: physics rate and physics steps per control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Physics steps per second (the benchmark: 250).
    pub physics_hz: u32,
    /// Physics steps per control step (the benchmark's baselines: 3).
    pub skip_frame: u32,
    /// Rapier solver iterations (substeps) per physics step: contact and joint accuracy
    /// against speed (every substep recomputes the fingers' dynamics).
    pub solver_iterations: usize,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            physics_hz: 250,
            skip_frame: 3,
            solver_iterations: tuning::SOLVER_ITERATIONS,
        }
    }
}

impl SimConfig {
    /// Seconds per control step.
    pub fn control_dt(&self) -> f64 {
        self.skip_frame as f64 / self.physics_hz as f64
    }

    fn validate(&self) -> Result<(), EnvError> {
        if !(50..=2000).contains(&self.physics_hz) {
            return Err(EnvError::Setup {
                what: format!(
                    "physics_hz {} is outside the supported 50..=2000",
                    self.physics_hz
                ),
            });
        }
        if !(1..=100).contains(&self.skip_frame) {
            return Err(EnvError::Setup {
                what: format!("skip_frame {} is outside 1..=100", self.skip_frame),
            });
        }
        if !(1..=64).contains(&self.solver_iterations) {
            return Err(EnvError::Setup {
                what: format!(
                    "solver_iterations {} is outside 1..=64",
                    self.solver_iterations
                ),
            });
        }
        Ok(())
    }
}

/// Contact and solver settings (see docs/simulator.md for why these values).
mod tuning {
    /// Lateral friction of the blocks (the benchmark's value).
    pub const BLOCK_FRICTION: f32 = 1.0;
    /// Friction of the finger links; combined with the block's by taking the product, as
    /// PyBullet does. The benchmark's 0.1 cannot hold a block with rapier's stiff point
    /// contacts (docs/simulator.md, friction note).
    pub const FINGER_FRICTION: f32 = 0.5;
    /// Friction of the floor (PyBullet's default); product with the block's.
    pub const FLOOR_FRICTION: f32 = 0.5;
    /// Substeps per physics step; each recomputes the multibodies' dynamics, the bulk of
    /// the cost. Rapier's default is 4; the tests and the scripted stacking pass at 2.
    pub const SOLVER_ITERATIONS: usize = 2;
    /// Rapier's tolerances scale with this; the scene is a few centimetres across.
    pub const LENGTH_UNIT: f32 = 0.1;
    /// Blocks penetrating anything deeper than this at reset are refused.
    pub const SPAWN_TOLERANCE: f32 = 0.001;
    /// Polygon sides of the arena wall (the benchmark's mesh has 38).
    pub const WALL_SIDES: usize = 38;
}

#[derive(Debug, Clone, Copy)]
struct Finger {
    /// Link bodies: upper, middle, lower (the lower one carries the fingertip).
    links: [RigidBodyHandle; 3],
    joints: [MultibodyJointHandle; 3],
    /// The lower link's colliders (its capsule and the fingertip ball): what touches a
    /// block when the finger presses on it.
    distal: [ColliderHandle; 2],
}

/// The simulated TriFinger two-block world.
pub struct World {
    config: SimConfig,
    physics: PhysicsWorld,
    fingers: [Finger; FINGERS],
    blocks: [RigidBodyHandle; 2],
    block_colliders: [ColliderHandle; 2],
    goals: [CubePose; 2],
    /// Joint targets of the current control step (rad).
    targets: [f64; JOINTS],
    joint_pos: [f64; JOINTS],
    joint_vel: [f64; JOINTS],
    /// Joint torques applied at the last physics step (N·m).
    torques: [f64; JOINTS],
    /// Contact force each finger's lower link exerts on each block, summed over the
    /// physics steps of the current control step (N, world frame; see `accumulate_forces`).
    tip_force_sum: [[[f64; 3]; 2]; FINGERS],
    /// Contact force block_2 exerts on block_1, summed likewise.
    block_force_sum: [f64; 3],
    tip_force_steps: u32,
    control_steps: u64,
    physics_steps: u64,
    /// Set when the physics failed; only a reset clears it.
    diverged: bool,
}

fn vec3(a: [f64; 3]) -> Vector {
    Vector::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

fn na_to_vec(v: ::nalgebra::Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

fn quat(q: [f64; 4]) -> Rotation {
    Rotation::from_xyzw(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32).normalize()
}

fn f64x3(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

fn finger_rotation(i: usize) -> Rotation {
    Rotation::from_axis_angle(Vector::Z, robot::finger_yaw(i) as f32)
}

fn mass_properties(link: &robot::LinkInertia) -> MassProperties {
    let m = link.inertia;
    let inertia = Matrix::from_cols_array(&[
        m[0][0] as f32,
        m[1][0] as f32,
        m[2][0] as f32,
        m[0][1] as f32,
        m[1][1] as f32,
        m[2][1] as f32,
        m[0][2] as f32,
        m[1][2] as f32,
        m[2][2] as f32,
    ]);
    MassProperties::with_inertia_matrix(vec3(link.com), link.mass as f32, inertia)
}

impl World {
    /// Build the world with `layout` (validated: see [`Layout::validate`]; blocks must not
    /// start inside one another or inside a finger).
    pub fn new(config: SimConfig, layout: &Layout) -> Result<World, EnvError> {
        config.validate()?;
        let mut layout = *layout;
        layout.validate()?;
        let (physics, fingers, blocks, block_colliders) = build(&config, &layout)?;
        let mut world = World {
            config,
            physics,
            fingers,
            blocks,
            block_colliders,
            goals: layout.goals,
            targets: [0.0; JOINTS],
            joint_pos: [0.0; JOINTS],
            joint_vel: [0.0; JOINTS],
            torques: [0.0; JOINTS],
            tip_force_sum: [[[0.0; 3]; 2]; FINGERS],
            block_force_sum: [0.0; 3],
            tip_force_steps: 0,
            control_steps: 0,
            physics_steps: 0,
            diverged: false,
        };
        world.check_clearance()?;
        world.read_joints();
        world.targets = world.joint_pos;
        Ok(world)
    }

    /// Rebuild the world from scratch with a new layout (robot back in its rest pose).
    pub fn reset(&mut self, layout: &Layout) -> Result<(), EnvError> {
        *self = World::new(self.config, layout)?;
        Ok(())
    }

    pub fn config(&self) -> SimConfig {
        self.config
    }

    /// Control steps since the last reset.
    pub fn control_steps(&self) -> u64 {
        self.control_steps
    }

    /// Physics steps since the last reset.
    pub fn physics_steps(&self) -> u64 {
        self.physics_steps
    }

    /// Seconds since the last reset.
    pub fn time(&self) -> f64 {
        self.physics_steps as f64 / self.config.physics_hz as f64
    }

    pub fn joint_positions(&self) -> &[f64; JOINTS] {
        &self.joint_pos
    }

    pub fn joint_velocities(&self) -> &[f64; JOINTS] {
        &self.joint_vel
    }

    /// The joint targets the PD currently tracks.
    pub fn joint_targets(&self) -> &[f64; JOINTS] {
        &self.targets
    }

    /// The joint torques applied at the last physics step.
    pub fn joint_torques(&self) -> &[f64; JOINTS] {
        &self.torques
    }

    pub fn is_diverged(&self) -> bool {
        self.diverged
    }

    /// One control step from a normalised action (9 values in [-1, 1], clipped; mapped onto
    /// the action range of each joint, as the benchmark's `joint_positions` mode).
    pub fn step(&mut self, action: &[f32]) -> Result<(), EnvError> {
        crate::env::validate_action(action, JOINTS)?;
        self.step_to_targets(&robot::action_targets(action))
    }

    /// One control step tracking absolute joint targets (rad; clipped to the action range).
    pub fn step_to_targets(&mut self, targets: &[f64; JOINTS]) -> Result<(), EnvError> {
        if self.diverged {
            return Err(EnvError::NotRunning);
        }
        for (k, (slot, t)) in self.targets.iter_mut().zip(targets).enumerate() {
            if !t.is_finite() {
                return Err(EnvError::NonFiniteAction { index: k });
            }
            let j = k % JOINTS_PER_FINGER;
            *slot = t.clamp(robot::ACTION_LOWER[j], robot::ACTION_UPPER[j]);
        }
        self.tip_force_sum = [[[0.0; 3]; 2]; FINGERS];
        self.block_force_sum = [0.0; 3];
        self.tip_force_steps = 0;
        for _ in 0..self.config.skip_frame {
            self.physics_step()?;
            self.accumulate_forces();
        }
        self.control_steps += 1;
        Ok(())
    }

    fn physics_step(&mut self) -> Result<(), EnvError> {
        self.apply_torques();
        // A body started or pushed deep inside another can blow the multibody up and make
        // rapier panic inside its solver; that is a failed episode, not a crashed program.
        let stepped = catch_unwind(AssertUnwindSafe(|| self.physics.step()));
        self.physics_steps += 1;
        if stepped.is_err() {
            self.diverged = true;
            return Err(EnvError::Diverged {
                what: format!(
                    "the physics engine panicked at physics step {}",
                    self.physics_steps
                ),
            });
        }
        self.read_joints();
        if let Some(what) = self.non_finite_state() {
            self.diverged = true;
            return Err(EnvError::Diverged {
                what: format!("{what} at physics step {}", self.physics_steps),
            });
        }
        Ok(())
    }

    fn read_joints(&mut self) {
        for (i, finger) in self.fingers.iter().enumerate() {
            for (j, handle) in finger.joints.iter().enumerate() {
                let k = JOINTS_PER_FINGER * i + j;
                match self.physics.multibody_joints.get(*handle) {
                    Some((mb, link_id)) => match mb.link(link_id) {
                        Some(link) => {
                            self.joint_pos[k] = link.joint().coords()[3] as f64;
                            self.joint_vel[k] = mb.joint_velocity(link)[0] as f64;
                        }
                        None => self.joint_pos[k] = f64::NAN,
                    },
                    None => self.joint_pos[k] = f64::NAN,
                }
            }
        }
    }

    fn non_finite_state(&self) -> Option<String> {
        if let Some(k) =
            (0..JOINTS).find(|&k| !self.joint_pos[k].is_finite() || !self.joint_vel[k].is_finite())
        {
            return Some(format!("joint {k} is not finite"));
        }
        for (b, handle) in self.blocks.iter().enumerate() {
            let Some(rb) = self.physics.bodies.get(*handle) else {
                return Some(format!("block_{} was removed", b + 1));
            };
            let p = rb.translation();
            let q = rb.rotation();
            let (v, w) = (rb.linvel(), rb.angvel());
            if !(p.is_finite() && q.is_finite() && v.is_finite() && w.is_finite()) {
                return Some(format!("block_{} state is not finite", b + 1));
            }
        }
        if !self.physics.quarantine().bodies().is_empty() {
            return Some("rapier quarantined a body with a non-finite state".to_string());
        }
        None
    }

    /// The PD law of the benchmark, as torques on the link bodies: joint j's torque τ acts
    /// as +τ·axis on its child link and −τ·axis on its parent (the fixed base for the upper
    /// joint), which the multibody turns into exactly τ on that joint's coordinate.
    fn apply_torques(&mut self) {
        for (i, finger) in self.fingers.iter().enumerate() {
            let mut tau = [0.0f32; 3];
            for j in 0..JOINTS_PER_FINGER {
                let k = JOINTS_PER_FINGER * i + j;
                let t = robot::pd_torque(self.targets[k], self.joint_pos[k], self.joint_vel[k], j);
                self.torques[k] = t;
                tau[j] = t as f32;
            }
            let mut axes = [Vector::ZERO; 3];
            for j in 0..3 {
                if let Some(rb) = self.physics.bodies.get(finger.links[j]) {
                    axes[j] = *rb.rotation() * vec3(robot::JOINT_AXES[j]);
                }
            }
            for j in 0..3 {
                let child_torque = if j + 1 < 3 {
                    tau[j + 1] * axes[j + 1]
                } else {
                    Vector::ZERO
                };
                let torque = tau[j] * axes[j] - child_torque;
                if let Some(rb) = self.physics.bodies.get_mut(finger.links[j]) {
                    rb.reset_torques(false);
                    rb.add_torque(torque, true);
                }
            }
        }
    }

    /// Add this physics step's contact forces of every finger's lower link on every block,
    /// and of block_2 on block_1.
    /// Rapier's solver impulses are normal impulses along the manifold normal (from
    /// collider 1 to collider 2) over one physics step; the force on the block is that
    /// impulse over dt, signed so that it points into the block.
    fn accumulate_forces(&mut self) {
        let dt = 1.0 / self.config.physics_hz as f64;
        for (i, finger) in self.fingers.iter().enumerate() {
            for (b, block) in self.block_colliders.iter().enumerate() {
                for c in finger.distal {
                    add_contact_force(&self.physics, c, *block, dt, &mut self.tip_force_sum[i][b]);
                }
            }
        }
        let [block_1, block_2] = self.block_colliders;
        add_contact_force(
            &self.physics,
            block_2,
            block_1,
            dt,
            &mut self.block_force_sum,
        );
        self.tip_force_steps += 1;
    }

    /// Fill the snapshot a reward program reads.
    pub fn observe(&self, out: &mut Observables) {
        let n = f64::from(self.tip_force_steps.max(1));
        for i in 0..FINGERS {
            for b in 0..2 {
                out.tip_forces[i][b] = self.tip_force_sum[i][b].map(|f| f / n);
            }
        }
        out.block_contact = self.block_force_sum.map(|f| f / n);
        out.time = self.time();
        out.joint_positions = self.joint_pos;
        out.joint_velocities = self.joint_vel;
        for (i, finger) in self.fingers.iter().enumerate() {
            out.tips[i] = match self.physics.bodies.get(finger.links[2]) {
                Some(rb) => f64x3(rb.position().transform_point(vec3(robot::LOWER_TO_TIP))),
                None => [f64::NAN; 3],
            };
        }
        for (b, handle) in self.blocks.iter().enumerate() {
            let state = &mut out.blocks[b];
            state.size = [BLOCK_SIZE; 3];
            match self.physics.bodies.get(*handle) {
                Some(rb) => {
                    state.position = f64x3(rb.translation());
                    let q = rb.rotation();
                    state.orientation = [q.x as f64, q.y as f64, q.z as f64, q.w as f64];
                    state.linear_velocity = f64x3(rb.linvel());
                    state.angular_velocity = f64x3(rb.angvel());
                }
                None => {
                    *state = BlockState {
                        size: [BLOCK_SIZE; 3],
                        ..BlockState::default()
                    }
                }
            }
        }
        for (g, goal) in self.goals.iter().enumerate() {
            out.goals[g] = GoalState {
                position: goal.position,
                orientation: goal.orientation,
                size: [BLOCK_SIZE; 3],
            };
        }
    }

    /// A fresh snapshot (allocation-free; returns by value).
    pub fn observables(&self) -> Observables {
        let mut o = Observables::default();
        self.observe(&mut o);
        o
    }

    /// Set a block's velocity (m/s, rad/s): an intervention, e.g. a disturbance test.
    pub fn set_block_velocity(&mut self, block: usize, linear: [f64; 3], angular: [f64; 3]) {
        if let Some(rb) = self
            .blocks
            .get(block)
            .and_then(|h| self.physics.bodies.get_mut(*h))
        {
            rb.set_linvel(vec3(linear), true);
            rb.set_angvel(vec3(angular), true);
        }
    }

    /// Where a collider is now: its body's pose times its offset (collider poses themselves
    /// are only synchronised by the next physics step).
    fn collider_pose(&self, c: &Collider) -> Pose {
        match (c.parent(), c.position_wrt_parent()) {
            (Some(parent), Some(offset)) => match self.physics.bodies.get(parent) {
                Some(rb) => *rb.position() * *offset,
                None => *c.position(),
            },
            _ => *c.position(),
        }
    }

    /// Refuse layouts whose blocks start inside the floor, the wall, a finger or each other.
    fn check_clearance(&self) -> Result<(), EnvError> {
        let names = ["block_1", "block_2"];
        for (b, ch) in self.block_colliders.iter().enumerate() {
            let Some(block) = self.physics.colliders.get(*ch) else {
                continue;
            };
            let block_pose = self.collider_pose(block);
            for (other_handle, other) in self.physics.colliders.iter() {
                if other_handle == *ch {
                    continue;
                }
                let other_pose = self.collider_pose(other);
                let hit = parry::query::contact(
                    &block_pose,
                    block.shape(),
                    &other_pose,
                    other.shape(),
                    0.0,
                );
                if let Ok(Some(c)) = hit {
                    if c.dist < -tuning::SPAWN_TOLERANCE {
                        let what = match other.parent() {
                            Some(p) if p == self.blocks[1 - b] => "the other block".to_string(),
                            Some(p) if self.fingers.iter().any(|f| f.links.contains(&p)) => {
                                "a finger".to_string()
                            }
                            _ => "the floor or the wall".to_string(),
                        };
                        return Err(EnvError::Setup {
                            what: format!(
                                "{} starts {:.1} mm inside {what}",
                                names[b],
                                -c.dist * 1000.0
                            ),
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

type Built = (
    PhysicsWorld,
    [Finger; FINGERS],
    [RigidBodyHandle; 2],
    [ColliderHandle; 2],
);

fn build(config: &SimConfig, layout: &Layout) -> Result<Built, EnvError> {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::new(0.0, 0.0, -9.81);
    let p = &mut w.integration_parameters;
    p.dt = 1.0 / config.physics_hz as f32;
    p.num_solver_iterations = config.solver_iterations;
    p.length_unit = tuning::LENGTH_UNIT;

    // Floor: its top face is z = 0 of the observation frame. It reaches well past the
    // table so a block thrown over the wall lands (PyBullet has a ground plane there).
    let floor = w.insert_body(RigidBodyBuilder::fixed());
    w.insert_collider(
        ColliderBuilder::cuboid(2.0, 2.0, 0.05)
            .translation(Vector::new(0.0, 0.0, -0.05))
            .friction(tuning::FLOOR_FRICTION)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
            .restitution(0.0),
        Some(floor),
    );
    // Arena wall: a ring of boxes whose inner faces lie on the inner radius.
    let sides = tuning::WALL_SIDES;
    let half_angle = std::f32::consts::PI / sides as f32;
    let half_thickness = 0.01f32;
    let half_len = WALL_INNER_RADIUS as f32 * half_angle.tan() + 0.002;
    for s in 0..sides {
        let angle = 2.0 * half_angle * s as f32;
        let centre = (WALL_INNER_RADIUS as f32 + half_thickness)
            * Vector::new(angle.cos(), angle.sin(), 0.0)
            + Vector::new(0.0, 0.0, WALL_HEIGHT as f32 / 2.0);
        w.insert_collider(
            ColliderBuilder::cuboid(half_thickness, half_len, WALL_HEIGHT as f32 / 2.0)
                .position(Pose::from_parts(
                    centre,
                    Rotation::from_axis_angle(Vector::Z, angle),
                ))
                .friction(tuning::FLOOR_FRICTION)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0),
            Some(floor),
        );
    }

    let fingers = [
        build_finger(&mut w, 0)?,
        build_finger(&mut w, 1)?,
        build_finger(&mut w, 2)?,
    ];

    let half = (BLOCK_SIZE / 2.0) as f32;
    let volume = (BLOCK_SIZE * BLOCK_SIZE * BLOCK_SIZE) as f32;
    let mut block_colliders = [ColliderHandle::invalid(); 2];
    let blocks = std::array::from_fn(|b| {
        let pose = &layout.blocks[b];
        let body = w.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(
                    vec3(pose.position),
                    quat(pose.orientation),
                ))
                .can_sleep(false),
        );
        block_colliders[b] = w.insert_collider(
            ColliderBuilder::cuboid(half, half, half)
                .density(BLOCK_MASS as f32 / volume)
                .friction(tuning::BLOCK_FRICTION)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0),
            Some(body),
        );
        body
    });
    Ok((w, fingers, blocks, block_colliders))
}

fn build_finger(w: &mut PhysicsWorld, i: usize) -> Result<Finger, EnvError> {
    let rot = finger_rotation(i);
    let base_pos = na_to_vec(robot::finger_base(i));
    let base = w.insert_body(RigidBodyBuilder::fixed().pose(Pose::from_parts(base_pos, rot)));

    // Link frames at the zero configuration: aligned with the finger frame, origin at the
    // link's own joint.
    let upper_origin = base_pos;
    let middle_origin = upper_origin + rot * vec3(robot::UPPER_TO_MIDDLE);
    let lower_origin = middle_origin + rot * vec3(robot::MIDDLE_TO_LOWER);

    let upper = w.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(upper_origin, rot))
            .additional_mass_properties(mass_properties(&robot::UPPER_LINK))
            .can_sleep(false),
    );
    let middle = w.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(middle_origin, rot))
            .additional_mass_properties(mass_properties(&robot::MIDDLE_LINK))
            .can_sleep(false),
    );
    let tip = vec3(robot::LOWER_TO_TIP);
    let lower_props = mass_properties(&robot::LOWER_LINK)
        + MassProperties::new(tip, robot::TIP_MASS as f32, Vector::splat(1.6667e-7));
    let lower = w.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(lower_origin, rot))
            .additional_mass_properties(lower_props)
            .can_sleep(false),
    );

    let link_collider = |b: ColliderBuilder| {
        b.density(0.0)
            .friction(tuning::FINGER_FRICTION)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
            .restitution(0.0)
    };
    // The upper link (motor housing) stays 0.3 m above the floor: no collider needed.
    let [m0, m1] = robot::MIDDLE_LINK_CAPSULE;
    w.insert_collider(
        link_collider(ColliderBuilder::capsule_from_endpoints(
            vec3(m0),
            vec3(m1),
            robot::MIDDLE_LINK_RADIUS as f32,
        )),
        Some(middle),
    );
    let lower_capsule = w.insert_collider(
        link_collider(ColliderBuilder::capsule_from_endpoints(
            vec3(robot::LOWER_LINK_CAPSULE[0]),
            vec3(robot::LOWER_LINK_CAPSULE[1]),
            robot::LOWER_LINK_RADIUS as f32,
        )),
        Some(lower),
    );
    let tip_ball = w.insert_collider(
        link_collider(ColliderBuilder::ball(robot::TIP_RADIUS as f32).translation(tip)),
        Some(lower),
    );

    let limits = |j: usize| [robot::URDF_LOWER[j] as f32, robot::URDF_UPPER[j] as f32];
    let joint = |j: usize, anchor1: [f64; 3]| {
        RevoluteJointBuilder::new(vec3(robot::JOINT_AXES[j]))
            .local_anchor1(vec3(anchor1))
            .local_anchor2(Vector::ZERO)
            .limits(limits(j))
            .contacts_enabled(false)
    };
    let bodies = [upper, middle, lower];
    let parents = [base, upper, middle];
    let anchors = [[0.0; 3], robot::UPPER_TO_MIDDLE, robot::MIDDLE_TO_LOWER];
    let mut joints = [MultibodyJointHandle::invalid(); 3];
    for j in 0..3 {
        joints[j] = w
            .insert_multibody_joint(parents[j], bodies[j], joint(j, anchors[j]))
            .ok_or_else(|| EnvError::Setup {
                what: format!("rapier refused joint {j} of finger {i}"),
            })?;
    }

    // Start in the rest pose: fix the root, set the coordinates, propagate to the bodies.
    if let Some((mb, _)) = w.multibody_joints.get_mut(joints[0]) {
        mb.forward_kinematics(&w.bodies, true);
        let rest: [f32; 3] = robot::REST_POSE.map(|q| q as f32);
        if mb.ndofs() == rest.len() {
            mb.apply_displacements(&rest);
        }
        mb.damping_mut().fill(0.0);
        mb.forward_kinematics(&w.bodies, true);
        mb.update_rigid_bodies(&mut w.bodies, true);
    }
    Ok(Finger {
        links: bodies,
        joints,
        distal: [lower_capsule, tip_ball],
    })
}

/// Add to `sum` the force collider `from` pressed on collider `into` with during the last
/// physics step (N; nothing where they are not in active contact).
fn add_contact_force(
    physics: &PhysicsWorld,
    from: ColliderHandle,
    into: ColliderHandle,
    dt: f64,
    sum: &mut [f64; 3],
) {
    let Some(pair) = physics.narrow_phase.contact_pair(from, into) else {
        return;
    };
    if !pair.has_any_active_contact() {
        return;
    }
    let j = f64x3(pair.total_impulse());
    let sign = if pair.collider2 == into { 1.0 } else { -1.0 };
    for d in 0..3 {
        sum[d] += sign * j[d] / dt;
    }
}
