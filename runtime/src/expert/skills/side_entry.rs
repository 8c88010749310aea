//! Side-entry regions: a region under a ceiling of its container's fixed body (a
//! microwave's cavity), with one side open. Found from geometry only: the ceiling over the
//! region's footprint (most of its sample points covered), the open side by rays outward
//! from its faces (the least blocked face, ties toward the arm's base).
//!
//! What the expert does with one: the pick before such a place grasps the object's handle
//! with the hand horizontal ([`super::pick::Pick::prefer_handle`]; of the hand's two rolls
//! the one that keeps the wrist over the table; the last retry falls back to the ordinary
//! grasps); the door is first swung open most of the way; the place
//! ([`super::place`]'s side plan) turns the hand to face the opening, puts the object as
//! deep as the back wall allows with the hand's front out of the opening, centred in the
//! clear stretch between the side walls, slides it in along the floor, backs out, and goes
//! up with the hand turned down again. Regions on a moving part (drawers) are never side
//! entries: they are entered from above once pulled out.

use super::target::resolve_target;
use crate::expert::model::{self, Model};
use crate::expert::tuning::place::*;
use crate::sim::geometry::{Obb, V3};
use nalgebra::Vector3;
use nsvla_compiler::scene::model::Scene;

/// A region entered from the side: it lies under a ceiling of its container's body (a
/// microwave's cavity), so a hand coming down from above cannot reach into it; one of its
/// four sides is open.
#[derive(Clone, Copy, Debug)]
pub struct SideEntry {
    /// Horizontal direction into the cavity through the open side (unit).
    pub d: V3,
    /// Along `d`: the front edge of the ceiling (the opening) and the back wall's face.
    pub open_s: f64,
    pub back_s: f64,
    /// Height of the ceiling's underside.
    pub ceiling: f64,
}

/// The boxes of entity `e`'s fixed body (not of its drawers, door or knob).
pub fn body_boxes(m: &Model, e: usize) -> Vec<&model::WBox> {
    m.boxes
        .iter()
        .filter(|w| w.entity == e && w.part == 0)
        .collect()
}

/// Whether the place target `name` is a side-entry region, and its geometry. Regions on a
/// moving part (drawers) are not: they are entered from above once pulled out.
pub fn side_entry(scene: &Scene, m: &Model, name: &str) -> Option<SideEntry> {
    let tgt = resolve_target(scene, m, name, true)?;
    let b = tgt.region?;
    if tgt.moving || tgt.on_object || m.entities[tgt.parent].arena {
        return None;
    }
    let body = body_boxes(m, tgt.parent);
    let c = b.center();
    let ah = b.aabb_half();
    let (z0, z1) = (c.z - ah.z, c.z + ah.z);
    let (ceiling, ceil_boxes) = ceiling_over(&body, &b, z0)?;
    let inside_body = |p: &V3| body.iter().any(|w| w.obb.contains(p, 0.0));
    let z_hi = ceiling.min(z1) - SIDE_RAY_BELOW_CEILING;
    let d = -open_side(m, &body, &b, z0, z_hi)?;
    let open_s = ceil_boxes
        .iter()
        .flat_map(|w| w.obb.corners())
        .map(|p| p.dot(&d))
        .fold(f64::INFINITY, f64::min);
    // The back wall: from the centre along d at mid-height, the first body box.
    let mid = Vector3::new(c.x, c.y, (z0 + z_hi) / 2.0);
    let reach = b.half.x.max(b.half.y) * 2.0 + SIDE_BACK_REACH;
    let back_s = (0..=(reach / SIDE_RAY_STEP) as usize)
        .map(|s| mid + d * (SIDE_RAY_STEP * s as f64))
        .find(|p| inside_body(p))
        .map(|p| p.dot(&d))
        .unwrap_or(mid.dot(&d) + reach);
    Some(SideEntry {
        d,
        open_s,
        back_s,
        ceiling,
    })
}

/// Horizontal unit vector along `v`.
fn flat(v: V3) -> V3 {
    Vector3::new(v.x, v.y, 0.0).normalize()
}

