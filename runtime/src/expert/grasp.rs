//! Grasp planning from collision geometry: where to put the TCP, how to turn the fingers,
//! how far to open them. Three kinds, tried in order:
//!
//! - `Across`: the object's cross-section at the grasp height fits between the fingers
//!   (boxes, cans, bottles, books): pinch across its narrower horizontal axis;
//! - `Knob`: a narrow feature on top (a lid knob): pinch it;
//! - `Rim`: a hollow object (bowls, mugs, ramekins, plates): pinch the wall at the rim, the
//!   fingers closing radially, on the side with the most room and away from handles (the
//!   hand's room there checked with exact footprints: a sampled test let hands through
//!   onto a wine bottle).
//!
//! One more kind is planned only on request ([`plan_handle`]): `Handle`, the hand held
//! horizontally and pinching the outer bar of a mug's handle from outside, so that the
//! object can be slid into a cavity (a microwave) with the hand staying outside it.

use super::model::{Model, WBox};
use crate::sim::arm::FINGER_TRAVEL;
use crate::sim::geometry::{self, V3};
use nalgebra::Vector3;

use super::tuning::grasp::*;
pub use super::tuning::grasp::{MAX_WIDTH, TIP_CLEARANCE};

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspKind {
    Across,
    Knob,
    Rim,
    Handle,
}

#[derive(Clone, Copy, Debug)]
pub struct Grasp {
    pub kind: GraspKind,
    /// TCP position at the grasp.
    pub pos: V3,
    /// Closing-axis angle (rad from world x).
    pub phi: f64,
    /// Opening of each finger before closing (m).
    pub open: f64,
    /// Width expected between the fingers once closed (m).
    pub width: f64,
    /// Horizontal approach direction (unit) of a grasp with the hand held horizontally;
    /// `None` for the top-down grasps.
    pub approach: Option<V3>,
}

impl Grasp {
    /// The TCP orientation at the grasp.
    pub fn rotation(&self) -> crate::sim::geometry::Quat {
        match self.approach {
            Some(a) => super::model::horizontal_with_closing([a.x, a.y], self.phi),
            None => super::model::down_with_closing(self.phi),
        }
    }
}

/// Extents of boxes along the unit directions `u` (closing) and `n`, relative to `origin`.
fn extents(boxes: &[&WBox], origin: &V3, u: &V3, n: &V3) -> (f64, f64, f64, f64) {
    let (mut ulo, mut uhi, mut nlo, mut nhi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for b in boxes {
        let c = b.obb.center() - origin;
        let hu = b.obb.half_along(u);
        let hn = b.obb.half_along(n);
        ulo = ulo.min(c.dot(u) - hu);
        uhi = uhi.max(c.dot(u) + hu);
        nlo = nlo.min(c.dot(n) - hn);
        nhi = nhi.max(c.dot(n) + hn);
    }
    (ulo, uhi, nlo, nhi)
}

fn dir(phi: f64) -> V3 {
    Vector3::new(phi.cos(), phi.sin(), 0.0)
}

/// What the grasp planners know of the object: its boxes, world box, yaw and origin, and
/// the hand's current closing angle.
struct Object<'a> {
    i: usize,
    boxes: Vec<&'a WBox>,
    lo: V3,
    hi: V3,
    yaw: f64,
    origin: V3,
    tcp_phi: f64,
}

/// Plan a grasp of entity `i`: across, else on a knob, else at the rim.
pub fn plan(model: &Model, i: usize) -> Option<Grasp> {
    let boxes: Vec<&WBox> = model.boxes_of(i).collect();
    if boxes.is_empty() {
        return None;
    }
    let (lo, hi) = model.aabb(i);
    let o = Object {
        i,
        boxes,
        lo,
        hi,
        yaw: geometry::yaw_of(&model.poses[i].rotation),
        origin: model.poses[i].translation.vector,
        tcp_phi: super::model::closing_angle(&model.tcp.rotation),
    };
    plan_across(&o)
        .or_else(|| plan_knob(&o))
        .or_else(|| plan_rim(model, &o))
}

