//! Goal predicates evaluated geometrically on the live world, with LIBERO's semantics
//! (`stdlib/objects.json` "conventions.predicates"):
//!
//! - `On(a, b)`, `b` an object or fixture: `b`'s origin not above `a`'s, `a` touches `b`,
//!   horizontal distance of the origins < 3 cm.
//! - `On(a, r)`, `r` a region: `a`'s origin within the region's x/y half sizes and between
//!   the region's top - 5 mm and top + 10 cm (in the region's frame), and `a` touches the
//!   region's parent. Table regions are LIBERO's thin boxes (half height 7 mm).
//! - `In(a, r)`: `a`'s origin inside the region's box (LIBERO's axis-aligned extents in the
//!   parent's frame; drawer regions move with their joint), floor lowered by 1 cm.
//! - `Open`/`Close`/`Turnon`/`Turnoff`: joint thresholds of the category; on a drawer region
//!   the region's joint, on an entity all its joints.
//! - `Holding(a)`: both fingers touch `a`, and `a` touches nothing but the arm.
//! - `HandEmpty()`: no object is held.
//! - `Rotated(a, left|right)`: `a` turned more than 45 deg about z (left = counter-clockwise
//!   seen from above) since the episode started.

use crate::sim::geometry::{self, Obb, V3};
use crate::sim::World;
use nsvla_compiler::scene::model::Atom;

/// Horizontal distance within which `On(a, b)` holds for two objects (m).
pub const ON_OBJECT_XY: f64 = 0.03;
/// `Rotated` threshold (rad).
pub const ROTATED_MIN: f64 = std::f64::consts::FRAC_PI_4;

/// What the evaluator needs beyond the current state: the initial yaws (for `Rotated`).
#[derive(Clone, Debug, Default)]
pub struct PredContext {
    pub initial_yaw: Vec<f64>,
}

impl PredContext {
    pub fn new(world: &World) -> PredContext {
        PredContext {
            initial_yaw: (0..world.entities.len())
                .map(|i| geometry::yaw_of(&world.pose(i).rotation))
                .collect(),
        }
    }
}

/// Why an atom cannot be evaluated.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unsupported(pub String);

/// A region of the world, resolved from a name.
#[derive(Clone, Debug)]
pub enum WorldRegion {
    /// LIBERO's thin boxes of a table region (one per range), and the entity they belong to.
    Ranges { boxes: Vec<Obb>, parent: usize },
    /// An asset site: its own box (`site`), the box `In` tests (`test`), its parent.
    Site { site: Obb, test: Obb, parent: usize },
}

impl WorldRegion {
    pub fn parent(&self) -> usize {
        match self {
            WorldRegion::Ranges { parent, .. } | WorldRegion::Site { parent, .. } => *parent,
        }
    }
}

/// Resolve a region name of the world's scene at the current state.
pub fn region(world: &World, name: &str) -> Option<WorldRegion> {
    match geometry::resolve_region(&world.scene, name)? {
        geometry::RegionRef::Ranges { region, target } => {
            let parent = world.entity_index(target)?;
            let frame = world.region_frame(target)?;
            Some(WorldRegion::Ranges {
                boxes: geometry::range_boxes(region, &frame),
                parent,
            })
        }
        geometry::RegionRef::Site { target, site } => {
            let parent = world.entity_index(target)?;
            let cat = world.entities[parent].cat?;
            let q = world.joint_values(parent);
            let pose = world.pose(parent);
            let s = geometry::site_box(cat, site, &pose, &q)?;
            let t = geometry::site_test_box(cat, site, &pose, &q)?;
            Some(WorldRegion::Site {
                site: s,
                test: t,
                parent,
            })
        }
    }
}

fn on_box(b: &Obb, p: &V3) -> bool {
    let l = b.local(p);
    l.x.abs() <= b.half.x
        && l.y.abs() <= b.half.y
        && l.z >= b.half.z - 0.005
        && l.z <= b.half.z + 0.10
}

fn entity(world: &World, name: &str) -> Result<usize, Unsupported> {
    world
        .entity_index(name)
        .ok_or_else(|| Unsupported(format!("`{name}` is not an entity of the scene")))
}

/// Joint indices an `Open`/`Close`/... atom on `name` tests, with the owning entity.
fn joints_of(world: &World, name: &str) -> Result<(usize, Vec<usize>), Unsupported> {
    if let Some(i) = world.entity_index(name) {
        let n = world.entities[i].parts.len();
        if n == 0 {
            return Err(Unsupported(format!("`{name}` has no joints")));
        }
        return Ok((i, (0..n).collect()));
    }
    let r = world
        .scene
        .region(name)
        .ok_or_else(|| Unsupported(format!("`{name}` is neither an entity nor a region")))?;
    let i = entity(world, &r.target)?;
    let cat = world.entities[i]
        .cat
        .ok_or_else(|| Unsupported(format!("`{}` has an unknown category", r.target)))?;
    let j = cat
        .sites
        .get(&r.local)
        .and_then(|s| s.joint.as_deref())
        .and_then(|j| cat.joint_index(j))
        .ok_or_else(|| Unsupported(format!("region `{name}` is not attached to a joint")))?;
    Ok((i, vec![j]))
}

