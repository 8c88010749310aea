//! The simulated world: a LIBERO-like tabletop built from a [`Scene`], with the arm of
//! [`arm`], stepped by 7-D actions at 20 Hz.
//!
//! Invariants:
//! - deterministic: bodies, colliders and joints are inserted in scene order, sampling uses
//!   one seeded ChaCha stream, and rapier runs with `enhanced-determinism` on one thread;
//! - nothing is ever attached to the gripper: objects move with the hand by friction only;
//! - a numerically unstable state (NaN, runaway velocity, a body far outside the scene)
//!   ends the step with an `E0902` diagnostic instead of a panic.

pub mod arm;
mod build;
pub mod catalog;
pub mod conv;
pub mod geometry;
pub mod kinematics;
pub mod predicates;
pub mod render;

use crate::obs::{Action, ObjectObs, Observation, Proprio};
use crate::sim::catalog::{Category, JointSpec};
use arm::{Arm, ArmParams};
use geometry::{Iso, Obb, RegionFrame, V3};
use kinematics::{IkOptions, Joints};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::scene::model::Scene;
use rapier3d::prelude::*;

pub use build::{ArenaSpec, GENERIC_FIXTURE_HALF, GENERIC_OBJECT_HALF};

/// Control frequency (Hz) and the limits of one action.
pub const CONTROL_HZ: f64 = 20.0;
pub const MAX_DPOS: f64 = 0.05;
pub const MAX_DROT: f64 = 0.5;

/// Collision groups.
pub mod groups {
    use rapier3d::prelude::Group;
    pub const ARM: Group = Group::GROUP_1;
    /// Static parts of fixtures.
    pub const FIXTURE: Group = Group::GROUP_2;
    /// Moving parts of fixtures (drawers, doors, knobs).
    pub const PART: Group = Group::GROUP_3;
    pub const OBJECT: Group = Group::GROUP_4;
    pub const ARENA: Group = Group::GROUP_5;
}

/// Who a collider belongs to (stored in its `user_data`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    Arm,
    Entity(usize),
}

pub(crate) fn user_data(owner: Owner, sub: usize) -> u128 {
    let e = match owner {
        Owner::Arm => 0u128,
        Owner::Entity(i) => i as u128 + 1,
    };
    e | ((sub as u128) << 32)
}

pub(crate) fn owner_of(data: u128) -> (Owner, usize) {
    let e = (data & 0xffff_ffff) as usize;
    let sub = ((data >> 32) & 0xffff) as usize;
    (
        if e == 0 {
            Owner::Arm
        } else {
            Owner::Entity(e - 1)
        },
        sub,
    )
}

/// Arm collider sub-ids: 0 base, 1..=7 links, 8 and 9 the fingers.
pub const FINGER_IDS: [usize; 2] = [8, 9];