/// Across: the object's cross-section at the grasp height (the middle of flat things, near
/// the top of tall ones) fits between the fingers; the narrower axis first, then the one
/// needing less wrist turn.
fn plan_across(o: &Object) -> Option<Grasp> {
    let (lo, hi, yaw, origin, tcp_phi) = (o.lo, o.hi, o.yaw, o.origin, o.tcp_phi);
    let boxes = &o.boxes;
    let height = hi.z - lo.z;
    let support = lo.z;
    // Grasp height: the middle of flat things, near the top of tall ones.
    let zg = if height < FLAT_HEIGHT {
        lo.z + height * 0.5
    } else {
        hi.z - BELOW_TOP.min(height * BELOW_TOP_FRACTION)
    };
    let zg = zg.max(support + TIP_CLEARANCE).min(hi.z - MIN_BELOW_TOP);
    let band: Vec<&WBox> = boxes
        .iter()
        .copied()
        .filter(|b| b.lo.z <= zg + BAND && b.hi.z >= zg - BAND)
        .collect();
    let mut best: Option<(f64, Grasp)> = None;
    for axis in [yaw, yaw + std::f64::consts::FRAC_PI_2] {
        let u = dir(axis);
        let n = Vector3::new(-u.y, u.x, 0.0);
        if band.is_empty() {
            break;
        }
        let (ulo, uhi, nlo, nhi) = extents(&band, &origin, &u, &n);
        let width = uhi - ulo;
        // Everything of the object the open fingers sweep must be within the band's width.
        let (alo, ahi, _, _) = extents(boxes, &origin, &u, &n);
        if width > MAX_WIDTH || ahi - alo > 2.0 * FINGER_TRAVEL - SWEEP_SPARE {
            continue;
        }
        let center = origin + u * ((ulo + uhi) / 2.0) + n * ((nlo + nhi) / 2.0);
        let phi = super::model::nearest_closing(axis, tcp_phi);
        // Prefer the narrower axis, then the one needing less wrist turn.
        let score = width + ACROSS_TURN_WEIGHT * geometry::wrap(phi - tcp_phi).abs();
        let g = Grasp {
            kind: GraspKind::Across,
            pos: Vector3::new(center.x, center.y, zg),
            phi,
            open: ((ahi - alo) / 2.0 + OPEN_MARGIN).min(FINGER_TRAVEL),
            width,
            approach: None,
        };
        if best.as_ref().is_none_or(|(s, _)| score < *s) {
            best = Some((score, g));
        }
    }
    best.map(|(_, g)| g)
}

/// Knob: a narrow feature on top, near the object's middle (a lid's knob; the raised end
/// of a pan's handle, far out, is no knob: held there the object tips out of the fingers).
fn plan_knob(o: &Object) -> Option<Grasp> {
    let (lo, hi, yaw, origin, tcp_phi) = (o.lo, o.hi, o.yaw, o.origin, o.tcp_phi);
    let boxes = &o.boxes;
    let top: Vec<&WBox> = boxes
        .iter()
        .copied()
        .filter(|b| b.hi.z >= hi.z - KNOB_BAND)
        .collect();
    if top.is_empty() {
        return None;
    }
    for axis in [yaw, yaw + std::f64::consts::FRAC_PI_2] {
        let u = dir(axis);
        let n = Vector3::new(-u.y, u.x, 0.0);
        let (ulo, uhi, nlo, nhi) = extents(&top, &origin, &u, &n);
        // A knob stands near the middle (a lid's); the raised end of a pan's handle,
        // far out, is no knob: held there the object tips out of the fingers.
        let kc = origin + u * ((ulo + uhi) / 2.0) + n * ((nlo + nhi) / 2.0);
        let reach = KNOB_REACH * (hi - lo).xy().amax();
        if (kc - origin).xy().norm() > reach.max(KNOB_MIN_REACH) {
            continue;
        }
        if uhi - ulo <= KNOB_MAX_WIDTH && nhi - nlo <= KNOB_MAX_LENGTH {
            // The knob's own bottom: the tips must stay above what it sits on.
            let below: Vec<&WBox> = boxes
                .iter()
                .copied()
                .filter(|b| b.hi.z < hi.z - KNOB_BAND)
                .collect();
            let under = below.iter().map(|b| b.hi.z).fold(lo.z, f64::max);
            let zk = (hi.z - KNOB_BELOW_TOP).max(under + TIP_CLEARANCE);
            let center = origin + u * ((ulo + uhi) / 2.0) + n * ((nlo + nhi) / 2.0);
            return Some(Grasp {
                kind: GraspKind::Knob,
                pos: Vector3::new(center.x, center.y, zk),
                phi: super::model::nearest_closing(axis, tcp_phi),
                open: KNOB_OPEN,
                width: uhi - ulo,
                approach: None,
            });
        }
    }
    None
}

