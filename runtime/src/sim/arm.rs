//! The simulated arm: a 7-link rapier multibody with Panda kinematics (see
//! [`crate::kinematics`]), position motors with velocity feed-forward and torque limits on
//! every joint, gravity-compensated links (as robosuite does), and a two-finger parallel
//! gripper whose fingers ride on prismatic impulse joints with force-limited motors.
//! Objects are held by friction only.

use super::conv;
use super::groups;
use crate::geometry::{Iso, V3};
use crate::kinematics::{self, Joints, DOF};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

/// Finger half-thickness along the closing axis, half-width, half-length (m).
pub const FINGER_HALF: [f64; 3] = [0.0105, 0.006, 0.0268];
/// Finger centre below the flange, along the hand's z (m).
pub const FINGER_Z: f64 = 0.0852;
/// Maximum opening of one finger (m); the gripper opens to twice this.
pub const FINGER_TRAVEL: f64 = 0.04;

/// Tunable physical parameters of the arm.
#[derive(Clone, Copy, Debug)]
pub struct ArmParams {
    pub stiffness: [f64; DOF],
    pub damping: [f64; DOF],
    pub armature: f64,
    pub joint_damping: f64,
    pub finger_stiffness: f64,
    pub finger_damping: f64,
    pub finger_force: f64,
    pub finger_mass: f64,
    pub finger_friction: f64,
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
        }
    }
}

/// Handles and control state of the arm.
#[derive(Clone, Debug)]
pub struct Arm {
    pub params: ArmParams,
    /// World pose of the arm base (link 0).
    pub base_pose: Iso,
    pub base: RigidBodyHandle,
    pub links: [RigidBodyHandle; DOF],
    pub joints: [MultibodyJointHandle; DOF],
    pub fingers: [RigidBodyHandle; 2],
    pub finger_joints: [ImpulseJointHandle; 2],
    pub home: Joints,
    /// Joint targets at the start and end of the current control step.
    pub q_from: Joints,
    pub q_to: Joints,
    /// Target opening of each finger (m).
    pub finger_target: f64,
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
        5 => (1.67, [0.06, -0.01, 0.01], [0.002, 0.004, 0.005]),
        _ => (1.47, [0.0, 0.0, 0.12], [0.012, 0.012, 0.004]),
    }
}

fn rot_y(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a)
}

/// Joint `i`'s frames in the parent and child link frames (joint axis = frame x axis).
fn joint_frames(i: usize) -> (Iso, Iso) {
    let (a, d, alpha) = kinematics::DH[i];
    let r = rot_y(-std::f64::consts::FRAC_PI_2);
    let f1 = Iso::from_parts(
        Translation3::new(a, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha) * r,
    );
    let f2 = Iso::from_parts(Translation3::new(0.0, 0.0, -d), r);
    (f1, f2)
}

fn arm_groups() -> InteractionGroups {
    InteractionGroups::new(groups::ARM, Group::ALL ^ groups::ARM, InteractionTestMode::And)
}

fn capsule_between(a: &V3, b: &V3, r: f64) -> SharedShape {
    if (a - b).norm() < 1e-6 {
        SharedShape::ball(r as f32)
    } else {
        SharedShape::capsule(conv::v(a), conv::v(b), r as f32)
    }
}

