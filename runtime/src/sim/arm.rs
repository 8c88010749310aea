//! The simulated arm: seven links with Panda kinematics (see [`crate::sim::kinematics`]) joined
//! by revolute joints whose position motors have velocity feed-forward and torque limits,
//! gravity-compensated (as robosuite does), and a two-finger parallel gripper on prismatic
//! joints with force-limited motors. Objects are held by friction only.
//!
//! Two joint formulations are available ([`ArmJoints`]): rapier impulse joints between
//! rigid links (the default: several times cheaper per step in rapier 0.36), or a
//! reduced-coordinate multibody.

use super::conv;
use super::groups;
use crate::sim::geometry::{Iso, V3};
use crate::sim::kinematics::{self, Joints, DOF};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

/// Finger half-width, half-thickness along the closing axis, half-length (m).
pub const FINGER_HALF: [f64; 3] = [0.0105, 0.006, 0.0268];
/// Finger centre below the flange, along the hand's z (m).
pub const FINGER_Z: f64 = 0.0852;
/// Maximum opening of one finger (m); the gripper opens to twice this.
pub const FINGER_TRAVEL: f64 = 0.04;
/// Distance from a joint limit (rad for the arm, m for the fingers) inside which the limit
/// constraint is kept in the solver (see [`Arm::gate_limits`]); the joint's speed adds to it.
pub const LIMIT_REACH_ANG: f64 = 0.05;
pub const LIMIT_REACH_LIN: f64 = 0.003;

/// Tunable physical parameters of the arm.
#[derive(Clone, Copy, Debug)]
pub struct ArmParams {
    pub stiffness: [f64; DOF],
    pub damping: [f64; DOF],
    /// Rotor inertia per joint (multibody only).
    pub armature: f64,
    pub joint_damping: f64,
    pub finger_stiffness: f64,
    pub finger_damping: f64,
    pub finger_force: f64,
    pub finger_mass: f64,
    pub finger_friction: f64,
    /// Maximum finger speed (m/s): the motor target moves toward the command at this rate.
    pub finger_speed: f64,
    /// Use a reduced-coordinate multibody instead of impulse joints.
    pub multibody: bool,
    /// With a multibody arm: fingers as multibody links too (else impulse joints).
    pub multibody_fingers: bool,
}

impl Default for ArmParams {
    fn default() -> Self {
        ArmParams {
            stiffness: [4000.0, 4000.0, 4000.0, 4000.0, 1500.0, 1500.0, 800.0],
            damping: [150.0, 150.0, 150.0, 150.0, 40.0, 40.0, 20.0],
            armature: 0.1,
            joint_damping: 0.5,
            finger_stiffness: 2000.0,
            finger_damping: 40.0,
            finger_force: 20.0,
            finger_mass: 0.05,
            finger_friction: 1.0,
            finger_speed: 0.12,
            multibody: true,
            multibody_fingers: true,
        }
    }
}

/// The joints of the arm and gripper: 7 arm joints then 2 fingers.
#[derive(Clone, Debug)]
pub enum ArmJoints {
    Impulse(Vec<ImpulseJointHandle>),
    Multibody(Vec<MultibodyJointHandle>),
    /// Multibody arm, fingers on impulse joints.
    Mixed(Vec<MultibodyJointHandle>, Vec<ImpulseJointHandle>),
}

/// Handles and control state of the arm.
#[derive(Clone, Debug)]
pub struct Arm {
    pub params: ArmParams,
    /// World pose of the arm base (link 0).
    pub base_pose: Iso,
    pub base: RigidBodyHandle,
    pub links: [RigidBodyHandle; DOF],
    pub fingers: [RigidBodyHandle; 2],
    pub joints: ArmJoints,
    /// Joint frames (in parent, in child) of the 7 arm joints and the 2 finger joints.
    frames: Vec<(Iso, Iso)>,
    pub home: Joints,
    /// Joint targets at the start and end of the current control step.
    pub q_from: Joints,
    pub q_to: Joints,
    /// Target opening of each finger (m).
    pub finger_target: f64,
    /// The finger motors' current set point, moving toward `finger_target`.
    pub finger_setpoint: f64,
}

