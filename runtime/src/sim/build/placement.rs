//! The initial state: fixtures placed by rejection sampling of their init regions (with
//! their joints sampled from the category's ranges and the init atoms), then objects,
//! supports before what they carry, sampled in their init regions or sites and dropped
//! onto what is below by shape casting, without interpenetration. All sampling draws from
//! the one seeded ChaCha stream, in scene order.

use super::super::conv;
use super::shapes::Shapes;
use super::ArenaSpec;
use crate::sim::catalog::{Catalog, Category};
use crate::sim::geometry::{self, quat_wxyz, Iso, Quat, RegionRef, V3};
use nalgebra::{Point3, Translation3};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::scene::model::{Atom, Entity, EntityKind, Region, Scene};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rapier3d::parry::query::{self as pq, ShapeCastOptions};
use rapier3d::prelude::*;

/// Clearance between a placed object and its support before settling (m).
const DROP_CLEARANCE: f64 = 0.002;
/// Samples tried per entity before its placement fails.
const PLACEMENT_TRIES: usize = 200;
/// Objects not resting on the table start their drop with their bottom this high above
/// the table's surface (m) ...
const DROP_HEIGHT: f64 = 0.35;
/// ... objects on another object this high above its top (m) ...
const STACK_DROP: f64 = 0.05;
/// ... objects on a site this high above its top (m) ...
const SITE_DROP: f64 = 0.25;
/// ... and objects in a site this high above its floor (m).
const SITE_INSIDE_LIFT: f64 = 0.012;
/// An "inside" start is raised in steps of this much (m) ...
const RAISE_STEP: f64 = 0.005;
/// ... at most this many times, until it is free.
const RAISE_STEPS: usize = 12;

/// Where and how an entity starts: its pose and its joint values.
pub struct Spawn {
    pub pose: Iso,
    pub joints: Vec<f64>,
}

/// A shape placed during sampling (before the rapier world exists).
struct Placed {
    entity: usize,
    pose: Iso,
    shape: SharedShape,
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
fn sample_in_ranges(rng: &mut ChaCha8Rng, region: &Region, frame: &Iso) -> (V3, f64) {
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

/// The sampling of the initial state: what is placed so far and where each entity spawns.
pub struct Placement<'a> {
    scene: &'a Scene,
    entities: &'a [Entity],
    arena: usize,
    arena_spec: &'a ArenaSpec,
    shapes: &'a [Shapes],
    seed: u64,
    rng: ChaCha8Rng,
    /// Objects from this entity index on are placed after all the others (robustness
    /// distractors appended to a scene: the others draw what they draw without them).
    late_from: usize,
    /// The workspace frame (LIBERO's table region ranges are in it).
    ws_frame: Iso,
    placed: Vec<Placed>,
    /// Each entity's spawn, once placed (the arena at the origin).
    pub spawns: Vec<Option<Spawn>>,
}

impl<'a> Placement<'a> {
    /// Nothing placed but the arena, at the origin.
    pub fn new(
        scene: &'a Scene,
        entities: &'a [Entity],
        arena: usize,
        arena_spec: &'a ArenaSpec,
        shapes: &'a [Shapes],
        seed: u64,
        rng: ChaCha8Rng,
        late_from: usize,
    ) -> Placement<'a> {
        let mut spawns: Vec<Option<Spawn>> = (0..entities.len()).map(|_| None).collect();
        spawns[arena] = Some(Spawn {
            pose: Iso::identity(),
            joints: vec![],
        });
        Placement {
            scene,
            entities,
            arena,
            arena_spec,
            shapes,
            seed,
            rng,
            late_from,
            ws_frame: arena_spec.workspace_frame(),
            placed: vec![Placed {
                entity: arena,
                pose: Iso::identity(),
                shape: shapes[arena].root.clone(),
            }],
            spawns,
        }
    }

    /// Entity `i` spawns as `spawn`: its root and its parts (at their joint values) are
    /// placed.
    fn add(&mut self, i: usize, spawn: Spawn) {
        self.placed.push(Placed {
            entity: i,
            pose: spawn.pose,
            shape: self.shapes[i].root.clone(),
        });
        if let Some(cat) = Catalog::get().category(&self.entities[i].category) {
            for (k, j) in cat.joints.iter().enumerate() {
                if let Some((s, _)) = self.shapes[i].parts.get(k) {
                    let q = spawn.joints.get(k).copied().unwrap_or(0.0);
                    self.placed.push(Placed {
                        entity: i,
                        pose: spawn.pose * geometry::joint_offset(j, q),
                        shape: s.clone(),
                    });
                }
            }
        }
        self.spawns[i] = Some(spawn);
    }

    /// The frame of the region ranges of `target`: the workspace for the arena, else the
    /// target's spawn pose (the workspace if it has none yet).
    fn ranges_frame(&self, target: &str) -> Iso {
        if target == self.entities[self.arena].name {
            self.ws_frame
        } else {
            self.entities
                .iter()
                .position(|x| x.name == target)
                .and_then(|t| self.spawns[t].as_ref())
                .map(|p| p.pose)
                .unwrap_or(self.ws_frame)
        }
    }