/// Physics settings.
///
/// The default is dt 1/400 s (20 physics steps per control step), 2 solver iterations
/// (rapier's substeps: the multibody arm's mass matrix is rebuilt and factorised at each)
/// x 4 PGS sweeps: the scripted expert, the recorded demonstrations and the learned
/// policy's figures (runtime/LEARNING.md) are made with it. A faster setting, dt 1/200 x 2
/// x 16 (`--set substeps=10,pgs=16`), costs ~0.6x the CPU per control step and holds a
/// friction grasp as well (lift-and-hold on seven objects x 6-10 seeds: worst slip 2.4 mm,
/// 8.8 mm with the default), but the expert, tuned on the default, succeeds less often
/// with it (365/400 episodes and 34/40 tasks at >= 90% vs 374/400 and 37/40, `nsvlac
/// bench expert --seeds 10`, December 2026), so it is not the default. dt 1/200 with 10
/// sweeps let the moka pot creep 9 mm; 1 iteration x 8 sweeps let boxes creep 14 mm.
#[derive(Clone, Copy, Debug)]
pub struct SimConfig {
    /// Physics steps per control step.
    pub substeps: usize,
    pub solver_iterations: usize,
    /// PGS iterations inside each solver iteration.
    pub pgs_iterations: usize,
    /// Physics steps run before the episode starts, with the arm holding its home pose.
    pub settle_steps: usize,
    pub arm: ArmParams,
    /// Allowed penetration (m).
    pub allowed_error: f64,
    /// Speculative contact distance (m).
    pub prediction: f64,
    /// Apply action deltas to a held reference pose instead of the measured one.
    pub hold_reference: bool,
    /// Contact stiffness: natural frequency (Hz) and damping ratio of rapier's soft
    /// contacts. Rapier scales contact stiffness by the (tiny) masses of LIBERO objects, so
    /// the default 30 Hz lets a 20 N finger squeeze a 10 g box by centimetres.
    pub contact_hz: f64,
    pub contact_damping: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            substeps: 20,
            solver_iterations: 2,
            pgs_iterations: 4,
            settle_steps: 40,
            arm: ArmParams::default(),
            allowed_error: 0.0005,
            prediction: 0.004,
            hold_reference: false,
            contact_hz: 400.0,
            contact_damping: 5.0,
        }
    }
}

impl SimConfig {
    /// Apply `key=value` overrides (comma separated), e.g. `substeps=20,iters=8`; for
    /// tuning experiments (`nsvlac bench sim --set ...`).
    pub fn with_overrides(mut self, spec: &str) -> Result<SimConfig, String> {
        for kv in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| format!("`{kv}`: expected key=value"))?;
            let x: f64 = v.parse().map_err(|_| format!("`{kv}`: not a number"))?;
            match k {
                "substeps" => self.substeps = x as usize,
                "iters" => self.solver_iterations = x as usize,
                "pgs" => self.pgs_iterations = x as usize,
                "settle" => self.settle_steps = x as usize,
                "error" => self.allowed_error = x,
                "prediction" => self.prediction = x,
                "hz" => self.contact_hz = x,
                "zeta" => self.contact_damping = x,
                "finger_force" => self.arm.finger_force = x,
                "finger_mass" => self.arm.finger_mass = x,
                "finger_k" => self.arm.finger_stiffness = x,
                "finger_d" => self.arm.finger_damping = x,
                "friction" => self.arm.finger_friction = x,
                "finger_speed" => self.arm.finger_speed = x,
                "multibody" => self.arm.multibody = x != 0.0,
                "hold" => self.hold_reference = x != 0.0,
                "mbfingers" => self.arm.multibody_fingers = x != 0.0,
                _ => return Err(format!("unknown setting `{k}`")),
            }
        }
        Ok(self)
    }
    pub fn dt(&self) -> f64 {
        1.0 / (CONTROL_HZ * self.substeps as f64)
    }
}

/// A moving part of a fixture: a drawer, a door, a knob.
#[derive(Clone, Debug)]
pub struct Part {
    pub spec: JointSpec,
    pub body: RigidBodyHandle,
    pub joint: ImpulseJointHandle,
}

/// One scene entity in the simulation.
#[derive(Clone, Debug)]
pub struct EntitySim {
    pub name: String,
    pub category: String,
    pub fixture: bool,
    /// Catalog entry; `None` for an unknown category (simulated as a generic box).
    pub cat: Option<&'static Category>,
    /// The root body (fixed for fixtures and arenas).
    pub body: RigidBodyHandle,
    /// Moving parts, in the order of the category's joints.
    pub parts: Vec<Part>,
    /// Half extents of the generic box of an unknown category.
    pub generic_half: Option<V3>,
    /// A table or the floor.
    pub is_arena: bool,
    /// Collision shape of the root body, in the body frame (for rendering and queries).
    pub shape: SharedShape,
    /// Collision shapes of the parts, in their body frames.
    pub part_shapes: Vec<SharedShape>,
    /// Display colour (linear RGB).
    pub color: [f32; 3],
}