fn link_mass(i: usize) -> (f64, [f64; 3], [f64; 3]) {
    // Mass (kg), centre of mass and principal inertia, loosely after Franka's published
    // dynamic parameters; link 7 carries the hand (0.73 kg).
    match i {
        0 => (4.97, [0.0, -0.03, -0.07], [0.07, 0.07, 0.01]),
        1 => (0.65, [0.0, -0.07, 0.03], [0.008, 0.003, 0.008]),
        2 => (3.23, [0.03, 0.04, -0.07], [0.04, 0.04, 0.01]),
        3 => (3.59, [-0.05, 0.1, 0.03], [0.04, 0.01, 0.04]),
        4 => (1.23, [-0.01, 0.04, -0.1], [0.04, 0.04, 0.005]),
        5 => (1.67, [0.06, -0.01, 0.01], [0.005, 0.005, 0.005]),
        _ => (1.47, [0.0, 0.0, 0.12], [0.012, 0.012, 0.006]),
    }
}

/// Joint `i`'s frames in the parent and child link frames (joint axis = frame x axis).
fn joint_frames(i: usize) -> (Iso, Iso) {
    let (a, d, alpha) = kinematics::DH[i];
    let r = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    let f1 = Iso::from_parts(
        Translation3::new(a, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha) * r,
    );
    let f2 = Iso::from_parts(Translation3::new(0.0, 0.0, -d), r);
    (f1, f2)
}

/// Finger `k`'s joint frames (in link 7, in the finger): x along +-hand y.
fn finger_frames(k: usize) -> (Iso, Iso) {
    let sign = if k == 0 { 1.0 } else { -1.0 };
    let hand = kinematics::hand_from_link7();
    let rs =
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), sign * std::f64::consts::FRAC_PI_2);
    (
        Iso::from_parts(
            Translation3::from(hand.translation.vector),
            hand.rotation * rs,
        ),
        Iso::from_parts(Translation3::identity(), rs),
    )
}

fn arm_groups() -> InteractionGroups {
    InteractionGroups::new(
        groups::ARM,
        Group::ALL ^ groups::ARM,
        InteractionTestMode::And,
    )
}

fn capsule_between(a: &V3, b: &V3, r: f64) -> SharedShape {
    if (a - b).norm() < 1e-6 {
        SharedShape::ball(r as f32)
    } else {
        SharedShape::capsule(conv::v(a), conv::v(b), r as f32)
    }
}

/// World pose of finger `k` for link 7 at `link7` and opening `s`.
fn finger_pose(link7: &Iso, k: usize, s: f64) -> Iso {
    let sign = if k == 0 { 1.0 } else { -1.0 };
    let hand = kinematics::hand_from_link7();
    let origin = hand * Point3::new(0.0, sign * s, 0.0);
    link7 * Iso::from_parts(Translation3::from(origin.coords), hand.rotation)
}

/// The arm's joints as they are inserted: multibody or impulse handles, in chain order.
#[derive(Default)]
struct JointHandles {
    multibody: Vec<MultibodyJointHandle>,
    impulse: Vec<ImpulseJointHandle>,
}

impl JointHandles {
    /// Join `child` to `parent` with `joint`, into the multibody if `multibody`.
    fn insert(
        &mut self,
        pw: &mut PhysicsWorld,
        multibody: bool,
        parent: RigidBodyHandle,
        child: RigidBodyHandle,
        joint: GenericJoint,
    ) {
        if multibody {
            self.multibody.push(
                pw.multibody_joints
                    .insert(parent, child, joint, true)
                    .expect("a fresh arm link or finger joins the chain"),
            );
        } else {
            self.impulse
                .push(pw.impulse_joints.insert(parent, child, joint, true));
        }
    }
}

/// The fixed base body with its collision capsule.
fn insert_base(pw: &mut PhysicsWorld, base_pose: &Iso) -> RigidBodyHandle {
    let base = pw
        .bodies
        .insert(RigidBodyBuilder::fixed().pose(conv::pose(base_pose)));
    let c = ColliderBuilder::new(capsule_between(
        &V3::new(0.0, 0.0, 0.05),
        &V3::new(0.0, 0.0, 0.2),
        0.07,
    ))
    .density(0.0)
    .collision_groups(arm_groups())
    .user_data(arm_user_data(0))
    .build();
    pw.colliders.insert_with_parent(c, base, &mut pw.bodies);
    base
}

