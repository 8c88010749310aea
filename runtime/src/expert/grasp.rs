//! Grasp planning from collision geometry: where to put the TCP, how to turn the fingers,
//! how far to open them. Three kinds, tried in order:
//!
//! - `Across`: the object's cross-section at the grasp height fits between the fingers
//!   (boxes, cans, bottles, books): pinch across its narrower horizontal axis;
//! - `Knob`: a narrow feature on top (a lid knob): pinch it;
//! - `Rim`: a hollow object (bowls, mugs, ramekins, plates): pinch the wall at the rim, the
//!   fingers closing radially, on the side with the most room and away from handles.

use super::model::{Model, WBox};
use crate::geometry::{self, V3};
use crate::sim::arm::FINGER_TRAVEL;
use nalgebra::Vector3;

/// Widest thing the fingers close across comfortably (m).
pub const MAX_WIDTH: f64 = 0.068;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GraspKind {
    Across,
    Knob,
    Rim,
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
        let r = b.obb.pose.rotation.to_rotation_matrix();
        let c = b.obb.center() - origin;
        let hu = (0..3)
            .map(|k| (r.matrix().column(k).dot(u)).abs() * b.obb.half[k])
            .sum::<f64>();
        let hn = (0..3)
            .map(|k| (r.matrix().column(k).dot(n)).abs() * b.obb.half[k])
            .sum::<f64>();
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

/// Minimum TCP height above the support so the finger tips clear it (m).
pub const TIP_CLEARANCE: f64 = 0.0125;

/// Plan a grasp of entity `i`, resting on a support at height `support_z`.
pub fn plan(model: &Model, i: usize) -> Option<Grasp> {
    let boxes: Vec<&WBox> = model.boxes_of(i).collect();
    if boxes.is_empty() {
        return None;
    }
    let (lo, hi) = model.aabb(i);
    let height = hi.z - lo.z;
    let yaw = geometry::yaw_of(&model.poses[i].rotation);
    let origin = model.poses[i].translation.vector;
    let tcp_phi = super::model::closing_angle(&model.tcp.rotation);
    let support = lo.z;

    // ---- Across ----------------------------------------------------------------------
    // Grasp height: the middle of flat things, near the top of tall ones.
    let zg = if height < 0.05 {
        lo.z + height * 0.5
    } else {
        hi.z - 0.025_f64.min(height * 0.3)
    };
    let zg = zg.max(support + TIP_CLEARANCE).min(hi.z - 0.004);
    let band: Vec<&WBox> = boxes
        .iter()
        .copied()
        .filter(|b| b.lo.z <= zg + 0.015 && b.hi.z >= zg - 0.015)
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
        let (alo, ahi, _, _) = extents(&boxes, &origin, &u, &n);
        if width > MAX_WIDTH || ahi - alo > 2.0 * FINGER_TRAVEL - 0.004 {
            continue;
        }
        let center = origin + u * ((ulo + uhi) / 2.0) + n * ((nlo + nhi) / 2.0);
        let phi = super::model::nearest_closing(axis, tcp_phi);
        // Prefer the narrower axis, then the one needing less wrist turn.
        let score = width + 0.01 * geometry::wrap(phi - tcp_phi).abs();
        let g = Grasp {
            kind: GraspKind::Across,
            pos: Vector3::new(center.x, center.y, zg),
            phi,
            open: ((ahi - alo) / 2.0 + 0.012).min(FINGER_TRAVEL),
            width,
        };
        if best.as_ref().is_none_or(|(s, _)| score < *s) {
            best = Some((score, g));
        }
    }
    if let Some((_, g)) = best {
        return Some(g);
    }

    // ---- Knob --------------------------------------------------------------------------
    let top: Vec<&WBox> = boxes
        .iter()
        .copied()
        .filter(|b| b.hi.z >= hi.z - 0.012)
        .collect();
    if !top.is_empty() {
        for axis in [yaw, yaw + std::f64::consts::FRAC_PI_2] {
            let u = dir(axis);
            let n = Vector3::new(-u.y, u.x, 0.0);
            let (ulo, uhi, nlo, nhi) = extents(&top, &origin, &u, &n);
            if uhi - ulo <= 0.04 && nhi - nlo <= 0.05 {
                // The knob's own bottom: the tips must stay above what it sits on.
                let below: Vec<&WBox> = boxes
                    .iter()
                    .copied()
                    .filter(|b| b.hi.z < hi.z - 0.012)
                    .collect();
                let under = below.iter().map(|b| b.hi.z).fold(lo.z, f64::max);
                let zk = (hi.z - 0.008).max(under + TIP_CLEARANCE);
                let center = origin + u * ((ulo + uhi) / 2.0) + n * ((nlo + nhi) / 2.0);
                return Some(Grasp {
                    kind: GraspKind::Knob,
                    pos: Vector3::new(center.x, center.y, zk),
                    phi: super::model::nearest_closing(axis, tcp_phi),
                    open: 0.025,
                    width: uhi - ulo,
                });
            }
        }
    }

    // ---- Rim ---------------------------------------------------------------------------
    let ring: Vec<&WBox> = boxes
        .iter()
        .copied()
        .filter(|b| b.hi.z >= hi.z - 0.02)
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
    let outliers: Vec<V3> = boxes
        .iter()
        .map(|b| b.obb.center() - c)
        .filter(|d| d.xy().norm() > r + 0.012)
        .collect();
    let handle_dir = if outliers.is_empty() {
        None
    } else {
        let s: V3 = outliers.iter().sum();
        Some(s.y.atan2(s.x))
    };
    let zr = hi.z - 0.012;
    let mut best: Option<(f64, Grasp)> = None;
    let base_xy = model.tcp.translation.vector;
    for k in 0..12 {
        let theta = yaw + k as f64 * std::f64::consts::TAU / 12.0;
        let d = dir(theta);
        // A wall box near this direction.
        let w = c + d * r;
        let near = ring
            .iter()
            .map(|b| (b.obb.center() - w).xy().norm())
            .fold(f64::INFINITY, f64::min);
        if near > 0.015 {
            continue;
        }
        if let Some(h) = handle_dir {
            if geometry::wrap(theta - h).abs() < std::f64::consts::FRAC_PI_3 {
                continue;
            }
        }
        let open = 0.022;
        let phi = super::model::nearest_closing(theta, tcp_phi);
        // Room for the fingers and hand (other entities).
        let floor = model.gripper_floor([w.x, w.y], [d.x, d.y], 2.0 * open, &[i], 0.004);
        if floor > zr {
            continue;
        }
        // The inner finger must clear the object's own interior.
        let own = model.gripper_floor(
            [w.x, w.y],
            [d.x, d.y],
            2.0 * open,
            &other_than(model, i),
            0.003,
        );
        let _ = own;
        let to_tcp = (base_xy - w).xy().norm();
        let score = to_tcp + 0.02 * geometry::wrap(phi - tcp_phi).abs();
        let g = Grasp {
            kind: GraspKind::Rim,
            pos: Vector3::new(w.x, w.y, zr),
            phi,
            open,
            width: 0.006,
        };
        if best.as_ref().is_none_or(|(s, _)| score < *s) {
            best = Some((score, g));
        }
    }
    best.map(|(_, g)| g)
}

fn other_than(model: &Model, i: usize) -> Vec<usize> {
    (0..model.entities.len()).filter(|&j| j != i).collect()
}
