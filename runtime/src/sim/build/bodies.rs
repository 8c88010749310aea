//! The rapier bodies of the scene's entities: fixed bodies for the arena and fixtures,
//! dynamic ones for objects (mass from the catalog), and each fixture's moving parts on
//! impulse joints (prismatic for drawers, revolute for doors and knobs) with limits and a
//! velocity motor as resistance. Inserted in scene order (determinism).

use super::super::{conv, groups, user_data, EntitySim, Owner, Part};
use super::placement::Spawn;
use super::shapes::Shapes;
use crate::sim::catalog::{Catalog, Category, CategoryKind};
use crate::sim::geometry::{self, V3};
use nsvla_compiler::scene::model::{Entity, EntityKind};
use rapier3d::prelude::*;

/// Linear damping of objects (1/s).
const OBJECT_LINEAR_DAMPING: f32 = 0.05;
/// Angular damping of objects (1/s).
const OBJECT_ANGULAR_DAMPING: f32 = 0.1;
/// Mass of an object whose category gives none (kg).
const DEFAULT_MASS: f64 = 0.05;
/// Mass of a moving part whose body the category gives none for (kg).
const DEFAULT_PART_MASS: f64 = 0.5;
/// The least damping of a joint (its resistance, N s/m or N m s/rad).
const MIN_JOINT_DAMPING: f64 = 0.05;
/// Force cap of a drawer's resistance (N) ...
const SLIDE_MAX_FORCE: f32 = 40.0;
/// ... and torque cap of a door's or knob's (N m).
const HINGE_MAX_TORQUE: f32 = 5.0;

fn color_of(category: &str) -> [f32; 3] {
    match category {
        "kitchen_table" | "table" | "study_table" => [0.55, 0.42, 0.30],
        "living_room_table" => [0.45, 0.32, 0.22],
        "floor" => [0.62, 0.60, 0.56],
        "akita_black_bowl" => [0.08, 0.08, 0.09],
        "white_bowl" | "plate" | "porcelain_mug" => [0.92, 0.92, 0.90],
        "glazed_rim_porcelain_ramekin" => [0.85, 0.80, 0.70],
        "wooden_cabinet" | "wooden_tray" | "wooden_two_layer_shelf" | "wine_rack" => {
            [0.62, 0.40, 0.20]
        }
        "white_cabinet" => [0.90, 0.90, 0.86],
        "flat_stove" => [0.25, 0.25, 0.28],
        "microwave" => [0.75, 0.75, 0.78],
        "basket" => [0.72, 0.58, 0.35],
        "cookies" => [0.80, 0.55, 0.20],
        "cream_cheese" => [0.85, 0.85, 0.95],
        "butter" => [0.95, 0.85, 0.35],
        "chocolate_pudding" => [0.40, 0.22, 0.10],
        "alphabet_soup" => [0.85, 0.20, 0.15],
        "tomato_sauce" => [0.80, 0.10, 0.10],
        "ketchup" => [0.85, 0.05, 0.05],
        "milk" => [0.95, 0.95, 0.95],
        "orange_juice" => [0.98, 0.60, 0.10],
        "bbq_sauce" => [0.35, 0.15, 0.08],
        "salad_dressing" | "new_salad_dressing" => [0.70, 0.80, 0.30],
        "moka_pot" => [0.70, 0.70, 0.72],
        "chefmate_8_frypan" => [0.15, 0.15, 0.15],
        "wine_bottle" => [0.20, 0.35, 0.15],
        "red_coffee_mug" => [0.75, 0.10, 0.10],
        "white_yellow_mug" => [0.95, 0.85, 0.30],
        "black_book" => [0.10, 0.10, 0.12],
        "yellow_book" => [0.95, 0.80, 0.20],
        "desk_caddy" => [0.35, 0.35, 0.40],
        _ => {
            let h = category
                .bytes()
                .fold(7u32, |h, b| h.wrapping_mul(31).wrapping_add(b as u32));
            [
                ((h & 0xff) as f32) / 255.0,
                (((h >> 8) & 0xff) as f32) / 255.0,
                (((h >> 16) & 0xff) as f32) / 255.0,
            ]
        }
    }
}