fn arm_user_data(id: usize) -> u128 {
    super::user_data(super::Owner::Arm, id)
}

/// Link `i`'s body at world pose `world` (gravity compensated), with its collision shape:
/// a capsule to the next joint, or for link 7 the flange and the hand.
fn insert_link(pw: &mut PhysicsWorld, i: usize, world: &Iso) -> RigidBodyHandle {
    let (m, com, inertia) = link_mass(i);
    let rb = RigidBodyBuilder::dynamic()
        .pose(conv::pose(world))
        .gravity_scale(0.0)
        .additional_mass_properties(MassProperties::new(
            conv::v(&V3::from(com)),
            m as f32,
            conv::v(&V3::from(inertia)),
        ))
        .build();
    let h = pw.bodies.insert(rb);
    let shape = if i + 1 < DOF {
        let next = kinematics::link_transform(i + 1, 0.0).translation.vector;
        capsule_between(&V3::zeros(), &next, if i < 4 { 0.06 } else { 0.05 })
    } else {
        // Link 7: the flange and the hand.
        let hand_box = kinematics::hand_from_link7() * Translation3::new(0.0, 0.0, 0.03);
        SharedShape::compound(vec![
            (
                conv::pose(&Iso::identity()),
                capsule_between(&V3::zeros(), &V3::new(0.0, 0.0, 0.09), 0.045),
            ),
            (
                conv::pose(&hand_box),
                SharedShape::cuboid(0.025, 0.095, 0.03),
            ),
        ])
    };
    let c = ColliderBuilder::new(shape)
        .density(0.0)
        .friction(0.8)
        .friction_combine_rule(CoefficientCombineRule::Max)
        .collision_groups(arm_groups())
        .user_data(arm_user_data(i + 1))
        .build();
    pw.colliders.insert_with_parent(c, h, &mut pw.bodies);
    h
}

/// Joint `i` (frames `f`): revolute, within its limits, driven by a torque-limited
/// position motor holding `q0`.
fn link_joint(i: usize, f: &(Iso, Iso), q0: f64, params: &ArmParams) -> GenericJoint {
    let (lo, hi) = kinematics::LIMITS[i];
    GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(conv::pose(&f.0))
        .local_frame2(conv::pose(&f.1))
        .limits(JointAxis::AngX, [lo as f32, hi as f32])
        .motor_model(JointAxis::AngX, MotorModel::ForceBased)
        .motor_position(
            JointAxis::AngX,
            q0 as f32,
            params.stiffness[i] as f32,
            params.damping[i] as f32,
        )
        .motor_max_force(JointAxis::AngX, kinematics::MAX_TORQUE[i] as f32)
        .contacts_enabled(false)
        .build()
}

/// Finger `k`'s body, open, on link 7 at world pose `link7_world`, with its pad.
fn insert_finger(
    pw: &mut PhysicsWorld,
    k: usize,
    link7_world: &Iso,
    params: &ArmParams,
) -> RigidBodyHandle {
    let sign = if k == 0 { 1.0 } else { -1.0 };
    let rb = RigidBodyBuilder::dynamic()
        .pose(conv::pose(&finger_pose(link7_world, k, FINGER_TRAVEL)))
        .gravity_scale(0.0)
        .build();
    let fh = pw.bodies.insert(rb);
    let half = FINGER_HALF;
    let center = Iso::translation(0.0, sign * half[1], FINGER_Z);
    let vol = 8.0 * half[0] * half[1] * half[2];
    let c = ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
        .position(conv::pose(&center))
        .density((params.finger_mass / vol) as f32)
        .friction(params.finger_friction as f32)
        .friction_combine_rule(CoefficientCombineRule::Max)
        .collision_groups(arm_groups())
        .user_data(arm_user_data(super::FINGER_IDS[k]))
        .build();
    pw.colliders.insert_with_parent(c, fh, &mut pw.bodies);
    fh
}

