//! A scripted controller that grasps block_2, lifts it, or stacks it on block_1
//! ([`ScriptGoal`]).
//!
//! It reads the same [`Observables`] a reward does, plans fingertip positions in Cartesian
//! space and turns them into joint targets with the fingertip inverse kinematics of
//! [`super::robot`], offset by the gravity torque the PD must hold (the PD has no integral
//! term). The grasp is a three-point pinch: one finger on one face of the block, the other
//! two side by side on the opposite face, chosen among all 24 assignments as the one every
//! fingertip can reach at the block, lifted, and above block_1. While carrying, integrators
//! on the block's measured position and roll correct slip and sag (docs/simulator.md).

use super::action::{ActionMode, TIP_BOX_HIGH, TIP_BOX_LOW};
use super::layout::BLOCK_SIZE;
use super::robot::{self, FINGERS, JOINTS, TIP_RADIUS};
use crate::reward::Observables;

/// What the controller is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Lift the fingertips to a safe height.
    Rise,
    /// Move the open fingertips above block_2.
    Above,
    /// Lower them beside block_2.
    Descend,
    /// Close the pinch.
    Squeeze,
    /// Lift block_2 above block_1's top.
    Lift,
    /// Carry it over block_1.
    Carry,
    /// Put it down on block_1.
    Lower,
    /// Open the pinch.
    Release,
    /// Move the fingertips up and away.
    Retreat,
    /// Stay where it is: done.
    Hold,
    /// No grasp is reachable from here.
    Stuck,
}

/// Which job the script does: each shipped task's job, so that its success metric can be
/// tested against a controller that does that job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ScriptGoal {
    /// Close the pinch around block_2 where it lies and hold it there.
    Grasp,
    /// Grasp block_2, lift it to goal_2's position and hold it there.
    Lift,
    /// Grasp block_2, carry it over block_1, put it down on it and let go.
    #[default]
    Stack,
}

impl ScriptGoal {
    pub const ALL: [ScriptGoal; 3] = [ScriptGoal::Grasp, ScriptGoal::Lift, ScriptGoal::Stack];

    pub fn as_str(self) -> &'static str {
        match self {
            ScriptGoal::Grasp => "grasp",
            ScriptGoal::Lift => "lift",
            ScriptGoal::Stack => "stack",
        }
    }
}

/// Distances and speeds of the script (m, m/s, s).
#[derive(Debug, Clone, Copy)]
pub struct ScriptParams {
    /// The job (default: stack).
    pub goal: ScriptGoal,
    /// Gap between a fingertip's surface and the block face before closing.
    pub open_gap: f64,
    /// How far inside the face the closed fingertips are commanded (sets the squeeze
    /// force): 1.5× this for the lone finger, 0.75× for each of the pair, so that the
    /// three pushes balance instead of shoving the block toward the lone finger.
    pub squeeze_depth: f64,
    /// Half the distance between the two fingers on the same face.
    pub pair_spread: f64,
    /// Clearance above obstacles when moving over them.
    pub clearance: f64,
    /// Fingertip speed for free motion and for carrying.
    pub free_speed: f64,
    pub carry_speed: f64,
    /// Time to hold the closed pinch before lifting, and to settle after placing.
    pub squeeze_dwell: f64,
    pub place_dwell: f64,
    /// Grasp attempts before giving up.
    pub attempts: u32,
}

