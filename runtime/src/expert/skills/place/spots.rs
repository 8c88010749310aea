//! Where in a region an object goes:
//! - [`slot_point`]: side by side with the plan's other objects for the same region, along
//!   the box axis with the most room, neighbours 2.5 cm apart where the box has room (a
//!   held object swings a little as it is lowered past the one already there);
//! - [`open_point`]: for an object lowered into a region from above, the point nearest the
//!   slot from the footprint of the object *as it hangs in the hand* (a rim-held bowl is
//!   tilted and covers more than when it stands): clear of everything above the region's
//!   floor (a cabinet's body over a pulled-out drawer, the handle of the drawer above) and
//!   of its walls, with 1.5 cm of room where there is some, the least overlap where there
//!   is none.

use crate::expert::model::{self, Model};
use crate::expert::skills::shape::footprint;
use crate::expert::trace::{Event, Trace};
use crate::expert::tuning::place::*;
use crate::sim::geometry::{self, Obb, V3};
use nalgebra::{Point3, Vector3};

/// Where in region box `b` to put object `i` when it is the `slot`-th of `slots` objects
/// going there: slots side by side along the box axis with the most room, each a free
/// spot if one exists.
pub fn slot_point(m: &Model, i: usize, b: &Obb, slot: usize, slots: usize) -> V3 {
    let c = b.center();
    let oyaw = geometry::yaw_of(&m.poses[i].rotation);
    let (ex, ey) = footprint(m, i, oyaw);
    let ax = b.pose.rotation * Vector3::x();
    let ay = b.pose.rotation * Vector3::y();
    // Object extent along each box axis.
    let along = |a: &V3| {
        let u = Vector3::new(oyaw.cos(), oyaw.sin(), 0.0);
        let n = Vector3::new(-u.y, u.x, 0.0);
        (a.dot(&u)).abs() * ex + (a.dot(&n)).abs() * ey
    };
    let mut p = c;
    if slots > 1 {
        let (wx, wy) = (along(&ax), along(&ay));
        let (hx, hy) = (b.half.x, b.half.y);
        let slack_x = hx - (slots - 1) as f64 * (wx + SLOT_SLACK_GAP) / 2.0;
        let slack_y = hy - (slots - 1) as f64 * (wy + SLOT_SLACK_GAP) / 2.0;
        let (axis, w, h) = if slack_x >= slack_y {
            (ax, wx, hx)
        } else {
            (ay, wy, hy)
        };
        // Neighbours SLOT_GAP apart where the box has the room: a held object swings a
        // little as it is lowered past the one already there.
        let spacing = (w + SLOT_GAP)
            .max(2.0 * h / slots as f64)
            .min(2.0 * (h - SLOT_END_MARGIN) / (slots - 1) as f64);
        let off = (slot as f64 - (slots - 1) as f64 / 2.0) * spacing;
        p = c + axis * off;
    }
    p
}

/// The point of region box `b` nearest `start` where object `i` can be lowered in from
/// above: the object's footprint as it hangs now (a bowl held at its rim hangs tilted and
/// covers more than when it stands) clear of everything over the region's floor (a
/// cabinet's body over the back of a pulled-out drawer, the handle of the drawer above) and
/// of the walls. `start` if it is free; the point with the most clearance if none is; `start`
/// if every point is covered (a container entered sideways).
pub fn open_point(m: &Model, i: usize, b: &Obb, start: V3, foot: (V3, V3), tr: &mut Trace) -> V3 {
    let (dlo, dhi) = foot;
    let floor = b.center().z - b.aabb_half().z;
    let overhead = |w: &model::WBox| w.lo.z > floor + OVERHEAD_ABOVE;
    let wall =
        |w: &model::WBox| w.lo.z <= floor + OVERHEAD_ABOVE && w.hi.z > floor + OVERHEAD_ABOVE;
    // Signed horizontal gap between the object's footprint with its origin at `c` and the
    // nearest box selected by `sel` (negative: the overlap, along the axis where it is
    // least), so that where nothing is free the point of least overlap is found.
    let gap = |c: &V3, sel: &dyn Fn(&model::WBox) -> bool| {
        let (fl, fh) = (c + dlo, c + dhi);
        m.boxes
            .iter()
            .filter(|w| w.entity != i && sel(w))
            .map(|w| {
                let sx = (w.lo.x - fh.x).max(fl.x - w.hi.x);
                let sy = (w.lo.y - fh.y).max(fl.y - w.hi.y);
                if sx <= 0.0 && sy <= 0.0 {
                    sx.max(sy)
                } else {
                    (sx.max(0.0).powi(2) + sy.max(0.0).powi(2)).sqrt()
                }
            })
            .fold(f64::INFINITY, f64::min)
    };
    let both = |w: &model::WBox| overhead(w) || wall(w);
    if gap(&start, &both) >= OPEN_SPARE {
        return start;
    }
    let mut cands: Vec<(f64, f64, V3)> = Vec::new();
    let n = OPEN_GRID;
    for u in 0..=n {
        for v in 0..=n {
            let l = V3::new(
                b.half.x * (2.0 * u as f64 / n as f64 - 1.0),
                b.half.y * (2.0 * v as f64 / n as f64 - 1.0),
                0.0,
            );
            let c = (b.pose * Point3::from(l)).coords;
            let c = V3::new(c.x, c.y, start.z);
            // Under a cover at the point itself: no way in from above here.
            let covered = m.boxes.iter().any(|w| {
                w.entity != i
                    && overhead(w)
                    && c.x >= w.lo.x
                    && c.x <= w.hi.x
                    && c.y >= w.lo.y
                    && c.y <= w.hi.y
            });
            if !covered {
                cands.push((gap(&c, &both), (c - start).norm(), c));
            }
        }
    }
    // The nearest point with the room wanted, or as much room as there is anywhere.
    let most = cands.iter().map(|c| c.0).fold(f64::NEG_INFINITY, f64::max);
    let want = most.min(OPEN_SPARE) - OPEN_ROOM_TOL;
    let best = cands
        .iter()
        .filter(|c| c.0 >= want)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|c| c.2);
    tr.emit(|| Event::OpenPoint {
        start: start.into(),
        foot_lo: [dlo.x, dlo.y],
        foot_hi: [dhi.x, dhi.y],
        most_room: most,
        chosen: best.map(|c| [c.x, c.y]),
    });
    if let (true, Some(c)) = (tr.on(), best) {
        let (fl, fh) = (c + dlo, c + dhi);
        for w in m.boxes.iter().filter(|w| w.entity != i && both(w)) {
            let sx = (w.lo.x - fh.x).max(fl.x - w.hi.x);
            let sy = (w.lo.y - fh.y).max(fl.y - w.hi.y);
            if sx < OPEN_TRACE_NEAR && sy < OPEN_TRACE_NEAR {
                tr.emit(|| Event::OpenPointNear {
                    entity: m.entities[w.entity].name.clone(),
                    part: w.part,
                    lo: w.lo.into(),
                    hi: w.hi.into(),
                    gap_x: sx,
                    gap_y: sy,
                });
            }
        }
    }
    best.unwrap_or(start)
}