/// Finger `k`'s joint (frames `f`): prismatic within its travel; with a force-limited
/// position motor holding it open, except the right finger of a coupled pair.
fn finger_joint(k: usize, f: &(Iso, Iso), coupled: bool, params: &ArmParams) -> GenericJoint {
    let mut jb = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
        .local_frame1(conv::pose(&f.0))
        .local_frame2(conv::pose(&f.1))
        .limits(JointAxis::LinX, [0.0, FINGER_TRAVEL as f32])
        .contacts_enabled(false);
    if !coupled || k == 0 {
        // Coupled: one actuator on the left finger moves both, with twice the force
        // (each pad then squeezes with `finger_force`).
        let f = if coupled {
            2.0 * params.finger_force
        } else {
            params.finger_force
        };
        jb = jb
            .motor_model(JointAxis::LinX, MotorModel::ForceBased)
            .motor_position(
                JointAxis::LinX,
                FINGER_TRAVEL as f32,
                params.finger_stiffness as f32,
                params.finger_damping as f32,
            )
            .motor_max_force(JointAxis::LinX, f as f32);
    }
    jb.build()
}

/// One gripper actuator: in an all-multibody arm the two fingers are coupled (q_right =
/// q_left), so their squeeze is always balanced, as in a real parallel gripper.
fn couple_fingers(pw: &mut PhysicsWorld, joints: &ArmJoints) {
    let ArmJoints::Multibody(h) = joints else {
        return;
    };
    let (l, r) = (
        pw.multibody_joints.get(h[DOF]).map(|x| x.1),
        pw.multibody_joints.get(h[DOF + 1]).map(|x| x.1),
    );
    if let (Some(l), Some(r), Some((mb, _))) = (l, r, pw.multibody_joints.get_mut(h[0])) {
        mb.add_dof_coupling(rapier3d::dynamics::MultibodyDofCoupling {
            link1: l,
            dof1: 0,
            axis1: 0,
            link2: r,
            dof2: 0,
            axis2: 0,
            coeff: 1.0,
            offset: 0.0,
        });
    }
}

impl Arm {
    /// Build the arm at `base_pose` in joint configuration `home`, fingers open: the base,
    /// seven links on revolute joints, two fingers on prismatic joints (inserted in that
    /// order), then placed at `home`.
    pub fn build(pw: &mut PhysicsWorld, base_pose: Iso, home: Joints, params: ArmParams) -> Arm {
        let base = insert_base(pw, &base_pose);
        let poses = kinematics::link_poses(&home);
        let mut links = Vec::with_capacity(DOF);
        let mut frames = Vec::new();
        let mut handles = JointHandles::default();
        let mut parent = base;
        for i in 0..DOF {
            let h = insert_link(pw, i, &(base_pose * poses[i]));
            let f = joint_frames(i);
            frames.push(f);
            let joint = link_joint(i, &f, home[i], &params);
            handles.insert(pw, params.multibody, parent, h, joint);
            links.push(h);
            parent = h;
        }
        let links: [RigidBodyHandle; DOF] = links.try_into().expect("7 links");

        let link7_world = base_pose * poses[DOF - 1];
        let coupled = params.multibody && params.multibody_fingers;
        let mut fingers = Vec::new();
        for k in 0..2 {
            let fh = insert_finger(pw, k, &link7_world, &params);
            let f = finger_frames(k);
            frames.push(f);
            let joint = finger_joint(k, &f, coupled, &params);
            handles.insert(pw, coupled, links[DOF - 1], fh, joint);
            fingers.push(fh);
        }
        let joints = match (params.multibody, params.multibody_fingers) {
            (true, true) => ArmJoints::Multibody(handles.multibody),
            (true, false) => ArmJoints::Mixed(handles.multibody, handles.impulse),
            _ => ArmJoints::Impulse(handles.impulse),
        };
        couple_fingers(pw, &joints);
        let mut arm = Arm {
            params,
            base_pose,
            base,
            links,
            fingers: [fingers[0], fingers[1]],
            joints,
            frames,
            home,
            q_from: home,
            q_to: home,
            finger_target: FINGER_TRAVEL,
            finger_setpoint: FINGER_TRAVEL,
        };
        arm.set_configuration(pw, &home);
        arm
    }