/// The world.
pub struct World {
    pub cfg: SimConfig,
    pub(crate) pw: PhysicsWorld,
    pub scene: Scene,
    pub entities: Vec<EntitySim>,
    pub arm: Arm,
    /// Index of the arena entity (the table or floor).
    pub arena: usize,
    pub arena_spec: ArenaSpec,
    /// Control steps since reset.
    pub step_index: u32,
    /// Warnings from building the world (unknown categories, unrealised init atoms).
    pub warnings: Vec<Diagnostic>,
    pub seed: u64,
    ik: IkOptions,
    /// The commanded TCP pose: actions are deltas from it, and it is kept within a small
    /// distance of the measured pose (so that contact cannot wind it up).
    tcp_ref: Option<Iso>,
}

/// How far the commanded TCP pose may lead the measured one (m, rad).
pub const REF_LEAD_POS: f64 = 0.015;
pub const REF_LEAD_ROT: f64 = 0.15;

impl World {
    /// Build the world for `scene`, sample its initial state with `seed`, and let it settle.
    pub fn new(scene: &Scene, seed: u64, cfg: SimConfig) -> Result<World, Diagnostic> {
        build::build(scene, seed, cfg, 0)
    }

    /// Like [`World::new`], but the last `late` objects of `scene` are placed after all the
    /// others, from the same stream: every other entity starts where it starts in the world
    /// of the scene without them (the robustness suite's distractors, `eval --perturb`).
    pub fn with_late_objects(
        scene: &Scene,
        seed: u64,
        cfg: SimConfig,
        late: usize,
    ) -> Result<World, Diagnostic> {
        build::build(scene, seed, cfg, late)
    }

    pub fn bodies(&self) -> &RigidBodySet {
        &self.pw.bodies
    }
    pub fn colliders(&self) -> &ColliderSet {
        &self.pw.colliders
    }
    pub fn narrow_phase(&self) -> &NarrowPhase {
        &self.pw.narrow_phase
    }

    pub fn entity_index(&self, name: &str) -> Option<usize> {
        self.entities.iter().position(|e| e.name == name)
    }

    /// World pose of an entity's root body.
    pub fn pose(&self, i: usize) -> Iso {
        conv::iso(self.pw.bodies[self.entities[i].body].position())
    }

    pub fn part_pose(&self, i: usize, k: usize) -> Iso {
        conv::iso(self.pw.bodies[self.entities[i].parts[k].body].position())
    }

    /// Joint values of an entity's parts, measured from the bodies (the category's joint
    /// convention: slide along the axis, hinge angle about it, 0 at the asset pose).
    pub fn joint_values(&self, i: usize) -> Vec<f64> {
        let root = self.pose(i);
        self.entities[i]
            .parts
            .iter()
            .map(|p| {
                let part = conv::iso(self.pw.bodies[p.body].position());
                let rel = root.inverse() * part;
                let axis = V3::new(p.spec.axis[0], p.spec.axis[1], p.spec.axis[2]).normalize();
                if p.spec.is_slide() {
                    rel.translation.vector.dot(&axis)
                } else {
                    let (ax, ang) = rel
                        .rotation
                        .axis_angle()
                        .map(|(a, t)| (a.into_inner(), t))
                        .unwrap_or((axis, 0.0));
                    geometry::wrap(ang * ax.dot(&axis).signum())
                }
            })
            .collect()
    }

    /// Opening of each finger (m).
    pub fn finger_openings(&self) -> [f64; 2] {
        self.arm.finger_openings(&self.pw)
    }
    /// Distance between the finger pads (m).
    pub fn gripper_opening(&self) -> f64 {
        self.arm.gripper_opening(&self.pw)
    }
    /// World pose of the hand frame (at the flange).
    pub fn hand(&self) -> Iso {
        self.arm.link7(&self.pw) * kinematics::hand_from_link7()
    }
    /// Measured arm joint angles.
    pub fn arm_joints(&self) -> Joints {
        self.arm.joints(&self.pw)
    }