/// The ceiling over region box `b` (floor at `z0`): the body boxes over its footprint low
/// enough that a hand over the object cannot pass under them (walls standing in the
/// footprint do not count either way), the lowest underside's height and the boxes; `None`
/// unless most of the footprint's sample points are covered.
fn ceiling_over<'a>(
    body: &[&'a model::WBox],
    b: &Obb,
    z0: f64,
) -> Option<(f64, Vec<&'a model::WBox>)> {
    let c = b.center();
    let u = flat(b.pose.rotation * Vector3::x());
    let v = flat(b.pose.rotation * Vector3::y());
    let (mut over, mut free) = (0, 0);
    let mut ceiling = f64::INFINITY;
    let mut ceil_boxes: Vec<&model::WBox> = Vec::new();
    for a in -3..=3 {
        for k in -3..=3 {
            let p = c
                + u * (b.half.x * SIDE_SAMPLE_SPREAD * a as f64 / 3.0)
                + v * (b.half.y * SIDE_SAMPLE_SPREAD * k as f64 / 3.0);
            let hits: Vec<&&model::WBox> = body
                .iter()
                .filter(|w| w.hi.z > z0 + SIDE_FLOOR_BAND && w.top_at(p.x, p.y).is_some())
                .collect();
            if hits.iter().any(|w| w.lo.z <= z0 + SIDE_FLOOR_BAND) {
                continue;
            }
            match hits
                .iter()
                .filter(|w| w.lo.z < z0 + SIDE_CEILING_MAX)
                .min_by(|x, y| x.lo.z.total_cmp(&y.lo.z))
            {
                Some(w) => {
                    over += 1;
                    ceiling = ceiling.min(w.lo.z);
                    if !ceil_boxes.iter().any(|x| std::ptr::eq(*x, **w)) {
                        ceil_boxes.push(w);
                    }
                }
                None => free += 1,
            }
        }
    }
    if over == 0 || over < free {
        return None;
    }
    Some((ceiling, ceil_boxes))
}

/// The open side of region box `b` (floor at `z0`, probed up to `z_hi`): of its four faces,
/// the one from which rays outward meet the body least often (ties: the one facing the
/// arm's base), as its outward normal; `None` if even that one is mostly blocked.
fn open_side(m: &Model, body: &[&model::WBox], b: &Obb, z0: f64, z_hi: f64) -> Option<V3> {
    let c = b.center();
    let u = flat(b.pose.rotation * Vector3::x());
    let v = flat(b.pose.rotation * Vector3::y());
    let inside_body = |p: &V3| body.iter().any(|w| w.obb.contains(p, 0.0));
    let base = m.base.translation.vector;
    let mut best: Option<(u32, f64, V3)> = None;
    for (o, half, lat, lat_half) in [
        (u, b.half.x, v, b.half.y),
        (-u, b.half.x, v, b.half.y),
        (v, b.half.y, u, b.half.x),
        (-v, b.half.y, u, b.half.x),
    ] {
        let mut blocked = 0;
        for l in SIDE_RAY_ACROSS {
            for zf in SIDE_RAY_HEIGHTS {
                let z = z0 + SIDE_FLOOR_BAND + (z_hi - z0 - SIDE_FLOOR_BAND) * zf;
                let start = Vector3::new(c.x, c.y, z) + lat * (lat_half * l) + o * half;
                if (0..=SIDE_RAY_STEPS)
                    .any(|s| inside_body(&(start + o * (SIDE_RAY_STEP * s as f64))))
                {
                    blocked += 1;
                }
            }
        }
        let toward = o.dot(&flat(base - c));
        let better = match best {
            None => true,
            Some((bb, bt, _)) => blocked < bb || (blocked == bb && toward > bt),
        };
        if better {
            best = Some((blocked, toward, o));
        }
    }
    let (blocked, _, o) = best?;
    (blocked <= SIDE_MAX_BLOCKED).then_some(o)
}