    /// Teleport the arm to joint configuration `q` (at rest), fingers open.
    pub fn set_configuration(&mut self, pw: &mut PhysicsWorld, q: &Joints) {
        match &self.joints {
            ArmJoints::Multibody(h) | ArmJoints::Mixed(h, _) => {
                let Some((mb, _)) = pw.multibody_joints.get_mut(h[0]) else {
                    return;
                };
                mb.forward_kinematics(&pw.bodies, true);
                let n = mb.ndofs();
                let mut disp = vec![0f32; n];
                for i in 0..DOF.min(n) {
                    let cur = mb
                        .link(i + 1)
                        .map(|l| l.joint().coords()[3] as f64)
                        .unwrap_or(0.0);
                    disp[i] = (q[i] - cur) as f32;
                }
                for k in 0..2 {
                    if DOF + k < n {
                        let cur = mb
                            .link(DOF + 1 + k)
                            .map(|l| l.joint().coords()[0] as f64)
                            .unwrap_or(0.0);
                        disp[DOF + k] = (FINGER_TRAVEL - cur) as f32;
                    }
                }
                mb.apply_displacements(&disp);
                mb.generalized_velocity_mut().fill(0.0);
                for (i, a) in mb.armature_mut().iter_mut().enumerate() {
                    *a = if i < DOF {
                        self.params.armature as f32
                    } else {
                        0.0
                    };
                }
                for (i, d) in mb.damping_mut().iter_mut().enumerate() {
                    *d = if i < DOF {
                        self.params.joint_damping as f32
                    } else {
                        0.0
                    };
                }
                mb.forward_kinematics(&pw.bodies, true);
                mb.update_rigid_bodies(&mut pw.bodies, true);
            }
            ArmJoints::Impulse(_) => {}
        }
        match &self.joints {
            ArmJoints::Multibody(_) => {}
            ArmJoints::Mixed(..) => {
                let link7 = conv::iso(pw.bodies[self.links[DOF - 1]].position());
                for k in 0..2 {
                    let rb = &mut pw.bodies[self.fingers[k]];
                    rb.set_position(conv::pose(&finger_pose(&link7, k, FINGER_TRAVEL)), true);
                    rb.set_linvel(rapier3d::math::Vector::ZERO, true);
                    rb.set_angvel(rapier3d::math::Vector::ZERO, true);
                }
            }
            ArmJoints::Impulse(_) => {
                let poses = kinematics::link_poses(q);
                for i in 0..DOF {
                    let rb = &mut pw.bodies[self.links[i]];
                    rb.set_position(conv::pose(&(self.base_pose * poses[i])), true);
                    rb.set_linvel(rapier3d::math::Vector::ZERO, true);
                    rb.set_angvel(rapier3d::math::Vector::ZERO, true);
                }
                let link7 = self.base_pose * poses[DOF - 1];
                for k in 0..2 {
                    let rb = &mut pw.bodies[self.fingers[k]];
                    rb.set_position(conv::pose(&finger_pose(&link7, k, FINGER_TRAVEL)), true);
                    rb.set_linvel(rapier3d::math::Vector::ZERO, true);
                    rb.set_angvel(rapier3d::math::Vector::ZERO, true);
                }
            }
        }
        self.q_from = *q;
        self.q_to = *q;
        self.finger_target = FINGER_TRAVEL;
        self.finger_setpoint = FINGER_TRAVEL;
    }

    fn body_pose(&self, pw: &PhysicsWorld, h: RigidBodyHandle) -> Iso {
        conv::iso(pw.bodies[h].position())
    }