    /// The TCP pose.
    pub fn tcp(&self) -> Iso {
        self.arm.tcp(&self.pw)
    }

    /// The frame of a table region's ranges: the arena's workspace offset, or the pose of
    /// the target fixture.
    pub fn region_frame(&self, target: &str) -> Option<RegionFrame> {
        let i = self.entity_index(target)?;
        if i == self.arena {
            Some(RegionFrame {
                pose: self.arena_spec.workspace_frame(),
            })
        } else {
            Some(RegionFrame { pose: self.pose(i) })
        }
    }

    /// Box of a named site on entity `i`, at its current joint values.
    pub fn site_test_box(&self, i: usize, site: &str) -> Option<Obb> {
        let cat = self.entities[i].cat?;
        geometry::site_test_box(cat, site, &self.pose(i), &self.joint_values(i))
    }

    /// The observation of the current state.
    pub fn observe(&self) -> Observation {
        let tcp = self.tcp();
        let q = self.arm.joints(&self.pw);
        let tq = tcp.rotation.quaternion().coords;
        let mut joints = [0f32; 7];
        for i in 0..7 {
            joints[i] = q[i] as f32;
        }
        let proprio = Proprio {
            ee_pos: f3(&tcp.translation.vector),
            ee_quat: [tq.x as f32, tq.y as f32, tq.z as f32, tq.w as f32],
            gripper: self.arm.gripper_opening(&self.pw) as f32,
            joints,
        };
        let objects = (0..self.entities.len())
            .map(|i| {
                let e = &self.entities[i];
                let p = self.pose(i);
                let rel = tcp.inverse() * p;
                let c = p.rotation.quaternion().coords;
                let rc = rel.rotation.quaternion().coords;
                ObjectObs {
                    name: e.name.clone(),
                    category: e.category.clone(),
                    fixture: e.fixture,
                    pos: f3(&p.translation.vector),
                    quat: [c.x as f32, c.y as f32, c.z as f32, c.w as f32],
                    rel_pos: f3(&rel.translation.vector),
                    rel_quat: [rc.x as f32, rc.y as f32, rc.z as f32, rc.w as f32],
                    joints: self.joint_values(i).iter().map(|v| *v as f32).collect(),
                }
            })
            .collect();
        Observation {
            step: self.step_index,
            proprio,
            objects,
        }
    }

    /// The commanded pose the next delta applies to, kept within a small lead of the
    /// measured pose `tcp` (so that contact cannot wind it up).
    fn lead_reference(&self, tcp: &Iso) -> Iso {
        let mut r = self.tcp_ref.unwrap_or(*tcp);
        let gap = r.translation.vector - tcp.translation.vector;
        if gap.norm() > REF_LEAD_POS {
            r.translation.vector = tcp.translation.vector + gap * (REF_LEAD_POS / gap.norm());
        }
        let rgap = r.rotation * tcp.rotation.inverse();
        if rgap.angle() > REF_LEAD_ROT {
            r.rotation = tcp.rotation.slerp(&r.rotation, REF_LEAD_ROT / rgap.angle());
        }
        r
    }

