//! Building a [`World`] from a [`Scene`], by concern:
//! - the arena ([`ArenaSpec`]: its surface, workspace frame and where the arm stands);
//! - [`shapes`]: every entity's collision shapes (catalog geoms, or a generic box);
//! - [`placement`]: the initial state, fixtures then objects, by rejection sampling of the
//!   BDDL init regions with one seeded ChaCha stream and drops by shape casting;
//! - [`bodies`]: the rapier bodies, colliders and fixture joints at the sampled spawns;
//! - the arm (the Panda multibody at its home posture) and the settling steps.
//!
//! Invariant: the same scene and seed give the same world bit for bit (entities in scene
//! order; every random draw from the one stream, in the same order).

mod bodies;
mod placement;
mod shapes;

pub use shapes::{GENERIC_FIXTURE_HALF, GENERIC_OBJECT_HALF};

use super::arm::Arm;
use super::{SimConfig, World};
use crate::sim::catalog::{Catalog, Category};
use crate::sim::geometry::{Iso, Quat, V3};
use crate::sim::kinematics::{self, IkOptions, Joints};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::scene::model::Scene;
use placement::{Placement, Spawn};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

/// robosuite/LIBERO mount the arm this far behind the table's rear edge (m) ...
const BASE_BEHIND_TABLE: f64 = 0.16;
/// ... and, on the floor ("empty" arena), this far behind the workspace centre (m) ...
const BASE_BEHIND_CENTRE: f64 = 0.6;
/// ... this high above the support surface (m).
const BASE_HEIGHT: f64 = 0.012;
/// The arm's home: the TCP this far in front of the base (m) ...
const HOME_REACH: f64 = 0.45;
/// ... and this high above the support surface (m), pointing down.
const HOME_HEIGHT: f64 = 0.30;
/// Inverse-kinematics iterations for the home posture.
const HOME_IK_ITERS: usize = 200;
/// Inverse-kinematics iterations per control step (the world's servo).
const STEP_IK_ITERS: usize = 8;
/// Gravity (m/s^2, along -z).
const GRAVITY: f32 = 9.81;
/// Where the arena's surfaces are and where the arm stands.
#[derive(Clone, Debug)]
pub struct ArenaSpec {
    pub category: String,
    /// World height of the support surface.
    pub surface_z: f64,
    /// LIBERO's workspace offset: the frame of the table regions' ranges.
    pub workspace: [f64; 3],
    pub fixture_z_offset: f64,
    /// World position of the arm base.
    pub robot_base: V3,
}

impl ArenaSpec {
    pub fn from_category(cat: &Category) -> ArenaSpec {
        let ws = cat.workspace_offset.unwrap_or([0.0, 0.0, 0.0]);
        let surface_z = cat.surface_height.unwrap_or(ws[2]);
        let floor = cat.name == "floor";
        // robosuite/LIBERO mount the arm behind the table's rear edge; on the floor
        // ("empty" arena) behind the workspace centre.
        let x = if floor {
            ws[0] - BASE_BEHIND_CENTRE
        } else {
            let length = cat
                .nominal_size_in_code
                .map(|n| n[0])
                .unwrap_or(cat.bbox[0]);
            ws[0] - BASE_BEHIND_TABLE - length / 2.0
        };
        ArenaSpec {
            category: cat.name.clone(),
            surface_z,
            workspace: ws,
            fixture_z_offset: cat.fixture_z_offset.unwrap_or(0.0),
            robot_base: V3::new(x, ws[1], surface_z + BASE_HEIGHT),
        }
    }
    pub fn workspace_frame(&self) -> Iso {
        Iso::translation(self.workspace[0], self.workspace[1], self.workspace[2])
    }
}