    /// Measured joint angles.
    pub fn joints(&self, pw: &PhysicsWorld) -> Joints {
        let mut q = Joints::zeros();
        match &self.joints {
            ArmJoints::Multibody(h) | ArmJoints::Mixed(h, _) => {
                for i in 0..DOF {
                    if let Some((mb, id)) = pw.multibody_joints.get(h[i]) {
                        if let Some(link) = mb.link(id) {
                            q[i] = link.joint().coords()[3] as f64;
                        }
                    }
                }
            }
            ArmJoints::Impulse(_) => {
                let mut parent = self.base_pose;
                for i in 0..DOF {
                    let child = self.body_pose(pw, self.links[i]);
                    let (f1, f2) = &self.frames[i];
                    let rel = (parent * f1).inverse() * (child * f2);
                    let v = rel.rotation.scaled_axis();
                    // Unwrap toward the commanded angle (joint 6 ranges beyond pi).
                    let mut a = v.x;
                    let r = self.q_to[i];
                    while a - r > std::f64::consts::PI {
                        a -= std::f64::consts::TAU;
                    }
                    while r - a > std::f64::consts::PI {
                        a += std::f64::consts::TAU;
                    }
                    q[i] = a;
                    parent = child;
                }
            }
        }
        q
    }

    /// World pose of link 7.
    pub fn link7(&self, pw: &PhysicsWorld) -> Iso {
        self.body_pose(pw, self.links[DOF - 1])
    }

    /// World pose of the tool centre point.
    pub fn tcp(&self, pw: &PhysicsWorld) -> Iso {
        self.link7(pw) * kinematics::tcp_from_link7()
    }

    /// Opening of each finger (m), measured from the bodies.
    pub fn finger_openings(&self, pw: &PhysicsWorld) -> [f64; 2] {
        let hand = self.link7(pw) * kinematics::hand_from_link7();
        let y = hand.rotation * Vector3::y();
        let o = hand.translation.vector;
        let mut out = [0.0; 2];
        for (k, sign) in [1.0f64, -1.0].into_iter().enumerate() {
            let p = conv::v64(pw.bodies[self.fingers[k]].translation());
            out[k] = (p - o).dot(&y) * sign;
        }
        out
    }

    /// Distance between the finger pads (m).
    pub fn gripper_opening(&self, pw: &PhysicsWorld) -> f64 {
        let o = self.finger_openings(pw);
        (o[0] + o[1]).max(0.0)
    }

    /// Command a new control step: joint targets reached at its end, and a finger opening.
    pub fn command(&mut self, pw: &PhysicsWorld, q_to: Joints, finger_target: f64) {
        self.q_from = self.joints(pw);
        self.q_to = q_to;
        self.finger_target = finger_target.clamp(-0.01, FINGER_TRAVEL);
    }

    fn with_joint(&self, pw: &mut PhysicsWorld, j: usize, f: impl FnOnce(&mut GenericJoint)) {
        let mb_handle = match &self.joints {
            ArmJoints::Multibody(h) => Some(h[j]),
            ArmJoints::Mixed(h, _) if j < DOF => Some(h[j]),
            _ => None,
        };
        let imp_handle = match &self.joints {
            ArmJoints::Impulse(h) => Some(h[j]),
            ArmJoints::Mixed(_, f) if j >= DOF => Some(f[j - DOF]),
            _ => None,
        };
        if let Some(h) = mb_handle {
            if let Some((mb, id)) = pw.multibody_joints.get_mut(h) {
                if let Some(link) = mb.link_mut(id) {
                    f(&mut link.joint.data);
                }
            }
        } else if let Some(h) = imp_handle {
            if let Some(joint) = pw.impulse_joints.get_mut(h, true) {
                f(&mut joint.data);
            }
        }
    }