fn threshold_atom(world: &World, name: &str, which: &str) -> Result<bool, Unsupported> {
    let (i, js) = joints_of(world, name)?;
    let cat = world.entities[i]
        .cat
        .ok_or_else(|| Unsupported(format!("`{name}` has an unknown category")))?;
    let t = cat.threshold(which).ok_or_else(|| {
        Unsupported(format!(
            "category `{}` has no `{which}` threshold",
            cat.name
        ))
    })?;
    let q = world.joint_values(i);
    Ok(js.iter().all(|&j| t.holds(q[j])))
}

/// True if object `i` is held: both fingers touch it and it touches nothing else.
pub fn holding(world: &World, i: usize) -> bool {
    let f = world.finger_contacts(i);
    f[0] && f[1] && world.contacts_of(i).is_empty()
}

/// Evaluate a ground atom.
pub fn eval(world: &World, atom: &Atom, ctx: &PredContext) -> Result<bool, Unsupported> {
    let pred = atom.pred.to_ascii_lowercase();
    let arity = |n: usize| {
        if atom.args.len() == n {
            Ok(())
        } else {
            Err(Unsupported(format!(
                "`{atom}`: {} takes {n} argument(s)",
                atom.pred
            )))
        }
    };
    match pred.as_str() {
        "on" => {
            arity(2)?;
            let a = entity(world, &atom.args[0])?;
            let pa = world.pose(a).translation.vector;
            if let Some(b) = world.entity_index(&atom.args[1]) {
                let pb = world.pose(b).translation.vector;
                let dxy = ((pa.x - pb.x).powi(2) + (pa.y - pb.y).powi(2)).sqrt();
                return Ok(pb.z <= pa.z && dxy < ON_OBJECT_XY && world.in_contact(a, b));
            }
            let r = region(world, &atom.args[1]).ok_or_else(|| {
                Unsupported(format!("`{}` is not an entity or region", atom.args[1]))
            })?;
            let inside = match &r {
                WorldRegion::Ranges { boxes, .. } => boxes.iter().any(|b| on_box(b, &pa)),
                WorldRegion::Site { site, .. } => on_box(site, &pa),
            };
            Ok(inside && world.in_contact(a, r.parent()))
        }
        "in" => {
            arity(2)?;
            let a = entity(world, &atom.args[0])?;
            let pa = world.pose(a).translation.vector;
            if let Some(b) = world.entity_index(&atom.args[1]) {
                // An object as a container: its collision bounding box in its own frame.
                let (lo, hi) = world.aabb(b);
                return Ok(pa.x >= lo.x
                    && pa.x <= hi.x
                    && pa.y >= lo.y
                    && pa.y <= hi.y
                    && pa.z >= lo.z - 0.01
                    && pa.z <= hi.z);
            }
            let r = region(world, &atom.args[1]).ok_or_else(|| {
                Unsupported(format!("`{}` is not an entity or region", atom.args[1]))
            })?;
            Ok(match &r {
                WorldRegion::Ranges { boxes, .. } => boxes.iter().any(|b| b.contains(&pa, 0.01)),
                WorldRegion::Site { test, .. } => test.contains(&pa, 0.01),
            })
        }
        "open" | "close" | "turnon" | "turnoff" => {
            arity(1)?;
            threshold_atom(world, &atom.args[0], &pred)
        }
        "holding" => {
            arity(1)?;
            Ok(holding(world, entity(world, &atom.args[0])?))
        }
        "handempty" => {
            arity(0)?;
            Ok(!(0..world.entities.len()).any(|i| !world.entities[i].fixture && holding(world, i)))
        }
        "rotated" => {
            arity(2)?;
            let a = entity(world, &atom.args[0])?;
            let y0 = ctx.initial_yaw.get(a).copied().unwrap_or(0.0);
            let d = geometry::wrap(geometry::yaw_of(&world.pose(a).rotation) - y0);
            match atom.args[1].as_str() {
                "left" => Ok(d > ROTATED_MIN),
                "right" => Ok(d < -ROTATED_MIN),
                other => Err(Unsupported(format!(
                    "`{other}` is not a direction (left or right)"
                ))),
            }
        }
        _ => Err(Unsupported(format!(
            "the simulator does not evaluate `{}`",
            atom.pred
        ))),
    }
}

/// Evaluate an atom written as in the plan IR (`On(a, b)`, `!On(a, b)` negated).
pub fn eval_str(world: &World, text: &str, ctx: &PredContext) -> Result<bool, Unsupported> {
    let (neg, body) = match text.trim().strip_prefix('!') {
        Some(rest) => (true, rest),
        None => (false, text.trim()),
    };
    let atom: Atom = body.parse().map_err(Unsupported)?;
    eval(world, &atom, ctx).map(|v| v != neg)
}