impl Arm {
    /// Build the arm at `base_pose` in joint configuration `home`. The multibody's root is a
    /// fixed body; link poses are set by forward kinematics on the first step.
    pub fn build(
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        impulse_joints: &mut ImpulseJointSet,
        multibody_joints: &mut MultibodyJointSet,
        base_pose: Iso,
        home: Joints,
        params: ArmParams,
    ) -> Arm {
        let user = |id: u128| super::user_data(super::Owner::Arm, id as usize);
        let base = bodies.insert(RigidBodyBuilder::fixed().pose(conv::pose(&base_pose)));
        let c = ColliderBuilder::new(capsule_between(&V3::new(0.0, 0.0, 0.05), &V3::new(0.0, 0.0, 0.2), 0.07))
            .density(0.0)
            .collision_groups(arm_groups())
            .user_data(user(0))
            .build();
        colliders.insert_with_parent(c, base, bodies);

        let poses = kinematics::link_poses(&home);
        let mut links = Vec::with_capacity(DOF);
        let mut joints = Vec::with_capacity(DOF);
        let mut parent = base;
        for i in 0..DOF {
            let (m, com, inertia) = link_mass(i);
            let world = base_pose * poses[i];
            let rb = RigidBodyBuilder::dynamic()
                .pose(conv::pose(&world))
                .gravity_scale(0.0)
                .additional_mass_properties(MassProperties::new(
                    conv::v(&V3::from(com)),
                    m as f32,
                    conv::v(&V3::from(inertia)),
                ))
                .build();
            let h = bodies.insert(rb);
            // Collision geometry: a capsule from this joint to the next one.
            let shape = if i + 1 < DOF {
                let next = kinematics::link_transform(i + 1, 0.0).translation.vector;
                let r = if i < 4 { 0.06 } else { 0.05 };
                capsule_between(&V3::zeros(), &next, r)
            } else {
                // Link 7: the flange disc and the hand.
                let hand = kinematics::hand_from_link7();
                let hand_box = hand * Translation3::new(0.0, 0.0, 0.03);
                SharedShape::compound(vec![
                    (conv::pose(&Iso::identity()), SharedShape::capsule(rapier3d::math::Vector::new(0.0, 0.0, 0.0), rapier3d::math::Vector::new(0.0, 0.0, 0.09), 0.045)),
                    (conv::pose(&hand_box), SharedShape::cuboid(0.025, 0.095, 0.03)),
                ])
            };
            let c = ColliderBuilder::new(shape)
                .density(0.0)
                .friction(0.8)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(arm_groups())
                .user_data(user(i as u128 + 1))
                .build();
            colliders.insert_with_parent(c, h, bodies);

            let (f1, f2) = joint_frames(i);
            let (lo, hi) = kinematics::LIMITS[i];
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(conv::pose(&f1))
                .local_frame2(conv::pose(&f2))
                .limits(JointAxis::AngX, [lo as f32, hi as f32])
                .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                .motor_position(JointAxis::AngX, home[i] as f32, params.stiffness[i] as f32, params.damping[i] as f32)
                .motor_max_force(JointAxis::AngX, kinematics::MAX_TORQUE[i] as f32)
                .contacts_enabled(false)
                .build();
            let jh = multibody_joints.insert(parent, h, joint, true).expect("a fresh arm link joins the chain");
            links.push(h);
            joints.push(jh);
            parent = h;
        }
        let links: [RigidBodyHandle; DOF] = links.try_into().expect("7 links");
        let joints: [MultibodyJointHandle; DOF] = joints.try_into().expect("7 joints");

        // Fingers.
        let hand = kinematics::hand_from_link7();
        let link7_world = base_pose * poses[DOF - 1];
        let hand_y = hand.rotation * Vector3::y();
        let mut fingers = Vec::new();
        let mut finger_joints = Vec::new();
        for (k, sign) in [1.0f64, -1.0].into_iter().enumerate() {
            let s = FINGER_TRAVEL;
            let origin = hand * Point3::new(0.0, sign * s, 0.0);
            let world = link7_world * Iso::from_parts(Translation3::from(origin.coords), hand.rotation);
            let rb = RigidBodyBuilder::dynamic()
                .pose(conv::pose(&world))
                .additional_solver_iterations(4)
                .build();
            let fh = bodies.insert(rb);
            let half = FINGER_HALF;
            let center = Iso::translation(0.0, sign * half[1], FINGER_Z);
            let vol = 8.0 * half[0] * half[1] * half[2];
            let c = ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
                .position(conv::pose(&center))
                .density((params.finger_mass / vol) as f32)
                .friction(params.finger_friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(arm_groups())
                .user_data(user(8 + k as u128))
                .build();
            colliders.insert_with_parent(c, fh, bodies);
            let axis1 = hand_y * sign;
            let joint = PrismaticJointBuilder::new(conv::v(&axis1))
                .local_axis2(conv::v(&(Vector3::y() * sign)))
                .local_anchor1(conv::v(&hand.translation.vector))
                .local_anchor2(rapier3d::math::Vector::ZERO)
                .limits([0.0, FINGER_TRAVEL as f32])
                .motor_model(MotorModel::ForceBased)
                .motor_position(s as f32, params.finger_stiffness as f32, params.finger_damping as f32)
                .motor_max_force(params.finger_force as f32)
                .contacts_enabled(false);
            let jh = impulse_joints.insert(links[DOF - 1], fh, joint, true);
            fingers.push(fh);
            finger_joints.push(jh);
        }
        let mut arm = Arm {
            params,
            base_pose,
            base,
            links,
            joints,
            fingers: [fingers[0], fingers[1]],
            finger_joints: [finger_joints[0], finger_joints[1]],
            home,
            q_from: home,
            q_to: home,
            finger_target: FINGER_TRAVEL,
        };
        arm.set_configuration(bodies, multibody_joints, &home);
        arm
    }

    /// Teleport the arm to joint configuration `q` (at rest), fingers open.
    pub fn set_configuration(&mut self, bodies: &mut RigidBodySet, mbj: &mut MultibodyJointSet, q: &Joints) {
        let Some((mb, _)) = mbj.get_mut(self.joints[0]) else { return };
        // Fix the root's degrees of freedom first (a fixed root has none).
        mb.forward_kinematics(bodies, true);
        let current = self.read_joints_mb(mb);
        let disp: Vec<f32> = (0..DOF).map(|i| (q[i] - current[i]) as f32).collect();
        if mb.ndofs() == DOF {
            mb.apply_displacements(&disp);
            mb.generalized_velocity_mut().fill(0.0);
            for a in mb.armature_mut().iter_mut() {
                *a = self.params.armature as f32;
            }
            for d in mb.damping_mut().iter_mut() {
                *d = self.params.joint_damping as f32;
            }
        }
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
        self.q_from = *q;
        self.q_to = *q;
        // Place the fingers on the hand, open.
        let link7 = *bodies[self.links[DOF - 1]].position();
        let hand = kinematics::hand_from_link7();
        for (k, sign) in [1.0f64, -1.0].into_iter().enumerate() {
            let origin = hand * Point3::new(0.0, sign * FINGER_TRAVEL, 0.0);
            let world = conv::iso(&link7) * Iso::from_parts(Translation3::from(origin.coords), hand.rotation);
            let rb = &mut bodies[self.fingers[k]];
            rb.set_position(conv::pose(&world), true);
            rb.set_linvel(rapier3d::math::Vector::ZERO, true);
            rb.set_angvel(rapier3d::math::Vector::ZERO, true);
        }
        self.finger_target = FINGER_TRAVEL;
    }

    fn read_joints_mb(&self, mb: &Multibody) -> Joints {
        let mut q = Joints::zeros();
        for i in 0..DOF {
            if let Some(link) = mb.link(i + 1) {
                q[i] = link.joint().coords()[3] as f64;
            }
        }
        q
    }

    /// Measured joint angles.
    pub fn joints(&self, mbj: &MultibodyJointSet) -> Joints {
        let mut q = Joints::zeros();
        for i in 0..DOF {
            if let Some((mb, id)) = mbj.get(self.joints[i]) {
                if let Some(link) = mb.link(id) {
                    q[i] = link.joint().coords()[3] as f64;
                }
            }
        }
        q
    }

    /// World pose of link 7.
    pub fn link7(&self, bodies: &RigidBodySet) -> Iso {
        conv::iso(bodies[self.links[DOF - 1]].position())
    }

    /// World pose of the tool centre point, from the simulated link 7.
    pub fn tcp(&self, bodies: &RigidBodySet) -> Iso {
        self.link7(bodies) * kinematics::tcp_from_link7()
    }

    /// Opening of each finger (m), measured from the bodies.
    pub fn finger_openings(&self, bodies: &RigidBodySet) -> [f64; 2] {
        let hand = self.link7(bodies) * kinematics::hand_from_link7();
        let y = hand.rotation * Vector3::y();
        let o = hand.translation.vector;
        let mut out = [0.0; 2];
        for (k, sign) in [1.0f64, -1.0].into_iter().enumerate() {
            let p = conv::v64(bodies[self.fingers[k]].translation());
            out[k] = (p - o).dot(&y) * sign;
        }
        out
    }

    /// Distance between the finger pads (m).
    pub fn gripper_opening(&self, bodies: &RigidBodySet) -> f64 {
        let o = self.finger_openings(bodies);
        (o[0] + o[1]).max(0.0)
    }

    /// Command a new control step: joint targets `q_to` reached at the end of the step, and
    /// a finger opening target.
    pub fn command(&mut self, mbj: &MultibodyJointSet, q_to: Joints, finger_target: f64) {
        self.q_from = self.joints(mbj);
        self.q_to = q_to;
        self.finger_target = finger_target.clamp(0.0, FINGER_TRAVEL);
    }

    /// Update the motors for sub-step `k` of `n` of a control step lasting `period` seconds.
    pub fn apply_motors(
        &self,
        mbj: &mut MultibodyJointSet,
        impulse_joints: &mut ImpulseJointSet,
        k: usize,
        n: usize,
        period: f64,
    ) {
        let t = (k + 1) as f64 / n as f64;
        for i in 0..DOF {
            let target = self.q_from[i] + (self.q_to[i] - self.q_from[i]) * t;
            let vel = (self.q_to[i] - self.q_from[i]) / period;
            if let Some((mb, id)) = mbj.get_mut(self.joints[i]) {
                if let Some(link) = mb.link_mut(id) {
                    link.joint.data.set_motor(
                        JointAxis::AngX,
                        target as f32,
                        vel as f32,
                        self.params.stiffness[i] as f32,
                        self.params.damping[i] as f32,
                    );
                }
            }
        }
        if k == 0 {
            for h in self.finger_joints {
                if let Some(j) = impulse_joints.get_mut(h, true) {
                    j.data.set_motor_position(
                        JointAxis::LinX,
                        self.finger_target as f32,
                        self.params.finger_stiffness as f32,
                        self.params.finger_damping as f32,
                    );
                }
            }
        }
    }

    /// All rigid bodies of the arm (base, links, fingers).
    pub fn bodies(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        std::iter::once(self.base).chain(self.links.iter().copied()).chain(self.fingers.iter().copied())
    }
}