/// Rim: a hollow object's wall pinched at its own top (a handle may stand higher than the
/// rim), the fingers closing radially, away from a handle, where the hand has room; of
/// those, the one nearest the hand, then needing less wrist turn.
fn plan_rim(model: &Model, o: &Object) -> Option<Grasp> {
    let (i, hi, yaw, tcp_phi) = (o.i, o.hi, o.yaw, o.tcp_phi);
    let Ring {
        ring, c, r, handle, ..
    } = fit_ring(&o.boxes, hi.z)?;
    let handle_dir = handle.map(|s| s.y.atan2(s.x));
    // At the wall's own top (a handle may stand higher than the rim).
    let wall_top = ring
        .iter()
        .filter(|b| (b.obb.center() - c).xy().norm() <= r + RING_WALL)
        .map(|b| b.hi.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let zr = if wall_top.is_finite() { wall_top } else { hi.z } - RIM_BELOW_TOP;
    let mut best: Option<(f64, Grasp)> = None;
    let base_xy = model.tcp.translation.vector;
    for k in 0..RIM_DIRECTIONS {
        let theta = yaw + k as f64 * std::f64::consts::TAU / RIM_DIRECTIONS as f64;
        let d = dir(theta);
        // A wall box near this direction.
        let w = c + d * r;
        let near = ring
            .iter()
            .map(|b| (b.obb.center() - w).xy().norm())
            .fold(f64::INFINITY, f64::min);
        if near > RIM_WALL_NEAR {
            continue;
        }
        if let Some(h) = handle_dir {
            if geometry::wrap(theta - h).abs() < std::f64::consts::FRAC_PI_3 {
                continue;
            }
        }
        let open = RIM_OPEN;
        let phi = super::model::nearest_closing(theta, tcp_phi);
        // Room for the fingers and hand (other entities).
        let floor =
            model.gripper_floor_exact([w.x, w.y], [d.x, d.y], 2.0 * open, &[i], RIM_FLOOR_MARGIN);
        if floor > zr {
            continue;
        }
        let to_tcp = (base_xy - w).xy().norm();
        let score = to_tcp + RIM_TURN_WEIGHT * geometry::wrap(phi - tcp_phi).abs();
        let g = Grasp {
            kind: GraspKind::Rim,
            pos: Vector3::new(w.x, w.y, zr),
            phi,
            open,
            width: RIM_WIDTH,
            approach: None,
        };
        if best.as_ref().is_none_or(|(s, _)| score < *s) {
            best = Some((score, g));
        }
    }
    best.map(|(_, g)| g)
}

/// The wall ring of a hollow object: the boxes reaching its top, their centre and radius,
/// and the boxes well outside it (a handle) with the sum of their offsets from the centre
/// (the handle's direction).
struct Ring<'a> {
    ring: Vec<&'a WBox>,
    c: V3,
    r: f64,
    outliers: Vec<&'a WBox>,
    handle: Option<V3>,
}