impl Default for ScriptParams {
    fn default() -> Self {
        ScriptParams {
            goal: ScriptGoal::Stack,
            open_gap: 0.02,
            squeeze_depth: 0.012,
            pair_spread: 0.022,
            clearance: 0.03,
            free_speed: 0.25,
            carry_speed: 0.08,
            squeeze_dwell: 0.25,
            place_dwell: 0.3,
            attempts: 3,
        }
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Grasp {
    /// Fingertip offsets from the block centre, open and closed.
    open: [[f64; 3]; FINGERS],
    closed: [[f64; 3]; FINGERS],
    /// The horizontal axis across the pinch (the pinch runs from the pair's face to the
    /// lone finger's); the pair sits at +v (`pair[0]`) and −v (`pair[1]`).
    v: [f64; 3],
    pair: [usize; 2],
}

/// The pick-and-stack script. Call [`ScriptedController::act`] once per control step.
#[derive(Debug, Clone)]
pub struct ScriptedController {
    params: ScriptParams,
    control_dt: f64,
    phase: Phase,
    phase_time: f64,
    attempts: u32,
    grasp: Grasp,
    /// Commanded fingertip positions (rate-limited toward each phase's goal).
    tips_cmd: [[f64; 3]; FINGERS],
    /// Goal fingertip positions of the current phase.
    tips_goal: [[f64; 3]; FINGERS],
    /// Commanded centre of the grasp while holding the block.
    centre: [f64; 3],
    /// Correction learned while carrying: where to command the grasp so the block ends
    /// up where it should (gravity sag, slip).
    bias: [f64; 3],
    /// IK seeds: the last solution per finger.
    q_seed: [f64; JOINTS],
    /// Height corrections of the fingertips that keep the held block level.
    roll_offset: [f64; FINGERS],
    /// Height of block_1's centre when the grasp was planned (block_1 rises with a bad
    /// grasp; the carry height must not follow it).
    base_z: f64,
    /// With [`ScriptGoal::Lift`]: the block has reached goal_2 once in this attempt.
    lifted: bool,
    started: bool,
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = sub(a, b);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Whether finger `i`'s lower link (its collision capsule) at `q` stays `margin` away from
/// block `b`.
fn lower_link_clear(i: usize, q: [f64; 3], b: &crate::reward::BlockState, margin: f64) -> bool {
    let f = robot::finger_frames(i, q);
    let [a, e] = robot::LOWER_LINK_CAPSULE;
    let to_world = |p: [f64; 3]| {
        let w = f.joint_origins[2] + f.link_rotations[2] * nalgebra::Vector3::new(p[0], p[1], p[2]);
        [w.x, w.y, w.z]
    };
    (0..=8).all(|k| {
        let t = k as f64 / 8.0;
        let p = [
            a[0] + t * (e[0] - a[0]),
            a[1] + t * (e[1] - a[1]),
            a[2] + t * (e[2] - a[2]),
        ];
        box_distance(b, to_world(p)) > robot::LOWER_LINK_RADIUS + margin
    })
}

/// Distance from point `p` to a block (treated as yawed only, which is how blocks rest).
fn box_distance(b: &crate::reward::BlockState, p: [f64; 3]) -> f64 {
    let yaw = yaw_of(b.orientation);
    let d = sub(p, b.position);
    let (s, c) = yaw.sin_cos();
    let local = [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]];
    let mut sq = 0.0;
    for a in 0..3 {
        let out = (local[a].abs() - b.size[a] / 2.0).max(0.0);
        sq += out * out;
    }
    sq.sqrt()
}

fn yaw_of(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// Move `from` toward `to` by at most `step`.
fn approach(from: [f64; 3], to: [f64; 3], step: f64) -> [f64; 3] {
    let d = dist(from, to);
    if d <= step || d == 0.0 {
        to
    } else {
        let s = step / d;
        [
            from[0] + (to[0] - from[0]) * s,
            from[1] + (to[1] - from[1]) * s,
            from[2] + (to[2] - from[2]) * s,
        ]
    }
}

impl Default for ScriptedController {
    fn default() -> Self {
        ScriptedController::new(ScriptParams::default(), 3.0 / 250.0)
    }
}

impl ScriptedController {
    /// A controller acting every `control_dt` seconds.
    pub fn new(params: ScriptParams, control_dt: f64) -> Self {
        ScriptedController {
            params,
            control_dt,
            phase: Phase::Rise,
            phase_time: 0.0,
            attempts: 0,
            grasp: Grasp::default(),
            tips_cmd: [[0.0; 3]; FINGERS],
            tips_goal: [[0.0; 3]; FINGERS],
            centre: [0.0; 3],
            bias: [0.0; 3],
            q_seed: [0.0; JOINTS],
            roll_offset: [0.0; FINGERS],
            base_z: BLOCK_SIZE / 2.0,
            lifted: false,
            started: false,
        }
    }

    /// Start over (call at every episode reset).
    pub fn reset(&mut self) {
        *self = ScriptedController::new(self.params, self.control_dt);
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    fn enter(&mut self, phase: Phase) {
        self.phase = phase;
        self.phase_time = 0.0;
    }

    /// Write the next action (9 values in [-1, 1]) for the state `o`.
    pub fn act(&mut self, o: &Observables, action: &mut [f32]) {
        self.plan_step(o);
        self.write_action(action);
    }

    /// The next action in a learner's action mode: the same plan turned into the 9 numbers
    /// a policy of that mode emits, clipped to [-1, 1] (so a job that passes this way is
    /// within what the learner can express). `rate` is the scene's `action_rate` (`None`:
    /// the mode's default).
    pub fn act_in(
        &mut self,
        mode: ActionMode,
        rate: Option<f64>,
        o: &Observables,
        action: &mut [f32],
    ) {
        self.plan_step(o);
        let dt = self.control_dt;
        let rate = rate.or(mode.default_rate()).unwrap_or(1.0);
        let put = |action: &mut [f32], k: usize, x: f64| {
            if let Some(a) = action.get_mut(k) {
                *a = x.clamp(-1.0, 1.0) as f32;
            }
        };
        match mode {
            ActionMode::JointPositions => self.write_action(action),
            ActionMode::TipDeltas => {
                for i in 0..FINGERS {
                    for d in 0..3 {
                        let x = (self.tips_cmd[i][d] - o.tips[i][d]) / (rate * dt);
                        put(action, 3 * i + d, x);
                    }
                }
            }
            ActionMode::TipPositions => {
                for i in 0..FINGERS {
                    for d in 0..3 {
                        let (lo, hi) = (TIP_BOX_LOW[d], TIP_BOX_HIGH[d]);
                        let x = 2.0 * (self.tips_cmd[i][d] - lo) / (hi - lo) - 1.0;
                        put(action, 3 * i + d, x);
                    }
                }
            }
            ActionMode::JointDeltas => {
                for i in 0..FINGERS {
                    let q = self.finger_ik(i);
                    for j in 0..3 {
                        let x = (q[j] - o.joint_positions[3 * i + j]) / (rate * dt);
                        put(action, 3 * i + j, x);
                    }
                }
            }
        }
    }

    /// Advance the phase machine and the commanded fingertip positions by one step.
    fn plan_step(&mut self, o: &Observables) {
        if !self.started {
            self.started = true;
            self.tips_cmd = o.tips;
            self.q_seed = o.joint_positions;
            self.start_rise(o);
        }
        self.phase_time += self.control_dt;
        let speed = self.update_goal(o);
        let step = speed * self.control_dt;
        for i in 0..FINGERS {
            self.tips_cmd[i] = approach(self.tips_cmd[i], self.tips_goal[i], step);
        }
    }

    fn start_rise(&mut self, o: &Observables) {
        self.enter(Phase::Rise);
        let z = self.safe_height(o);
        for i in 0..FINGERS {
            self.tips_goal[i] = [o.tips[i][0], o.tips[i][1], z.max(o.tips[i][2])];
        }
    }

    /// Height at which open fingertips pass over both blocks.
    fn safe_height(&self, o: &Observables) -> f64 {
        let top = o
            .blocks
            .iter()
            .map(|b| b.position[2] + BLOCK_SIZE / 2.0)
            .fold(0.0, f64::max);
        top + self.params.clearance + TIP_RADIUS
    }

    fn reached(&self) -> bool {
        (0..FINGERS).all(|i| dist(self.tips_cmd[i], self.tips_goal[i]) < 1e-9)
    }

    fn set_goal_around(&mut self, centre: [f64; 3], closed: bool) {
        for i in 0..FINGERS {
            let off = if closed {
                self.grasp.closed[i]
            } else {
                self.grasp.open[i]
            };
            self.tips_goal[i] = add(centre, off);
            self.tips_goal[i][2] += self.roll_offset[i];
        }
    }

    /// Point contacts leave the block free to roll about the pinch axis, and the pair's
    /// fingers never lift exactly alike: measure the roll and raise one finger of the pair
    /// while lowering the other to turn the block back level (integral action).
    fn correct_roll(&mut self, o: &Observables) {
        let [x, y, z, w] = o.blocks[1].orientation;
        // The block's up axis in the world (third column of its rotation matrix).
        let up = [
            2.0 * (x * z + y * w),
            2.0 * (y * z - x * w),
            1.0 - 2.0 * (x * x + y * y),
        ];
        let v = self.grasp.v;
        let roll = (-(up[0] * v[0] + up[1] * v[1] + up[2] * v[2])).atan2(up[2]);
        let [a, b] = self.grasp.pair;
        let s = 0.5
            * (self.grasp.closed[a][0] - self.grasp.closed[b][0])
                .hypot(self.grasp.closed[a][1] - self.grasp.closed[b][1]);
        let step = 0.05 * roll * s;
        self.roll_offset[a] = (self.roll_offset[a] - step).clamp(-0.015, 0.015);
        self.roll_offset[b] = (self.roll_offset[b] + step).clamp(-0.015, 0.015);
    }

    /// Advance the phase machine; set `tips_goal`; return the fingertip speed to use.
    fn update_goal(&mut self, o: &Observables) -> f64 {
        let p = self.params;
        let block = o.blocks[1].position;
        let base = o.blocks[0].position;
        // Command the block slightly into block_1 so it is pressed onto it, not hovering, when
        // the fingers open.
        let stack_z = self.base_z + BLOCK_SIZE - 0.005;
        let carry_z = self.base_z + BLOCK_SIZE + p.clearance;
        match self.phase {
            Phase::Rise => {
                if self.reached() {
                    match self.plan_grasp(o) {
                        Some(g) => {
                            self.grasp = g;
                            self.base_z = base[2];
                            self.enter(Phase::Above);
                            let z = self.safe_height(o);
                            self.set_goal_around([block[0], block[1], z], false);
                        }
                        None => self.enter(Phase::Stuck),
                    }
                }
                p.free_speed
            }
            Phase::Above => {
                if self.reached() {
                    self.enter(Phase::Descend);
                    self.centre = block;
                    self.set_goal_around(block, false);
                }
                p.free_speed
            }
            Phase::Descend => {
                if self.reached() {
                    self.enter(Phase::Squeeze);
                    self.set_goal_around(self.centre, true);
                }
                p.free_speed
            }
            Phase::Squeeze => {
                if self.reached() && self.phase_time > p.squeeze_dwell + 0.2 {
                    if p.goal == ScriptGoal::Grasp {
                        // Done: hold the closed pinch (the goal stays where it is).
                        self.enter(Phase::Hold);
                        return p.carry_speed * 0.5;
                    }
                    self.enter(Phase::Lift);
                    self.bias = [0.0; 3];
                    self.roll_offset = [0.0; FINGERS];
                }
                p.carry_speed * 0.5
            }
            Phase::Lift if p.goal == ScriptGoal::Lift => {
                // Lift to goal_2 and hold it there; the integrator (vertical too: nothing
                // supports the block) takes out the sag of the pinch.
                let target = o.goals[1].position;
                self.follow(o, target, true);
                let err = dist(block, target);
                if err < 0.01 {
                    self.lifted = true;
                }
                let err_z = target[2] - block[2];
                self.bias[2] = (self.bias[2] + 0.03 * err_z).clamp(-0.02, 0.02);
                if (!self.lifted && self.phase_time > 4.0) || block[2] < 0.02 {
                    self.retry(o);
                }
                p.carry_speed
            }
            Phase::Lift => {
                let target = [self.centre[0], self.centre[1], carry_z];
                self.follow(o, target, false);
                let lifted = block[2] > carry_z - 0.01;
                if lifted && self.phase_time > 0.3 {
                    self.enter(Phase::Carry);
                } else if self.phase_time > 3.0 || block[2] < 0.02 {
                    self.retry(o);
                }
                p.carry_speed
            }
            Phase::Carry => {
                let target = [base[0], base[1], carry_z];
                self.follow(o, target, true);
                let err_xy = (block[0] - base[0]).hypot(block[1] - base[1]);
                if err_xy < 0.003 && self.phase_time > 0.3 {
                    self.enter(Phase::Lower);
                } else if block[2] < carry_z - 0.03 || self.phase_time > 6.0 {
                    self.retry(o);
                }
                p.carry_speed
            }
            Phase::Lower => {
                let target = [base[0], base[1], stack_z];
                self.follow(o, target, true);
                let err_xy = (block[0] - base[0]).hypot(block[1] - base[1]);
                let resting = block[2] - (base[2] + BLOCK_SIZE) < 0.0007;
                if (resting && err_xy < 0.003 && self.phase_time > p.place_dwell)
                    || self.phase_time > 4.0
                {
                    self.enter(Phase::Release);
                    // Each fingertip backs straight off its face from where it is
                    // commanded, whatever correction the centre carries.
                    for i in 0..FINGERS {
                        let back = sub(self.grasp.open[i], self.grasp.closed[i]);
                        self.tips_goal[i] = add(self.tips_cmd[i], back);
                    }
                }
                p.carry_speed * 0.5
            }
            Phase::Release => {
                if self.reached() && self.phase_time > 0.2 {
                    self.enter(Phase::Retreat);
                    for i in 0..FINGERS {
                        self.tips_goal[i] = add(self.tips_cmd[i], [0.0, 0.0, 0.06]);
                    }
                }
                p.carry_speed * 0.5
            }
            Phase::Retreat => {
                if self.reached() {
                    self.enter(Phase::Hold);
                }
                p.carry_speed
            }
            Phase::Hold | Phase::Stuck => p.free_speed,
        }
    }

    /// Command the grasp centre so that the block goes to `target`, learning a bias from
    /// the block's measured offset (integral action on the block position).
    fn follow(&mut self, o: &Observables, target: [f64; 3], integrate: bool) {
        self.correct_roll(o);
        let block = o.blocks[1].position;
        if integrate {
            // Horizontal only: vertically the block is either carried clear or pressed on
            // block_1, and an integrator there would only wind up against the support.
            let err = sub(self.centre_without_bias(), block);
            for a in 0..2 {
                self.bias[a] = (self.bias[a] + 0.03 * err[a]).clamp(-0.02, 0.02);
            }
        }
        let step = self.params.carry_speed * self.control_dt;
        let nominal = approach(self.centre_without_bias(), target, step);
        self.centre = add(nominal, self.bias);
        self.set_goal_around(self.centre, true);
    }

    fn centre_without_bias(&self) -> [f64; 3] {
        sub(self.centre, self.bias)
    }

    fn retry(&mut self, o: &Observables) {
        self.attempts += 1;
        self.lifted = false;
        if self.attempts >= self.params.attempts {
            self.enter(Phase::Stuck);
            return;
        }
        // Open first, then start over from a safe height.
        for i in 0..FINGERS {
            self.tips_goal[i] = add(
                self.tips_cmd[i],
                sub(self.grasp.open[i], self.grasp.closed[i]),
            );
        }
        self.start_rise(o);
    }

    /// Choose the pinch every finger can reach at block_2, lifted, and over block_1.
    fn plan_grasp(&self, o: &Observables) -> Option<Grasp> {
        let p = self.params;
        let base = o.blocks[0].position;
        let yaw = yaw_of(o.blocks[1].orientation);
        let half = BLOCK_SIZE / 2.0;
        let carry = [base[0], base[1], base[2] + BLOCK_SIZE + p.clearance];
        let mut best: Option<(f64, Grasp)> = None;
        // A wide pair holds the block against rolling best; narrower ones fit next to a
        // close neighbour. Each step down costs as much as a radian of joint travel.
        for (k, spread) in [p.pair_spread, 0.75 * p.pair_spread, 0.5 * p.pair_spread]
            .into_iter()
            .enumerate()
        {
            for axis in 0..2 {
                let ang = yaw + axis as f64 * std::f64::consts::FRAC_PI_2;
                for sign in [1.0, -1.0] {
                    let u = [sign * ang.cos(), sign * ang.sin(), 0.0];
                    let v = [-u[1], u[0], 0.0];
                    for lone in 0..FINGERS {
                        let others = [(lone + 1) % FINGERS, (lone + 2) % FINGERS];
                        for (a, b) in [(others[0], others[1]), (others[1], others[0])] {
                            let mut g = Grasp {
                                v,
                                pair: [a, b],
                                ..Grasp::default()
                            };
                            let face = |depth: f64, lateral: f64, side: f64| {
                                let r = half + TIP_RADIUS + depth;
                                [
                                    side * u[0] * r + lateral * v[0],
                                    side * u[1] * r + lateral * v[1],
                                    0.0,
                                ]
                            };
                            g.open[lone] = face(p.open_gap, 0.0, 1.0);
                            g.closed[lone] = face(-1.5 * p.squeeze_depth, 0.0, 1.0);
                            g.open[a] = face(p.open_gap, spread, -1.0);
                            g.closed[a] = face(-0.75 * p.squeeze_depth, spread, -1.0);
                            g.open[b] = face(p.open_gap, -spread, -1.0);
                            g.closed[b] = face(-0.75 * p.squeeze_depth, -spread, -1.0);
                            if let Some(cost) = self.grasp_cost(&g, o, carry) {
                                let cost = cost + k as f64;
                                if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                                    best = Some((cost, g));
                                }
                            }
                        }
                    }
                }
            }
        }
        best.map(|(_, g)| g)
    }

    /// Sum of joint travel over the grasp's key poses, or `None` when a fingertip cannot
    /// reach one of them.
    fn grasp_cost(&self, g: &Grasp, o: &Observables, carry: [f64; 3]) -> Option<f64> {
        let block = o.blocks[1].position;
        let lifted = [block[0], block[1], carry[2]];
        let safe = self.safe_height(o);
        // Fingertips must stay clear of block_1 on the way down and while closing.
        let obstacle = &o.blocks[0];
        let margin = 0.004;
        for i in 0..FINGERS {
            let open = add(block, g.open[i]);
            let closed = add(block, g.closed[i]);
            for k in 0..=10 {
                let t = k as f64 / 10.0;
                let down = [open[0], open[1], open[2] + t * (safe - open[2])];
                let closing = add(
                    open,
                    [t * (closed[0] - open[0]), t * (closed[1] - open[1]), 0.0],
                );
                if box_distance(obstacle, down) < TIP_RADIUS + margin
                    || box_distance(obstacle, closing) < TIP_RADIUS + margin
                {
                    return None;
                }
            }
        }
        let mut cost = 0.0;
        for i in 0..FINGERS {
            let mut seed = [
                self.q_seed[3 * i],
                self.q_seed[3 * i + 1],
                self.q_seed[3 * i + 2],
            ];
            let open = add(block, g.open[i]);
            let poses = [
                [open[0], open[1], safe],
                open,
                add(block, g.closed[i]),
                add(lifted, g.closed[i]),
                add(carry, g.closed[i]),
            ];
            for (k, target) in poses.into_iter().enumerate() {
                let sol = robot::solve_ik(i, target, seed);
                if sol.residual > 0.002 {
                    return None;
                }
                // Near block_2 the lower link, not only the tip, must miss block_1.
                if k <= 2 && !lower_link_clear(i, sol.q, obstacle, margin) {
                    return None;
                }
                cost += (0..3).map(|j| (sol.q[j] - seed[j]).abs()).sum::<f64>();
                seed = sol.q;
            }
        }
        Some(cost)
    }

    /// Finger `i`'s joint angles for its commanded fingertip position (inverse kinematics
    /// seeded by, and updating, the last solution).
    fn finger_ik(&mut self, i: usize) -> [f64; 3] {
        let seed = [
            self.q_seed[3 * i],
            self.q_seed[3 * i + 1],
            self.q_seed[3 * i + 2],
        ];
        let q = robot::solve_ik(i, self.tips_cmd[i], seed).q;
        self.q_seed[3 * i..3 * i + 3].copy_from_slice(&q);
        q
    }

    fn write_action(&mut self, action: &mut [f32]) {
        for i in 0..FINGERS {
            let q = self.finger_ik(i);
            let hold = robot::gravity_torques(i, q, 9.81);
            for j in 0..3 {
                // The PD settles where KP·(q* − q) balances gravity: aim past the IK angle.
                let target = q[j] - hold[j] / robot::KP[j];
                if let Some(a) = action.get_mut(3 * i + j) {
                    *a = robot::target_to_action(target, j) as f32;
                }
            }
        }
    }
}
