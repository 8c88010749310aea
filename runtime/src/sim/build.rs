//! Building a [`World`] from a [`Scene`]: the arena, fixtures with their articulations,
//! objects as compound rigid bodies, placed by rejection sampling of the BDDL init regions
//! and dropped onto their supports by shape casting, then settled.

use super::arm::Arm;
use super::conv;
use super::groups;
use super::{user_data, EntitySim, Owner, Part, SimConfig, World};
use crate::sim::catalog::{Catalog, Category, CategoryKind, Geom, GeomShape};
use crate::sim::geometry::{self, quat_wxyz, Iso, Quat, RegionRef, V3};
use crate::sim::kinematics::{self, IkOptions, Joints};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::scene::model::{Atom, EntityKind, Scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::parry::query::{self as pq, ShapeCastOptions};
use rapier3d::prelude::*;

/// Thin collision boxes are thickened to at least this half extent (m) so that fingers
/// cannot tunnel through them.
const MIN_HALF: f64 = 0.0015;
/// Clearance between a placed object and its support before settling (m).
const DROP_CLEARANCE: f64 = 0.002;
const PLACEMENT_TRIES: usize = 200;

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
        // robosuite/LIBERO mount the arm 0.16 m behind the table's rear edge; on the floor
        // ("empty" arena) 0.6 m behind the workspace centre.
        let x = if floor {
            ws[0] - 0.6
        } else {
            let length = cat
                .nominal_size_in_code
                .map(|n| n[0])
                .unwrap_or(cat.bbox[0]);
            ws[0] - 0.16 - length / 2.0
        };
        ArenaSpec {
            category: cat.name.clone(),
            surface_z,
            workspace: ws,
            fixture_z_offset: cat.fixture_z_offset.unwrap_or(0.0),
            robot_base: V3::new(x, ws[1], surface_z + 0.012),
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

fn geom_part(g: &Geom, min_half: f64) -> (Iso, SharedShape, f64) {
    let pose = Iso::from_parts(
        Translation3::new(g.pos[0], g.pos[1], g.pos[2]),
        quat_wxyz(g.quat_wxyz),
    );
    match g.shape {
        GeomShape::Box(h) => {
            let h = [h[0].max(min_half), h[1].max(min_half), h[2].max(min_half)];
            (
                pose,
                SharedShape::cuboid(h[0] as f32, h[1] as f32, h[2] as f32),
                8.0 * h[0] * h[1] * h[2],
            )
        }
        GeomShape::Capsule {
            radius,
            half_length,
        } => {
            let a = rapier3d::math::Vector::new(0.0, 0.0, -half_length as f32);
            let b = rapier3d::math::Vector::new(0.0, 0.0, half_length as f32);
            let vol =
                std::f64::consts::PI * radius * radius * (2.0 * half_length + 4.0 / 3.0 * radius);
            (pose, SharedShape::capsule(a, b, radius as f32), vol)
        }
    }
}

/// Compound shape of the geoms selected by `keep`, with its total volume.
fn compound(cat: &Category, keep: impl Fn(&Geom) -> bool) -> Option<(SharedShape, f64)> {
    let mut parts = Vec::new();
    let mut vol = 0.0;
    for g in cat.collision_geoms.iter().filter(|g| keep(g)) {
        let (p, s, v) = geom_part(g, MIN_HALF);
        parts.push((conv::pose(&p), s));
        vol += v;
    }
    if parts.is_empty() {
        return None;
    }
    Some((SharedShape::compound(parts), vol))
}

/// A shape placed during sampling (before the rapier world exists).
struct Placed {
    entity: usize,
    pose: Iso,
    shape: SharedShape,
}

struct Plan {
    pose: Iso,
    joints: Vec<f64>,
}

fn pred_is(a: &Atom, name: &str) -> bool {
    a.pred.eq_ignore_ascii_case(name)
}

fn sample(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

/// Sample a point (world xy) and a yaw in a region with ranges.
fn sample_in_ranges(
    rng: &mut ChaCha8Rng,
    region: &nsvla_compiler::scene::model::Region,
    frame: &Iso,
) -> (V3, f64) {
    let k = if region.ranges.len() > 1 {
        rng.random_range(0..region.ranges.len())
    } else {
        0
    };
    let r = region.ranges[k];
    let x = sample(rng, r[0].min(r[2]), r[0].max(r[2]));
    let y = sample(rng, r[1].min(r[3]), r[1].max(r[3]));
    let yaw = region
        .yaw
        .map(|[a, b]| sample(rng, a.min(b), a.max(b)))
        .unwrap_or(0.0);
    let p = frame * Point3::new(x, y, 0.0);
    (p.coords, yaw)
}

fn intersects(shape: &SharedShape, pose: &Iso, placed: &[Placed], skip: Option<usize>) -> bool {
    let p = conv::pose(pose);
    placed.iter().filter(|o| Some(o.entity) != skip).any(|o| {
        pq::intersection_test(&p, shape.as_ref(), &conv::pose(&o.pose), o.shape.as_ref())
            .map(|r| r.intersecting)
            .unwrap_or(false)
    })
}

/// Drop `shape` straight down from `start`; the pose where it first touches something,
/// raised by the drop clearance. `None` when nothing is below.
fn drop_pose(shape: &SharedShape, start: &Iso, placed: &[Placed]) -> Option<Iso> {
    let p = conv::pose(start);
    let vel = rapier3d::math::Vector::new(0.0, 0.0, -1.0);
    let mut best: Option<f64> = None;
    let opts = ShapeCastOptions::with_max_time_of_impact(3.0);
    for o in placed {
        if let Ok(Some(hit)) = pq::cast_shapes(
            &p,
            vel,
            shape.as_ref(),
            &conv::pose(&o.pose),
            rapier3d::math::Vector::ZERO,
            o.shape.as_ref(),
            opts,
        ) {
            let t = hit.time_of_impact as f64;
            if best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        }
    }
    let t = best?;
    let mut pose = *start;
    pose.translation.vector.z -= t - DROP_CLEARANCE;
    Some(pose)
}

fn aabb_z(shape: &SharedShape, pose: &Iso) -> (f64, f64) {
    let a = shape.compute_aabb(&conv::pose(pose));
    (a.mins.z as f64, a.maxs.z as f64)
}

/// Initial joint values of a fixture from the scene's init atoms.
fn initial_joints(scene: &Scene, name: &str, cat: &Category, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let art = cat.articulation.clone().unwrap_or_default();
    let mut q: Vec<f64> = cat
        .joints
        .iter()
        .map(|_| {
            let r = art
                .init_close_sample_range
                .or(art.init_turnoff_sample_range);
            r.map(|[a, b]| sample(rng, a, b)).unwrap_or(0.0)
        })
        .collect();
    for a in &scene.init {
        let Some(arg) = a.args.first() else { continue };
        let joints: Vec<usize> = if arg == name {
            (0..cat.joints.len()).collect()
        } else if let Some(r) = scene.region(arg).filter(|r| r.target == name) {
            cat.sites
                .get(&r.local)
                .and_then(|s| s.joint.as_deref())
                .and_then(|j| cat.joint_index(j))
                .into_iter()
                .collect()
        } else {
            continue;
        };
        let range = if pred_is(a, "Open") {
            art.init_open_sample_range
        } else if pred_is(a, "Close") {
            art.init_close_sample_range
        } else if pred_is(a, "Turnon") {
            art.init_turnon_sample_range
        } else if pred_is(a, "Turnoff") {
            art.init_turnoff_sample_range
        } else {
            None
        };
        if let Some([lo, hi]) = range {
            for j in joints {
                q[j] = sample(rng, lo.min(hi), lo.max(hi));
            }
        }
    }
    q
}

/// The atom that places entity `name` initially (`On(name, X)` or `In(name, X)`).
fn placing_atom<'a>(scene: &'a Scene, name: &str) -> Option<&'a Atom> {
    scene
        .init
        .iter()
        .find(|a| (pred_is(a, "On") || pred_is(a, "In")) && a.args.len() == 2 && a.args[0] == name)
}

pub(super) fn build(scene: &Scene, seed: u64, cfg: SimConfig) -> Result<World, Diagnostic> {
    let catalog = Catalog::get();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut warnings = Vec::new();
    let entities: Vec<_> = scene.entities().cloned().collect();

    // ---- the arena -------------------------------------------------------------------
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
    let arena_spec = ArenaSpec::from_category(arena_cat);
    let ws_frame = arena_spec.workspace_frame();

    // Shapes per entity: root compound, part compounds.
    struct Shapes {
        root: SharedShape,
        root_volume: f64,
        parts: Vec<(SharedShape, f64)>,
        generic_half: Option<V3>,
    }
    let mut shapes: Vec<Shapes> = Vec::new();
    for (i, e) in entities.iter().enumerate() {
        let cat = catalog.category(&e.category);
        if i == arena {
            let (lo, hi) = if arena_spec.category == "floor" {
                ([-3.0, -3.0, -0.1], [3.0, 3.0, 0.0])
            } else {
                (arena_cat.bbox_min, arena_cat.bbox_max)
            };
            let half = V3::new(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2.0;
            let c = V3::new(hi[0] + lo[0], hi[1] + lo[1], hi[2] + lo[2]) / 2.0;
            let mut parts = vec![(
                conv::pose(&Iso::translation(c.x, c.y, c.z)),
                SharedShape::cuboid(half.x as f32, half.y as f32, half.z as f32),
            )];
            if arena_spec.category != "floor" {
                // The room's floor under the table, so that dropped things come to rest.
                parts.push((
                    conv::pose(&Iso::translation(0.0, 0.0, -0.05)),
                    SharedShape::cuboid(3.0, 3.0, 0.05),
                ));
            }
            let s = SharedShape::compound(parts);
            shapes.push(Shapes {
                root: s,
                root_volume: 1.0,
                parts: vec![],
                generic_half: None,
            });
            continue;
        }
        match cat {
            Some(cat) if !cat.collision_geoms.is_empty() => {
                let part_bodies: Vec<&str> = cat.joints.iter().map(|j| j.body.as_str()).collect();
                let (root, root_volume) =
                    compound(cat, |g| !part_bodies.contains(&g.body.as_str()))
                        .unwrap_or_else(|| (SharedShape::cuboid(0.01, 0.01, 0.01), 8e-6));
                let parts = cat
                    .joints
                    .iter()
                    .map(|j| {
                        compound(cat, |g| g.body == j.body)
                            .unwrap_or_else(|| (SharedShape::cuboid(0.01, 0.01, 0.01), 8e-6))
                    })
                    .collect();
                shapes.push(Shapes {
                    root,
                    root_volume,
                    parts,
                    generic_half: None,
                });
            }
            _ => {
                let half = if e.kind == EntityKind::Fixture {
                    V3::new(0.1, 0.1, 0.1)
                } else {
                    V3::new(0.03, 0.03, 0.03)
                };
                warnings.push(
                    Diagnostic::new(
                        Code::SimUnknownCategory,
                        format!(
                            "`{}` has category `{}`, which the simulator does not know",
                            e.name, e.category
                        ),
                    )
                    .with_note(format!("it is simulated as a {:.2} m box", half.x * 2.0))
                    .with_help("the known categories are listed in stdlib/OBJECTS.md"),
                );
                let s = SharedShape::compound(vec![(
                    conv::pose(&Iso::translation(0.0, 0.0, half.z)),
                    SharedShape::cuboid(half.x as f32, half.y as f32, half.z as f32),
                )]);
                shapes.push(Shapes {
                    root: s,
                    root_volume: 8.0 * half.x * half.y * half.z,
                    parts: vec![],
                    generic_half: Some(half),
                });
            }
        }
    }

    // ---- placement ---------------------------------------------------------------------
    let mut plans: Vec<Option<Plan>> = (0..entities.len()).map(|_| None).collect();
    let mut placed: Vec<Placed> = vec![Placed {
        entity: arena,
        pose: Iso::identity(),
        shape: shapes[arena].root.clone(),
    }];
    plans[arena] = Some(Plan {
        pose: Iso::identity(),
        joints: vec![],
    });

    let add_placed = |placed: &mut Vec<Placed>, i: usize, plan: &Plan, shapes: &[Shapes]| {
        placed.push(Placed {
            entity: i,
            pose: plan.pose,
            shape: shapes[i].root.clone(),
        });
        if let Some(cat) = catalog.category(&entities[i].category) {
            for (k, j) in cat.joints.iter().enumerate() {
                if let Some((s, _)) = shapes[i].parts.get(k) {
                    let q = plan.joints.get(k).copied().unwrap_or(0.0);
                    placed.push(Placed {
                        entity: i,
                        pose: plan.pose * geometry::joint_offset(j, q),
                        shape: s.clone(),
                    });
                }
            }
        }
    };

    // Fixtures first, in scene order.
    for (i, e) in entities.iter().enumerate() {
        if i == arena || e.kind != EntityKind::Fixture {
            continue;
        }
        let cat = catalog.category(&e.category);
        let joints = cat
            .map(|c| initial_joints(scene, &e.name, c, &mut rng))
            .unwrap_or_default();
        let bottom = cat.and_then(|c| c.placement_sites).map(|p| p.bottom_site_z);
        let region = placing_atom(scene, &e.name)
            .and_then(|a| scene.region(&a.args[1]))
            .filter(|r| !r.ranges.is_empty());
        let mut done = None;
        for _ in 0..PLACEMENT_TRIES {
            let (p, yaw) = match region {
                Some(r) => {
                    let frame = if r.target == entities[arena].name {
                        ws_frame
                    } else {
                        entities
                            .iter()
                            .position(|x| x.name == r.target)
                            .and_then(|t| plans[t].as_ref())
                            .map(|p| p.pose)
                            .unwrap_or(ws_frame)
                    };
                    sample_in_ranges(&mut rng, r, &frame)
                }
                None => (ws_frame.translation.vector, 0.0),
            };
            let z = match bottom {
                Some(b) => arena_spec.workspace[2] + arena_spec.fixture_z_offset - b,
                None => {
                    let (lo, _) = aabb_z(&shapes[i].root, &Iso::identity());
                    arena_spec.surface_z - lo
                }
            };
            let pose = Iso::from_parts(Translation3::new(p.x, p.y, z), geometry::yaw(yaw));
            let plan = Plan {
                pose,
                joints: joints.clone(),
            };
            // Fixtures may overlap the arena (LIBERO sinks some into the table); not each other.
            let others: Vec<Placed> = placed
                .iter()
                .filter(|o| o.entity != arena)
                .map(|o| Placed {
                    entity: o.entity,
                    pose: o.pose,
                    shape: o.shape.clone(),
                })
                .collect();
            if !intersects(&shapes[i].root, &pose, &others, None) {
                done = Some(plan);
                break;
            }
            if region.is_none() {
                break;
            }
        }
        let plan = done.ok_or_else(|| {
            Diagnostic::new(
                Code::SimPlacement,
                format!(
                    "fixture `{}` could not be placed without overlapping another fixture",
                    e.name
                ),
            )
            .with_note(format!(
                "{PLACEMENT_TRIES} samples of its init region were tried (seed {seed})"
            ))
        })?;
        if region.is_none() {
            warnings.push(Diagnostic::new(
                Code::SimInitAtom,
                format!(
                    "fixture `{}` has no init region with ranges; placed at the workspace centre",
                    e.name
                ),
            ));
        }
        add_placed(&mut placed, i, &plan, &shapes);
        plans[i] = Some(plan);
    }

    // Objects, supports before what they carry.
    let objects: Vec<usize> = (0..entities.len())
        .filter(|&i| entities[i].kind == EntityKind::Object && i != arena)
        .collect();
    let support_of = |i: usize| -> Option<usize> {
        let a = placing_atom(scene, &entities[i].name)?;
        let owner = scene.owner_of(&a.args[1])?;
        entities.iter().position(|e| e.name == owner.name)
    };
    let mut order = Vec::new();
    let mut pending = objects.clone();
    while !pending.is_empty() {
        let before = pending.len();
        pending.retain(|&i| {
            let ready = match support_of(i) {
                Some(s) if entities[s].kind == EntityKind::Object && s != i => order.contains(&s),
                _ => true,
            };
            if ready {
                order.push(i);
            }
            !ready
        });
        if pending.len() == before {
            // A cycle of supports: place the rest on the table.
            order.append(&mut pending);
        }
    }

    for &i in &order {
        let e = &entities[i];
        let cat = catalog.category(&e.category);
        let spawn = cat
            .and_then(|c| c.spawn_quat_wxyz)
            .map(quat_wxyz)
            .unwrap_or_else(Quat::identity);
        let atom = placing_atom(scene, &e.name);
        let target = atom.map(|a| a.args[1].as_str());
        let inside = atom.is_some_and(|a| pred_is(a, "In"));
        let region_ref = target.and_then(|t| geometry::resolve_region(scene, t));
        let target_entity = target.and_then(|t| entities.iter().position(|x| x.name == t));
        if atom.is_none() || (region_ref.is_none() && target_entity.is_none()) {
            warnings.push(Diagnostic::new(
                Code::SimInitAtom,
                format!("object `{}` has no usable init atom (On/In a region or entity); placed at the workspace centre", e.name),
            ));
        }
        let mut done = None;
        for _ in 0..PLACEMENT_TRIES {
            // Where, and from which height, to drop.
            let (xy, yaw, start_bottom) = match (&region_ref, target_entity) {
                (Some(RegionRef::Ranges { region, target }), _) => {
                    let frame = if *target == entities[arena].name {
                        ws_frame
                    } else {
                        entities
                            .iter()
                            .position(|x| x.name == *target)
                            .and_then(|t| plans[t].as_ref())
                            .map(|p| p.pose)
                            .unwrap_or(ws_frame)
                    };
                    let (p, yaw) = sample_in_ranges(&mut rng, region, &frame);
                    // On the table: spawn resting on the surface (as LIBERO's simultaneous
                    // drop ends); dropping from above would land on flared neighbours.
                    let bottom = if *target == entities[arena].name {
                        arena_spec.surface_z + DROP_CLEARANCE
                    } else {
                        arena_spec.surface_z + 0.35
                    };
                    (p, yaw, bottom)
                }
                (Some(RegionRef::Site { target, site }), _) => {
                    let t = entities.iter().position(|x| x.name == *target);
                    let tcat = t.and_then(|t| catalog.category(&entities[t].category));
                    let tplan = t.and_then(|t| plans[t].as_ref());
                    match (tcat, tplan) {
                        (Some(tcat), Some(tplan)) => {
                            match geometry::site_test_box(tcat, site, &tplan.pose, &tplan.joints) {
                                Some(b) => {
                                    let jitter = |rng: &mut ChaCha8Rng, h: f64| {
                                        sample(rng, -h.min(0.01), h.min(0.01))
                                    };
                                    let local = V3::new(
                                        jitter(&mut rng, b.half.x * 0.5),
                                        jitter(&mut rng, b.half.y * 0.5),
                                        0.0,
                                    );
                                    let c = b.pose * Point3::from(local);
                                    let yaw = geometry::yaw_of(&b.pose.rotation);
                                    let start = if inside {
                                        b.center().z - b.aabb_half().z + 0.012
                                    } else {
                                        b.top_z() + 0.25
                                    };
                                    // LIBERO keeps an object's fixed spawn orientation in sites.
                                    let _ = yaw;
                                    (c.coords, 0.0, start)
                                }
                                None => (
                                    ws_frame.translation.vector,
                                    0.0,
                                    arena_spec.surface_z + 0.35,
                                ),
                            }
                        }
                        _ => (
                            ws_frame.translation.vector,
                            0.0,
                            arena_spec.surface_z + 0.35,
                        ),
                    }
                }
                (None, Some(t)) => {
                    let tp = placed
                        .iter()
                        .filter(|o| o.entity == t)
                        .map(|o| o.pose)
                        .next()
                        .unwrap_or(ws_frame);
                    let dx = sample(&mut rng, -0.003, 0.003);
                    let dy = sample(&mut rng, -0.003, 0.003);
                    let top = placed
                        .iter()
                        .filter(|o| o.entity == t)
                        .map(|o| aabb_z(&o.shape, &o.pose).1)
                        .fold(arena_spec.surface_z, f64::max);
                    (
                        tp.translation.vector + V3::new(dx, dy, 0.0),
                        0.0,
                        top + 0.05,
                    )
                }
                (None, None) => (
                    ws_frame.translation.vector,
                    0.0,
                    arena_spec.surface_z + 0.35,
                ),
            };
            let rot = geometry::yaw(yaw) * spawn;
            let probe = Iso::from_parts(Translation3::new(xy.x, xy.y, 0.0), rot);
            let (lo, _) = aabb_z(&shapes[i].root, &probe);
            let start = Iso::from_parts(Translation3::new(xy.x, xy.y, start_bottom - lo), rot);
            // Raise an "inside" start until it is free (e.g. a bowl in a drawer).
            let mut start = start;
            let mut free = false;
            for _ in 0..12 {
                if !intersects(&shapes[i].root, &start, &placed, None) {
                    free = true;
                    break;
                }
                start.translation.vector.z += 0.005;
            }
            if !free {
                continue;
            }
            let on_table = matches!(&region_ref, Some(RegionRef::Ranges { target, .. }) if *target == entities[arena].name);
            let pose = if on_table {
                Some(start)
            } else {
                drop_pose(&shapes[i].root, &start, &placed)
            };
            let Some(pose) = pose else { continue };
            if intersects(&shapes[i].root, &pose, &placed, None) {
                continue;
            }
            done = Some(Plan {
                pose,
                joints: vec![],
            });
            break;
        }
        let plan = done.ok_or_else(|| {
            Diagnostic::new(
                Code::SimPlacement,
                format!(
                    "object `{}` could not be placed without interpenetration",
                    e.name
                ),
            )
            .with_note(format!(
                "{PLACEMENT_TRIES} samples were tried (seed {seed}); its init atom: {}",
                atom.map(|a| a.to_string()).unwrap_or_default()
            ))
        })?;
        add_placed(&mut placed, i, &plan, &shapes);
        plans[i] = Some(plan);
    }

    // ---- the rapier world ----------------------------------------------------------------
    let mut pw = PhysicsWorld::new();
    pw.gravity = rapier3d::math::Vector::new(0.0, 0.0, -9.81);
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

    let mut sims = Vec::with_capacity(entities.len());
    for (i, e) in entities.iter().enumerate() {
        let cat = catalog.category(&e.category);
        let plan = plans[i].take().unwrap_or(Plan {
            pose: ws_frame,
            joints: vec![],
        });
        let is_arena = i == arena;
        let fixture = e.kind == EntityKind::Fixture;
        let friction = cat.map(|c| c.sliding_friction()).unwrap_or(1.0) as f32;
        let body = if fixture {
            RigidBodyBuilder::fixed()
                .pose(conv::pose(&plan.pose))
                .build()
        } else {
            RigidBodyBuilder::dynamic()
                .pose(conv::pose(&plan.pose))
                .linear_damping(0.05)
                .angular_damping(0.1)
                .build()
        };
        let bh = pw.bodies.insert(body);
        let sh = &shapes[i];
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
            .unwrap_or(0.05);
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

        let mut parts = Vec::new();
        let mut part_shapes = Vec::new();
        if let Some(cat) = cat.filter(|c| c.kind == CategoryKind::Fixture) {
            for (k, j) in cat.joints.iter().enumerate() {
                let q = plan.joints.get(k).copied().unwrap_or(0.0);
                let pose = plan.pose * geometry::joint_offset(j, q);
                let pb = pw
                    .bodies
                    .insert(RigidBodyBuilder::dynamic().pose(conv::pose(&pose)).build());
                let (s, vol) = sh.parts[k].clone();
                let pmass = cat.explicit_body_mass(&j.body).unwrap_or(0.5);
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
                let damping = j.damping.max(0.05);
                let data: GenericJoint = if j.is_slide() {
                    PrismaticJointBuilder::new(conv::v(&axis))
                        .local_anchor1(anchor)
                        .local_anchor2(anchor)
                        .limits([lo as f32, hi as f32])
                        .motor_model(MotorModel::ForceBased)
                        .motor_velocity(0.0, damping as f32)
                        .motor_max_force(40.0)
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
                        .motor_max_force(5.0)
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
        }
        sims.push(EntitySim {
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
        });
    }

    // ---- the arm ---------------------------------------------------------------------------
    let base_pose = Iso::translation(
        arena_spec.robot_base.x,
        arena_spec.robot_base.y,
        arena_spec.robot_base.z,
    );
    let home_tcp = Iso::from_parts(
        Translation3::new(
            arena_spec.robot_base.x + 0.45,
            arena_spec.robot_base.y,
            arena_spec.surface_z + 0.30,
        ),
        tcp_down(),
    );
    let mut opt = IkOptions::default();
    opt.max_iters = 200;
    let seed_q = seed_posture();
    let home = kinematics::ik(&(base_pose.inverse() * home_tcp), &seed_q, &seed_q, &opt).q;
    let arm = Arm::build(&mut pw, base_pose, home, cfg.arm);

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
            max_iters: 8,
            ..IkOptions::default()
        },
        tcp_ref: None,
    };
    world.physics(cfg.settle_steps, false)?;
    Ok(world)
}