/// The orientation of the TCP at home and for top-down work: approach down (TCP z = -world
/// z), fingers closing along world y.
pub fn tcp_down() -> Quat {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

/// A seed posture close to robosuite's Panda home.
pub fn seed_posture() -> Joints {
    Joints::from_column_slice(&[0.0, -0.3, 0.0, -2.4, 0.0, 2.1, std::f64::consts::FRAC_PI_4])
}

/// Build the world: the arena, every entity's shapes, the sampled initial state, the
/// rapier bodies and joints, the arm at home; then let it settle. The last `late` objects
/// of the scene are placed after all the others.
pub(super) fn build(
    scene: &Scene,
    seed: u64,
    cfg: SimConfig,
    late: usize,
) -> Result<World, Diagnostic> {
    let catalog = Catalog::get();
    let rng = ChaCha8Rng::seed_from_u64(seed);
    let mut warnings = Vec::new();
    let entities: Vec<_> = scene.entities().cloned().collect();

    let (arena, arena_cat) = find_arena(scene, &entities)?;
    let arena_spec = ArenaSpec::from_category(arena_cat);
    let ws_frame = arena_spec.workspace_frame();
    let shapes: Vec<shapes::Shapes> = entities
        .iter()
        .enumerate()
        .map(|(i, e)| {
            if i == arena {
                shapes::arena_shapes(arena_cat)
            } else {
                shapes::entity_shapes(e, catalog.category(&e.category), &mut warnings)
            }
        })
        .collect();

    let late_from = entities.len().saturating_sub(late);
    let mut placement = Placement::new(
        scene,
        &entities,
        arena,
        &arena_spec,
        &shapes,
        seed,
        rng,
        late_from,
    );
    placement.place_fixtures(&mut warnings)?;
    placement.place_objects(&mut warnings)?;
    let mut spawns = placement.spawns;

    let mut pw = physics_world(&cfg);
    let mut sims = Vec::with_capacity(entities.len());
    for (i, e) in entities.iter().enumerate() {
        let spawn = spawns[i].take().unwrap_or(Spawn {
            pose: ws_frame,
            joints: vec![],
        });
        sims.push(bodies::insert_entity(
            &mut pw,
            i,
            e,
            i == arena,
            &spawn,
            &shapes[i],
        ));
    }
    let arm = home_arm(&mut pw, &arena_spec, &cfg);

    let mut world = World {
        cfg,
        pw,
        scene: scene.clone(),
        entities: sims,
        arm,
        arena,
        arena_spec,
        step_index: 0,
        warnings,
        seed,
        ik: IkOptions {
            max_iters: STEP_IK_ITERS,
            ..IkOptions::default()
        },
        tcp_ref: None,
    };
    world.physics(cfg.settle_steps, false)?;
    Ok(world)
}

/// The scene's arena (its table or floor): its index and catalog category.
fn find_arena(
    scene: &Scene,
    entities: &[nsvla_compiler::scene::model::Entity],
) -> Result<(usize, &'static Category), Diagnostic> {
    let catalog = Catalog::get();
    let arena = entities
        .iter()
        .position(|e| catalog.category(&e.category).is_some_and(|c| c.is_arena()))
        .ok_or_else(|| {
            Diagnostic::new(Code::SimScene, format!("scene `{}` has no table or floor to stand on", scene.id))
                .with_help("declare one of kitchen_table, table, living_room_table, study_table or floor as a fixture")
        })?;
    let arena_cat = catalog
        .category(&entities[arena].category)
        .expect("checked above");
    Ok((arena, arena_cat))
}

/// An empty rapier world with the configured integration parameters.
fn physics_world(cfg: &SimConfig) -> PhysicsWorld {
    let mut pw = PhysicsWorld::new();
    pw.gravity = rapier3d::math::Vector::new(0.0, 0.0, -GRAVITY);
    let ip = &mut pw.integration_parameters;
    ip.dt = cfg.dt() as f32;
    ip.num_solver_iterations = cfg.solver_iterations;
    ip.num_internal_pgs_iterations = cfg.pgs_iterations;
    ip.normalized_allowed_linear_error = cfg.allowed_error as f32;
    ip.normalized_prediction_distance = cfg.prediction as f32;
    ip.contact_softness =
        SpringCoefficients::new(cfg.contact_hz as f32, cfg.contact_damping as f32);
    ip.static_contact_softness =
        SpringCoefficients::new(2.0 * cfg.contact_hz as f32, cfg.contact_damping as f32);
    pw
}

/// The arm on its base, in the home posture: the TCP pointing down in front of the base
/// (solved from robosuite's home as the seed).
fn home_arm(pw: &mut PhysicsWorld, arena_spec: &ArenaSpec, cfg: &SimConfig) -> Arm {
    let base_pose = Iso::translation(
        arena_spec.robot_base.x,
        arena_spec.robot_base.y,
        arena_spec.robot_base.z,
    );
    let home_tcp = Iso::from_parts(
        Translation3::new(
            arena_spec.robot_base.x + HOME_REACH,
            arena_spec.robot_base.y,
            arena_spec.surface_z + HOME_HEIGHT,
        ),
        tcp_down(),
    );
    let opt = IkOptions {
        max_iters: HOME_IK_ITERS,
        ..IkOptions::default()
    };
    let seed_q = seed_posture();
    let home = kinematics::ik(&(base_pose.inverse() * home_tcp), &seed_q, &seed_q, &opt).q;
    Arm::build(pw, base_pose, home, cfg.arm)
}
