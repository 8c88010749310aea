//! An object's extents from its collision boxes: turned about a point, along a horizontal
//! direction, its footprint and the radius it stands on; whether a footprint fits a box.

use crate::expert::model::Model;
use crate::expert::tuning::place::{BOTTOM_BAND, FIT_SLACK, MIN_FOOT_RADIUS};
use crate::sim::geometry::{self, Quat, V3};
use nalgebra::Vector3;

/// World box of entity `i` after turning it by `q` about the point `about`.
pub fn turned_extent(m: &Model, i: usize, about: &V3, q: &Quat) -> (V3, V3) {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for b in m.boxes_of(i) {
        for c in b.obb.corners() {
            let c = about + q * (c - about);
            lo = lo.inf(&c);
            hi = hi.sup(&c);
        }
    }
    if !lo.x.is_finite() {
        let p = m.poses[i].translation.vector;
        return (p, p);
    }
    (lo, hi)
}

/// Radius of the part of entity `i` within [`BOTTOM_BAND`] of its bottom (what it will
/// stand on), at least [`MIN_FOOT_RADIUS`].
pub fn bottom_radius(m: &Model, i: usize) -> f64 {
    let (lo, _) = m.aabb(i);
    let o = m.poses[i].translation.vector;
    let mut r: f64 = 0.0;
    for b in m.boxes_of(i).filter(|b| b.lo.z <= lo.z + BOTTOM_BAND) {
        for c in b.obb.corners() {
            if c.z <= lo.z + BOTTOM_BAND {
                r = r.max((c - o).xy().norm());
            }
        }
    }
    r.max(MIN_FOOT_RADIUS)
}

/// Extents of entity `i`'s boxes relative to its origin along the horizontal unit `u`
/// (`.x`), the horizontal normal to it (`.y`, `u` turned a quarter turn left) and the
/// vertical (`.z`): the lowest and the highest corner on each.
pub fn extents_along(m: &Model, i: usize, u: &V3) -> (V3, V3) {
    let n = Vector3::new(-u.y, u.x, 0.0);
    let o = m.poses[i].translation.vector;
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for bx in m.boxes_of(i) {
        for corner in bx.obb.corners() {
            let corner = corner - o;
            let p = V3::new(corner.dot(u), corner.dot(&n), corner.z);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
    }
    (lo, hi)
}

/// Footprint extents of entity `i` along its own yaw axes.
pub fn footprint(m: &Model, i: usize, yaw: f64) -> (f64, f64) {
    let (lo, hi) = extents_along(m, i, &Vector3::new(yaw.cos(), yaw.sin(), 0.0));
    (hi.x - lo.x, hi.y - lo.y)
}

pub fn fits_rotated(ex: f64, ey: f64, oyaw: f64, byaw: f64, bx: f64, by: f64) -> bool {
    let d = geometry::wrap(oyaw - byaw);
    let (c, s) = (d.cos().abs(), d.sin().abs());
    let wx = c * ex + s * ey;
    let wy = s * ex + c * ey;
    wx / 2.0 <= bx + FIT_SLACK && wy / 2.0 <= by + FIT_SLACK
}