    /// Hand the joint-limit constraints of the multibody to the solver only for the joints
    /// that could reach a limit during the next physics step.
    ///
    /// Rapier builds a limit row for every limited multibody DoF at every solver iteration
    /// (an LU solve against the mass matrix and a row in every PGS sweep), but the row can
    /// only act while the joint is past its limit (its impulse bounds are `[0, 0]`
    /// otherwise), and the motor row uses the limits only to clamp its target velocity
    /// within one solver step of them. A joint farther from both limits than
    /// [`LIMIT_REACH_ANG`] / [`LIMIT_REACH_LIN`] plus four steps of its current (or
    /// commanded) speed cannot get there within one physics step, so dropping its rows
    /// changes nothing but the cost: the simulation stays bit for bit the same.
    fn gate_limits(&self, pw: &mut PhysicsWorld, arm_target_vel: &[f64; DOF]) {
        let (handles, n) = match &self.joints {
            ArmJoints::Multibody(h) => (h, DOF + 2),
            ArmJoints::Mixed(h, _) => (h, DOF),
            ArmJoints::Impulse(_) => return,
        };
        let dt = pw.integration_parameters.dt as f64;
        for (j, h) in handles.iter().enumerate().take(n) {
            let Some((mb, id)) = pw.multibody_joints.get_mut(*h) else {
                continue;
            };
            let Some(a) = mb.link(id).map(|l| l.assembly_id()) else {
                continue;
            };
            let v = mb.generalized_velocity().get(a).copied().unwrap_or(0.0) as f64;
            let Some(link) = mb.link_mut(id) else {
                continue;
            };
            let (axis, mask, coord, reach, v_cmd) = if j < DOF {
                (
                    JointAxis::AngX,
                    JointAxesMask::ANG_X,
                    3,
                    LIMIT_REACH_ANG,
                    arm_target_vel[j],
                )
            } else {
                (
                    JointAxis::LinX,
                    JointAxesMask::LIN_X,
                    0,
                    LIMIT_REACH_LIN,
                    0.0,
                )
            };
            let lim = link.joint.data.limits[axis as usize];
            let q = link.joint.coords()[coord] as f64;
            let reach = reach + 4.0 * (v.abs() + v_cmd.abs()) * dt;
            let near = q - (lim.min as f64) < reach || (lim.max as f64) - q < reach;
            let data = &mut link.joint.data;
            if near {
                data.limit_axes |= mask;
            } else {
                data.limit_axes &= !mask;
            }
        }
    }

    /// Update the motors for sub-step `k` of `n` of a control step lasting `period` seconds.
    pub fn apply_motors(&mut self, pw: &mut PhysicsWorld, k: usize, n: usize, period: f64) {
        let t = (k + 1) as f64 / n as f64;
        let mut target_vel = [0.0; DOF];
        for (i, v) in target_vel.iter_mut().enumerate() {
            *v = (self.q_to[i] - self.q_from[i]) / period;
        }
        self.gate_limits(pw, &target_vel);
        for i in 0..DOF {
            let target = self.q_from[i] + (self.q_to[i] - self.q_from[i]) * t;
            let vel = (self.q_to[i] - self.q_from[i]) / period;
            let (kp, kd) = (
                self.params.stiffness[i] as f32,
                self.params.damping[i] as f32,
            );
            self.with_joint(pw, i, |j| {
                j.set_motor(JointAxis::AngX, target as f32, vel as f32, kp, kd);
            });
        }
        {
            let step = self.params.finger_speed * period / n as f64;
            // Keep the set point near the fingers so that reversing (opening after a squeeze)
            // acts at once: at most 2 mm behind them when opening, 2 cm past them when closing.
            let o = self.finger_openings(pw);
            let actual = (o[0] + o[1]) / 2.0;
            if self.finger_target > self.finger_setpoint {
                self.finger_setpoint = self.finger_setpoint.max(actual - 0.002);
            } else {
                self.finger_setpoint = self.finger_setpoint.min(actual + 0.002).max(actual - 0.02);
            }
            let d = (self.finger_target - self.finger_setpoint).clamp(-step, step);
            self.finger_setpoint += d;
            let (kf, df) = (
                self.params.finger_stiffness as f32,
                self.params.finger_damping as f32,
            );
            let target = self.finger_setpoint as f32;
            let coupled = matches!(self.joints, ArmJoints::Multibody(_));
            for f in 0..(if coupled { 1 } else { 2 }) {
                self.with_joint(pw, DOF + f, |j| {
                    j.set_motor_position(JointAxis::LinX, target, kf, df);
                });
            }
        }
    }

    /// All rigid bodies of the arm (base, links, fingers).
    pub fn bodies(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        std::iter::once(self.base)
            .chain(self.links.iter().copied())
            .chain(self.fingers.iter().copied())
    }
}
