//! Collision shapes of the scene's entities, before the rapier world exists: the arena's
//! box (and the room's floor under a table), the compounds of a category's collision geoms
//! (one for the root body, one per moving part), or a generic box for a category the
//! catalog does not know (with a `W` diagnostic).

use super::super::conv;
use crate::sim::catalog::{Category, Geom, GeomShape};
use crate::sim::geometry::{quat_wxyz, Iso, V3};
use nalgebra::Translation3;
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::scene::model::{Entity, EntityKind};
use rapier3d::prelude::*;

/// Thin collision boxes are thickened to at least this half extent (m) so that fingers
/// cannot tunnel through them.
const MIN_HALF: f64 = 0.0015;
/// Half extent of the generic box that stands in for a fixture of an unknown category (m).
pub const GENERIC_FIXTURE_HALF: f64 = 0.1;
/// Half extent of the generic box that stands in for an object of an unknown category (m).
pub const GENERIC_OBJECT_HALF: f64 = 0.03;

/// The shapes of one entity: the root body's compound and its volume, one compound and
/// volume per moving part, and the half extents of a generic box.
pub struct Shapes {
    pub root: SharedShape,
    pub root_volume: f64,
    pub parts: Vec<(SharedShape, f64)>,
    pub generic_half: Option<V3>,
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

/// The arena's shape: its catalog box (a 6 m square slab for the floor), with the room's
/// floor under a table so that dropped things come to rest.
pub fn arena_shapes(arena_cat: &Category) -> Shapes {
    let floor = arena_cat.name == "floor";
    let (lo, hi) = if floor {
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
    if !floor {
        // The room's floor under the table, so that dropped things come to rest.
        parts.push((
            conv::pose(&Iso::translation(0.0, 0.0, -0.05)),
            SharedShape::cuboid(3.0, 3.0, 0.05),
        ));
    }
    Shapes {
        root: SharedShape::compound(parts),
        root_volume: 1.0,
        parts: vec![],
        generic_half: None,
    }
}

/// The shapes of entity `e` (not the arena) of catalog category `cat`: its geoms' compounds,
/// or a generic box, with a warning, for a category the catalog does not know.
pub fn entity_shapes(e: &Entity, cat: Option<&Category>, warnings: &mut Vec<Diagnostic>) -> Shapes {
    match cat {
        Some(cat) if !cat.collision_geoms.is_empty() => {
            let part_bodies: Vec<&str> = cat.joints.iter().map(|j| j.body.as_str()).collect();
            let (root, root_volume) = compound(cat, |g| !part_bodies.contains(&g.body.as_str()))
                .unwrap_or_else(|| (SharedShape::cuboid(0.01, 0.01, 0.01), 8e-6));
            let parts = cat
                .joints
                .iter()
                .map(|j| {
                    compound(cat, |g| g.body == j.body)
                        .unwrap_or_else(|| (SharedShape::cuboid(0.01, 0.01, 0.01), 8e-6))
                })
                .collect();
            Shapes {
                root,
                root_volume,
                parts,
                generic_half: None,
            }
        }
        _ => {
            let half = if e.kind == EntityKind::Fixture {
                V3::repeat(GENERIC_FIXTURE_HALF)
            } else {
                V3::repeat(GENERIC_OBJECT_HALF)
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
            Shapes {
                root: s,
                root_volume: 8.0 * half.x * half.y * half.z,
                parts: vec![],
                generic_half: Some(half),
            }
        }
    }
}