    /// Apply one 7-D action for one control step (1/20 s).
    pub fn step(&mut self, action: &Action) -> Result<(), Diagnostic> {
        if action.iter().any(|a| !a.is_finite()) {
            return Err(Diagnostic::new(
                Code::SimUnstable,
                format!("action {action:?} is not finite"),
            )
            .with_help("policies must emit finite actions in [-1, 1]"));
        }
        let a: Vec<f64> = action
            .iter()
            .map(|v| (*v as f64).clamp(-1.0, 1.0))
            .collect();
        let tcp = self.tcp();
        let r = if self.cfg.hold_reference {
            self.lead_reference(&tcp)
        } else {
            tcp
        };
        let dp = V3::new(a[0], a[1], a[2]) * MAX_DPOS;
        let dr = V3::new(a[3], a[4], a[5]) * MAX_DROT;
        let target = Iso::from_parts(
            Translation3::from(r.translation.vector + dp),
            UnitQuaternion::from_scaled_axis(dr) * r.rotation,
        );
        self.tcp_ref = Some(target);
        let base_target = self.arm.base_pose.inverse() * target;
        let q_now = self.arm.joints(&self.pw);
        let sol = kinematics::ik(&base_target, &q_now, &self.arm.home, &self.ik);
        // Gripper: -1 opens fully, +1 closes (target slightly past closed, so the fingers
        // keep squeezing what they hold).
        let g = a[6];
        let finger = arm::FINGER_TRAVEL * (1.0 - g) / 2.0 - 0.004 * g.max(0.0);
        self.arm.command(&self.pw, sol.q, finger);
        self.physics(self.cfg.substeps, true)?;
        self.step_index += 1;
        Ok(())
    }