    /// Fixtures first, in scene order: sampled in their init region (the workspace centre
    /// without one), standing on the table (or at the catalog's placement height), not
    /// overlapping each other (they may overlap the arena: LIBERO sinks some into the
    /// table).
    pub fn place_fixtures(&mut self, warnings: &mut Vec<Diagnostic>) -> Result<(), Diagnostic> {
        let (scene, entities) = (self.scene, self.entities);
        for (i, e) in entities.iter().enumerate() {
            if i == self.arena || e.kind != EntityKind::Fixture {
                continue;
            }
            let cat = Catalog::get().category(&e.category);
            let joints = cat
                .map(|c| initial_joints(scene, &e.name, c, &mut self.rng))
                .unwrap_or_default();
            let bottom = cat.and_then(|c| c.placement_sites).map(|p| p.bottom_site_z);
            let region = placing_atom(scene, &e.name)
                .and_then(|a| scene.region(&a.args[1]))
                .filter(|r| !r.ranges.is_empty());
            let mut done = None;
            for _ in 0..PLACEMENT_TRIES {
                let (p, yaw) = match region {
                    Some(r) => {
                        let frame = self.ranges_frame(&r.target);
                        sample_in_ranges(&mut self.rng, r, &frame)
                    }
                    None => (self.ws_frame.translation.vector, 0.0),
                };
                let z = match bottom {
                    Some(b) => self.arena_spec.workspace[2] + self.arena_spec.fixture_z_offset - b,
                    None => {
                        let (lo, _) = aabb_z(&self.shapes[i].root, &Iso::identity());
                        self.arena_spec.surface_z - lo
                    }
                };
                let pose = Iso::from_parts(Translation3::new(p.x, p.y, z), geometry::yaw(yaw));
                let spawn = Spawn {
                    pose,
                    joints: joints.clone(),
                };
                // Fixtures may overlap the arena (LIBERO sinks some into the table); not
                // each other.
                let others: Vec<Placed> = self
                    .placed
                    .iter()
                    .filter(|o| o.entity != self.arena)
                    .map(|o| Placed {
                        entity: o.entity,
                        pose: o.pose,
                        shape: o.shape.clone(),
                    })
                    .collect();
                if !intersects(&self.shapes[i].root, &pose, &others, None) {
                    done = Some(spawn);
                    break;
                }
                if region.is_none() {
                    break;
                }
            }
            let spawn = done.ok_or_else(|| {
                Diagnostic::new(
                    Code::SimPlacement,
                    format!(
                        "fixture `{}` could not be placed without overlapping another fixture",
                        e.name
                    ),
                )
                .with_note(format!(
                    "{PLACEMENT_TRIES} samples of its init region were tried (seed {})",
                    self.seed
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
            self.add(i, spawn);
        }
        Ok(())
    }

    /// The objects in the order they are placed: each after the object it is on or in
    /// (a cycle of supports: the rest in scene order); the late objects after all others.
    fn object_order(&self) -> Vec<usize> {
        let (scene, entities) = (self.scene, self.entities);
        let objects: Vec<usize> = (0..entities.len())
            .filter(|&i| entities[i].kind == EntityKind::Object && i != self.arena)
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
                    Some(s) if entities[s].kind == EntityKind::Object && s != i => {
                        order.contains(&s)
                    }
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
        // Stable: the order of the scene's own objects is the order without late ones.
        order.sort_by_key(|&i| i >= self.late_from);
        order
    }

    /// Objects, supports before what they carry: sampled in their init region, site or on
    /// their supporting object, then dropped onto what is below (on the table: spawned
    /// resting on the surface).
    pub fn place_objects(&mut self, warnings: &mut Vec<Diagnostic>) -> Result<(), Diagnostic> {
        let (scene, entities) = (self.scene, self.entities);
        for i in self.object_order() {
            let e = &entities[i];
            let atom = placing_atom(scene, &e.name);
            let target = atom.map(|a| a.args[1].as_str());
            let region_ref = target.and_then(|t| geometry::resolve_region(scene, t));
            let target_entity = target.and_then(|t| entities.iter().position(|x| x.name == t));
            if atom.is_none() || (region_ref.is_none() && target_entity.is_none()) {
                warnings.push(Diagnostic::new(
                    Code::SimInitAtom,
                    format!("object `{}` has no usable init atom (On/In a region or entity); placed at the workspace centre", e.name),
                ));
            }
            let spawn = self
                .place_object(i, atom, &region_ref, target_entity)
                .ok_or_else(|| {
                    Diagnostic::new(
                        Code::SimPlacement,
                        format!(
                            "object `{}` could not be placed without interpenetration",
                            e.name
                        ),
                    )
                    .with_note(format!(
                        "{PLACEMENT_TRIES} samples were tried (seed {}); its init atom: {}",
                        self.seed,
                        atom.map(|a| a.to_string()).unwrap_or_default()
                    ))
                })?;
            self.add(i, spawn);
        }
        Ok(())
    }

    /// Object `i`'s spawn: the first of the samples that is free once dropped; `None` if
    /// none is.
    fn place_object(
        &mut self,
        i: usize,
        atom: Option<&Atom>,
        region_ref: &Option<RegionRef>,
        target_entity: Option<usize>,
    ) -> Option<Spawn> {
        let spawn_rot = Catalog::get()
            .category(&self.entities[i].category)
            .and_then(|c| c.spawn_quat_wxyz)
            .map(quat_wxyz)
            .unwrap_or_else(Quat::identity);
        let inside = atom.is_some_and(|a| pred_is(a, "In"));
        let on_table = matches!(region_ref, Some(RegionRef::Ranges { target, .. }) if *target == self.entities[self.arena].name);
        let shapes = self.shapes;
        let root = &shapes[i].root;
        for _ in 0..PLACEMENT_TRIES {
            // Where, and from which height, to drop.
            let (xy, yaw, start_bottom) = self.drop_start(region_ref, target_entity, inside);
            let rot = geometry::yaw(yaw) * spawn_rot;
            let probe = Iso::from_parts(Translation3::new(xy.x, xy.y, 0.0), rot);
            let (lo, _) = aabb_z(root, &probe);
            let start = Iso::from_parts(Translation3::new(xy.x, xy.y, start_bottom - lo), rot);
            // Raise an "inside" start until it is free (e.g. a bowl in a drawer).
            let mut start = start;
            let mut free = false;
            for _ in 0..RAISE_STEPS {
                if !intersects(root, &start, &self.placed, None) {
                    free = true;
                    break;
                }
                start.translation.vector.z += RAISE_STEP;
            }
            if !free {
                continue;
            }
            let pose = if on_table {
                Some(start)
            } else {
                drop_pose(root, &start, &self.placed)
            };
            let Some(pose) = pose else { continue };
            if intersects(root, &pose, &self.placed, None) {
                continue;
            }
            return Some(Spawn {
                pose,
                joints: vec![],
            });
        }
        None
    }

    /// One sample of where (xy), turned how (yaw) and from which height (of its bottom)
    /// an object is dropped: in its region's ranges, in or on a site, on its supporting
    /// object, or at the workspace centre.
    fn drop_start(
        &mut self,
        region_ref: &Option<RegionRef>,
        target_entity: Option<usize>,
        inside: bool,
    ) -> (V3, f64, f64) {
        let centre = (
            self.ws_frame.translation.vector,
            0.0,
            self.arena_spec.surface_z + DROP_HEIGHT,
        );
        match (region_ref, target_entity) {
            (Some(RegionRef::Ranges { region, target }), _) => {
                let frame = self.ranges_frame(target);
                let (p, yaw) = sample_in_ranges(&mut self.rng, region, &frame);
                // On the table: spawn resting on the surface (as LIBERO's simultaneous
                // drop ends); dropping from above would land on flared neighbours.
                let bottom = if *target == self.entities[self.arena].name {
                    self.arena_spec.surface_z + DROP_CLEARANCE
                } else {
                    self.arena_spec.surface_z + DROP_HEIGHT
                };
                (p, yaw, bottom)
            }
            (Some(RegionRef::Site { target, site }), _) => {
                let t = self.entities.iter().position(|x| x.name == *target);
                let tcat = t.and_then(|t| Catalog::get().category(&self.entities[t].category));
                let tspawn = t.and_then(|t| self.spawns[t].as_ref());
                let b = match (tcat, tspawn) {
                    (Some(tcat), Some(tspawn)) => {
                        geometry::site_test_box(tcat, site, &tspawn.pose, &tspawn.joints)
                    }
                    _ => None,
                };
                let Some(b) = b else { return centre };
                let jitter = |rng: &mut ChaCha8Rng, h: f64| sample(rng, -h.min(0.01), h.min(0.01));
                let local = V3::new(
                    jitter(&mut self.rng, b.half.x * 0.5),
                    jitter(&mut self.rng, b.half.y * 0.5),
                    0.0,
                );
                let c = b.pose * Point3::from(local);
                let start = if inside {
                    b.center().z - b.aabb_half().z + SITE_INSIDE_LIFT
                } else {
                    b.top_z() + SITE_DROP
                };
                // LIBERO keeps an object's fixed spawn orientation in sites.
                (c.coords, 0.0, start)
            }
            (None, Some(t)) => {
                let tp = self
                    .placed
                    .iter()
                    .filter(|o| o.entity == t)
                    .map(|o| o.pose)
                    .next()
                    .unwrap_or(self.ws_frame);
                let dx = sample(&mut self.rng, -0.003, 0.003);
                let dy = sample(&mut self.rng, -0.003, 0.003);
                let top = self
                    .placed
                    .iter()
                    .filter(|o| o.entity == t)
                    .map(|o| aabb_z(&o.shape, &o.pose).1)
                    .fold(self.arena_spec.surface_z, f64::max);
                (
                    tp.translation.vector + V3::new(dx, dy, 0.0),
                    0.0,
                    top + STACK_DROP,
                )
            }
            (None, None) => centre,
        }
    }
}