fn fit_ring<'a>(boxes: &[&'a WBox], top: f64) -> Option<Ring<'a>> {
    let ring: Vec<&WBox> = boxes
        .iter()
        .copied()
        .filter(|b| b.hi.z >= top - RING_BAND)
        .collect();
    if ring.len() < 3 {
        return None;
    }
    let mut xs: Vec<f64> = ring.iter().map(|b| b.obb.center().x).collect();
    let mut ys: Vec<f64> = ring.iter().map(|b| b.obb.center().y).collect();
    xs.sort_by(f64::total_cmp);
    ys.sort_by(f64::total_cmp);
    let c = Vector3::new(xs[xs.len() / 2], ys[ys.len() / 2], 0.0);
    let mut rs: Vec<f64> = ring
        .iter()
        .map(|b| (b.obb.center() - c).xy().norm())
        .collect();
    rs.sort_by(f64::total_cmp);
    let r = rs[rs.len() / 2];
    // Handle: boxes clearly outside the ring radius.
    let outliers: Vec<&WBox> = boxes
        .iter()
        .copied()
        .filter(|b| (b.obb.center() - c).xy().norm() > r + RING_WALL)
        .collect();
    let handle =
        (!outliers.is_empty()).then(|| outliers.iter().map(|b| b.obb.center() - c).sum::<V3>());
    Some(Ring {
        ring,
        c,
        r,
        outliers,
        handle,
    })
}

/// A horizontal pinch of the outer bar of entity `i`'s handle (a mug's), approaching from
/// outside toward the cup's axis with the fingers closing across the bar. `None` when the
/// object has no handle standing out of a wall ring, or the bar is too wide or too short
/// for the fingers.
pub fn plan_handle(model: &Model, i: usize) -> Option<Grasp> {
    let boxes: Vec<&WBox> = model.boxes_of(i).collect();
    let (lo, hi) = model.aabb(i);
    let Ring {
        c,
        outliers,
        handle,
        ..
    } = fit_ring(&boxes, hi.z)?;
    let h = handle?.xy();
    if h.norm() < 1e-6 {
        return None;
    }
    let h = Vector3::new(h.x, h.y, 0.0).normalize();
    // The outer bar: the handle box farthest out along the handle's direction.
    let bar = outliers.iter().max_by(|a, b| {
        (a.obb.center() - c)
            .dot(&h)
            .total_cmp(&(b.obb.center() - c).dot(&h))
    })?;
    // Close across the bar's own faces (the handle's plane need not point exactly away
    // from the fitted centre): of the bar's axes, the horizontal one nearest the rough
    // closing direction.
    let rough = Vector3::new(h.y, -h.x, 0.0);
    let r = bar.obb.pose.rotation.to_rotation_matrix();
    let n = (0..3)
        .map(|k| r.matrix().column(k).into_owned())
        .filter(|v| v.z.abs() < BAR_MAX_TILT)
        .max_by(|x, y| x.dot(&rough).abs().total_cmp(&y.dot(&rough).abs()))?;
    let n = Vector3::new(n.x, n.y, 0.0).normalize();
    let a = Vector3::new(n.y, -n.x, 0.0);
    let a = if a.dot(&h) > 0.0 { -a } else { a };
    let bc = bar.obb.center();
    let (ulo, uhi, slo, shi) = extents(&[*bar], &bc, &n, &a);
    let width = uhi - ulo;
    let (zlo, zhi) = (bar.lo.z, bar.hi.z);
    // The fingers are 2 FINGER_HALF[0] tall here: the bar must be taller, and no wider
    // than the fingers open.
    let fh = crate::sim::arm::FINGER_HALF[0];
    if width > MAX_WIDTH || zhi - zlo < 2.0 * fh + BAR_SPARE || zlo < lo.z - BAR_BELOW_BOTTOM {
        return None;
    }
    // Fingers in the upper part of the bar (the wrist then clears the table), the bar
    // between the pads just behind the finger tips.
    let z = (zhi - fh - BAR_TOP_GAP).max((zlo + zhi) / 2.0);
    let centre = bc + n * ((ulo + uhi) / 2.0) + a * ((slo + shi) / 2.0 + BAR_DEPTH);
    let tcp_phi = super::model::closing_angle(&model.tcp.rotation);
    let phi = super::model::nearest_closing(n.y.atan2(n.x), tcp_phi);
    Some(Grasp {
        kind: GraspKind::Handle,
        pos: Vector3::new(centre.x, centre.y, z),
        phi,
        open: (width / 2.0 + OPEN_MARGIN).min(FINGER_TRAVEL),
        width,
        approach: Some(a),
    })
}