    /// Run `n` physics steps (motors interpolating the current command when `interpolate`).
    pub(crate) fn physics(&mut self, n: usize, interpolate: bool) -> Result<(), Diagnostic> {
        // A state made invalid from outside (a setter, a corrupt reset) is refused before
        // the engine sees it: rapier does not promise to survive NaN input.
        self.check_stable()?;
        let period = 1.0 / CONTROL_HZ;
        // A multibody at rest may fall asleep; its motors are about to get new targets.
        for h in self.arm.links {
            if let Some(rb) = self.pw.bodies.get_mut(h) {
                rb.wake_up(true);
            }
        }
        for k in 0..n {
            let (kk, nn) = if interpolate { (k, n) } else { (n - 1, n) };
            self.arm.apply_motors(&mut self.pw, kk, nn, period);
            let pw = &mut self.pw;
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| pw.step()));
            if r.is_err() {
                return Err(Diagnostic::new(
                    Code::SimUnstable,
                    "the physics engine failed during a step",
                )
                .with_note(format!(
                    "control step {}, physics sub-step {k}",
                    self.step_index
                )));
            }
        }
        self.check_stable()
    }

    fn check_stable(&self) -> Result<(), Diagnostic> {
        for (h, rb) in self.pw.bodies.iter() {
            if !rb.is_dynamic() {
                continue;
            }
            let p = rb.translation();
            let v = rb.linvel();
            let w = rb.angvel();
            let bad = !p.is_finite()
                || !v.is_finite()
                || !w.is_finite()
                || p.length() > 20.0
                || v.length() > 30.0
                || w.length() > 400.0;
            if bad {
                let who = rb
                    .colliders()
                    .first()
                    .and_then(|c| self.pw.colliders.get(*c))
                    .map(|c| match owner_of(c.user_data).0 {
                        Owner::Arm => "the arm".to_string(),
                        Owner::Entity(i) => format!("`{}`", self.entities[i].name),
                    })
                    .unwrap_or_else(|| format!("body {h:?}"));
                return Err(Diagnostic::new(Code::SimUnstable, format!("{who} left the valid state (position {p:?}, velocity {v:?})"))
                    .with_note(format!("control step {}", self.step_index))
                    .with_help("this is a simulator defect or an extreme action sequence; the episode was stopped"));
            }
        }
        Ok(())
    }

    /// True if two colliders are within `tol` (m) of each other, by an exact parry query
    /// at the current poses (rapier's cached manifolds lag the solver).
    pub fn colliders_touch(&self, c1: ColliderHandle, c2: ColliderHandle, tol: f64) -> bool {
        let (Some(a), Some(b)) = (self.pw.colliders.get(c1), self.pw.colliders.get(c2)) else {
            return false;
        };
        let (aa, bb) = (a.compute_aabb(), b.compute_aabb());
        let t = tol as f32;
        if aa.mins.x > bb.maxs.x + t
            || bb.mins.x > aa.maxs.x + t
            || aa.mins.y > bb.maxs.y + t
            || bb.mins.y > aa.maxs.y + t
            || aa.mins.z > bb.maxs.z + t
            || bb.mins.z > aa.maxs.z + t
        {
            return false;
        }
        matches!(
            rapier3d::parry::query::contact(a.position(), a.shape(), b.position(), b.shape(), t),
            Ok(Some(c)) if c.dist <= t
        )
    }

    /// Colliders of entity `i` (root and parts).
    pub fn colliders_of(&self, i: usize) -> Vec<ColliderHandle> {
        let e = &self.entities[i];
        let mut out: Vec<ColliderHandle> = self.pw.bodies[e.body].colliders().to_vec();
        for p in &e.parts {
            out.extend_from_slice(self.pw.bodies[p.body].colliders());
        }
        out
    }

    /// Contact tolerance of the predicates (m).
    pub const TOUCH: f64 = 0.002;

    /// True if entities `a` and `b` touch (within 2 mm).
    pub fn in_contact(&self, a: usize, b: usize) -> bool {
        let cb = self.colliders_of(b);
        self.colliders_of(a).iter().any(|ca| {
            cb.iter()
                .any(|c| self.colliders_touch(*ca, *c, Self::TOUCH))
        })
    }

    /// Which fingers touch entity `i`.
    pub fn finger_contacts(&self, i: usize) -> [bool; 2] {
        let ce = self.colliders_of(i);
        let mut out = [false; 2];
        for (k, fb) in self.arm.fingers.iter().enumerate() {
            out[k] = self.pw.bodies[*fb].colliders().iter().any(|fc| {
                ce.iter()
                    .any(|c| self.colliders_touch(*fc, *c, Self::TOUCH))
            });
        }
        out
    }

    /// True if any part of the arm other than the fingers touches entity `i`.
    pub fn arm_touches(&self, i: usize) -> bool {
        let ce = self.colliders_of(i);
        std::iter::once(self.arm.base)
            .chain(self.arm.links.iter().copied())
            .flat_map(|b| self.pw.bodies[b].colliders().to_vec())
            .any(|ac| ce.iter().any(|c| self.colliders_touch(ac, *c, Self::TOUCH)))
    }

    /// Entities (other than `i` and the arm) touching entity `i`.
    pub fn contacts_of(&self, i: usize) -> Vec<usize> {
        (0..self.entities.len())
            .filter(|&j| j != i && self.in_contact(i, j))
            .collect()
    }

    /// A hash of every dynamic body's pose and velocity, bit for bit (for determinism tests).
    pub fn state_hash(&self) -> u64 {
        // FNV-1a over the raw bits, in body insertion order.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: f32| {
            for b in x.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x100_0000_01b3);
            }
        };
        for (_, rb) in self.pw.bodies.iter() {
            let p = rb.position();
            for x in [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
            ] {
                eat(x);
            }
            let v = rb.linvel();
            for x in [v.x, v.y, v.z] {
                eat(x);
            }
        }
        h
    }

    /// Axis-aligned world bounding box of entity `i`'s collision shapes.
    pub fn aabb(&self, i: usize) -> (V3, V3) {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for c in self.colliders_of(i) {
            if let Some(col) = self.pw.colliders.get(c) {
                let a = col.compute_aabb();
                lo = lo.inf(&conv::v64(a.mins));
                hi = hi.sup(&conv::v64(a.maxs));
            }
        }
        (lo, hi)
    }

    /// Like [`World::aabb`], but tight for compound shapes: the union of the world boxes of
    /// their parts (a compound's own box is its local box carried along, which grows by up
    /// to the part sizes when the compound is rotated, e.g. a bottle lying on its side).
    pub fn aabb_tight(&self, i: usize) -> (V3, V3) {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for c in self.colliders_of(i) {
            let Some(col) = self.pw.colliders.get(c) else {
                continue;
            };
            let mut eat = |a: rapier3d::parry::bounding_volume::Aabb| {
                lo = lo.inf(&conv::v64(a.mins));
                hi = hi.sup(&conv::v64(a.maxs));
            };
            match col.shape().as_compound() {
                Some(comp) => {
                    for (p, s) in comp.shapes() {
                        eat(s.compute_aabb(&(*col.position() * *p)));
                    }
                }
                None => eat(col.compute_aabb()),
            }
        }
        (lo, hi)
    }

    /// Set the arm to joint configuration `q` (at rest) — for tests and resets.
    pub fn set_arm_configuration(&mut self, q: &Joints) {
        self.arm.set_configuration(&mut self.pw, q);
        self.tcp_ref = None;
    }

    /// Inverse kinematics for a world TCP pose from the current configuration.
    pub fn solve_ik(&self, target: &Iso) -> kinematics::IkSolution {
        let base_target = self.arm.base_pose.inverse() * target;
        let q_now = self.arm.joints(&self.pw);
        let mut opt = self.ik;
        opt.max_iters = 100;
        kinematics::ik(&base_target, &q_now, &self.arm.home, &opt)
    }

    /// Run `n` physics steps with the arm holding its current command (lets a state set by
    /// [`World::set_entity_pose`] or [`World::set_joint_value`] come to rest).
    pub fn settle(&mut self, n: usize) -> Result<(), Diagnostic> {
        self.physics(n, false)
    }

    /// Move entity `i`'s root body to `pose`, at rest (for resets and test setups). The
    /// moving parts of a fixture keep their joint values and move with it.
    pub fn set_entity_pose(&mut self, i: usize, pose: &Iso) {
        let q = self.joint_values(i);
        let e = &self.entities[i];
        if let Some(rb) = self.pw.bodies.get_mut(e.body) {
            rb.set_position(conv::pose(pose), true);
            rb.set_linvel(Default::default(), true);
            rb.set_angvel(Default::default(), true);
        }
        self.pw
            .bodies
            .propagate_modified_body_positions_to_colliders(&mut self.pw.colliders);
        for (k, v) in q.into_iter().enumerate() {
            self.set_joint_value(i, k, v);
        }
    }

    /// Set joint `k` of entity `i` to `q` (the category's convention: metres along a slide,
    /// radians about a hinge, 0 at the asset pose), clamped to the joint's limits, at rest.
    pub fn set_joint_value(&mut self, i: usize, k: usize, q: f64) {
        let root = self.pose(i);
        let Some(part) = self.entities[i].parts.get(k) else {
            return;
        };
        let [lo, hi] = part.spec.range;
        let q = q.clamp(lo.min(hi), lo.max(hi));
        let pose = root * geometry::joint_offset(&part.spec, q);
        if let Some(rb) = self.pw.bodies.get_mut(part.body) {
            rb.set_position(conv::pose(&pose), true);
            rb.set_linvel(Default::default(), true);
            rb.set_angvel(Default::default(), true);
        }
        self.pw
            .bodies
            .propagate_modified_body_positions_to_colliders(&mut self.pw.colliders);
    }

    /// Set the velocity of entity `i`'s root body. Values are taken as given (a NaN or a
    /// runaway velocity makes the next step fail with `E0902`): for fault-injection tests.
    pub fn set_entity_velocity(&mut self, i: usize, linvel: V3, angvel: V3) {
        if let Some(rb) = self.pw.bodies.get_mut(self.entities[i].body) {
            rb.set_linvel(conv::v(&linvel), true);
            rb.set_angvel(conv::v(&angvel), true);
        }
    }

    /// Linear velocity of entity `i`'s root body.
    pub fn linvel(&self, i: usize) -> V3 {
        conv::v64(self.pw.bodies[self.entities[i].body].linvel())
    }

    /// Point helper for callers: world point of a local point on entity `i`.
    pub fn to_world(&self, i: usize, local: &V3) -> V3 {
        (self.pose(i) * Point3::from(*local)).coords
    }
}

fn f3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}