/// Insert entity `i` (`e`, the arena if `is_arena`) into `pw` at its spawn: its root body
/// and collider, and a fixture's moving parts.
pub fn insert_entity(
    pw: &mut PhysicsWorld,
    i: usize,
    e: &Entity,
    is_arena: bool,
    spawn: &Spawn,
    sh: &Shapes,
) -> EntitySim {
    let cat = Catalog::get().category(&e.category);
    let fixture = e.kind == EntityKind::Fixture;
    let friction = cat.map(|c| c.sliding_friction()).unwrap_or(1.0) as f32;
    let body = if fixture {
        RigidBodyBuilder::fixed()
            .pose(conv::pose(&spawn.pose))
            .build()
    } else {
        RigidBodyBuilder::dynamic()
            .pose(conv::pose(&spawn.pose))
            .linear_damping(OBJECT_LINEAR_DAMPING)
            .angular_damping(OBJECT_ANGULAR_DAMPING)
            .build()
    };
    let bh = pw.bodies.insert(body);
    let (membership, filter) = if is_arena {
        (groups::ARENA, Group::ALL)
    } else if fixture {
        (groups::FIXTURE, Group::ALL)
    } else {
        (groups::OBJECT, Group::ALL)
    };
    let mass = cat
        .and_then(|c| c.mass)
        .filter(|m| *m > 0.0)
        .unwrap_or(DEFAULT_MASS);
    let density = if fixture {
        0.0
    } else {
        (mass / sh.root_volume.max(1e-9)) as f32
    };
    let col = ColliderBuilder::new(sh.root.clone())
        .density(density)
        .friction(friction)
        .friction_combine_rule(CoefficientCombineRule::Max)
        .restitution(0.0)
        .collision_groups(InteractionGroups::new(
            membership,
            filter,
            InteractionTestMode::And,
        ))
        .user_data(user_data(Owner::Entity(i), 0))
        .build();
    pw.colliders.insert_with_parent(col, bh, &mut pw.bodies);
    let (parts, part_shapes) = match cat.filter(|c| c.kind == CategoryKind::Fixture) {
        Some(cat) => insert_parts(pw, i, cat, bh, spawn, sh, friction),
        None => (Vec::new(), Vec::new()),
    };
    EntitySim {
        name: e.name.clone(),
        category: e.category.clone(),
        fixture,
        cat,
        body: bh,
        parts,
        generic_half: sh.generic_half,
        is_arena,
        shape: sh.root.clone(),
        part_shapes,
        color: color_of(&e.category),
    }
}

/// Insert fixture `i`'s moving parts, jointed to its root body `bh`: a dynamic body per
/// joint at the spawn's joint value, colliding with the arm and objects only, on a
/// prismatic or revolute impulse joint with the joint's limits and a capped velocity
/// motor (force = damping x -velocity) as resistance.
fn insert_parts(
    pw: &mut PhysicsWorld,
    i: usize,
    cat: &Category,
    bh: RigidBodyHandle,
    spawn: &Spawn,
    sh: &Shapes,
    friction: f32,
) -> (Vec<Part>, Vec<SharedShape>) {
    let mut parts = Vec::new();
    let mut part_shapes = Vec::new();
    for (k, j) in cat.joints.iter().enumerate() {
        let q = spawn.joints.get(k).copied().unwrap_or(0.0);
        let pose = spawn.pose * geometry::joint_offset(j, q);
        let pb = pw
            .bodies
            .insert(RigidBodyBuilder::dynamic().pose(conv::pose(&pose)).build());
        let (s, vol) = sh.parts[k].clone();
        let pmass = cat.explicit_body_mass(&j.body).unwrap_or(DEFAULT_PART_MASS);
        let col = ColliderBuilder::new(s.clone())
            .density((pmass / vol.max(1e-9)) as f32)
            .friction(friction)
            .friction_combine_rule(CoefficientCombineRule::Max)
            .collision_groups(InteractionGroups::new(
                groups::PART,
                groups::ARM | groups::OBJECT,
                InteractionTestMode::And,
            ))
            .user_data(user_data(Owner::Entity(i), k + 1))
            .build();
        pw.colliders.insert_with_parent(col, pb, &mut pw.bodies);
        let axis = V3::new(j.axis[0], j.axis[1], j.axis[2]).normalize();
        let anchor = conv::v(&V3::new(j.pos[0], j.pos[1], j.pos[2]));
        let [lo, hi] = j.range;
        // Resistance: viscous damping as a velocity motor (force = c * -v), capped.
        let damping = j.damping.max(MIN_JOINT_DAMPING);
        let data: GenericJoint = if j.is_slide() {
            PrismaticJointBuilder::new(conv::v(&axis))
                .local_anchor1(anchor)
                .local_anchor2(anchor)
                .limits([lo as f32, hi as f32])
                .motor_model(MotorModel::ForceBased)
                .motor_velocity(0.0, damping as f32)
                .motor_max_force(SLIDE_MAX_FORCE)
                .contacts_enabled(false)
                .build()
                .into()
        } else {
            RevoluteJointBuilder::new(conv::v(&axis))
                .local_anchor1(anchor)
                .local_anchor2(anchor)
                .limits([lo as f32, hi as f32])
                .motor_model(MotorModel::ForceBased)
                .motor_velocity(0.0, damping as f32)
                .motor_max_force(HINGE_MAX_TORQUE)
                .contacts_enabled(false)
                .build()
                .into()
        };
        let jh = pw.impulse_joints.insert(bh, pb, data, true);
        parts.push(Part {
            spec: j.clone(),
            body: pb,
            joint: jh,
        });
        part_shapes.push(s);
    }
    (parts, part_shapes)
}
