//! The plan of a place into a side-entry region: the hand turned to face the opening, the
//! object as deep as the back wall allows with the hand's front outside, centred in the
//! clear stretch between the side walls, just above the cavity's floor.

use super::{Place, PlacePhase};
use crate::expert::model::Model;
use crate::expert::model::{self, down_with_closing};
use crate::expert::skills::motion::path_top;
use crate::expert::skills::motion::{dist, rot_err, servo, CLOSE, OPEN};
use crate::expert::skills::shape::{bottom_radius, extents_along};
use crate::expert::skills::side_entry::{body_boxes, SideEntry};
use crate::expert::skills::target::Target;
use crate::expert::skills::Out;
use crate::expert::trace::{Event, Trace};
use crate::expert::tuning::place::*;
use crate::sim::geometry::{self, V3};
use nalgebra::{UnitQuaternion, Vector3};
use nsvla_compiler::scene::model::Scene;

impl Place {
    /// Plan a side entry: turn the hand about the vertical to face into the cavity, put the
    /// object's origin as deep as the back wall allows while the hand stays out of the
    /// opening, laterally clear of the side walls, just above the cavity's floor.
    pub(super) fn plan_side(
        &mut self,
        m: &Model,
        i: usize,
        tgt: &Target,
        se: SideEntry,
        tr: &mut Trace,
    ) -> Option<()> {
        let region = tgt.region?;
        let tp = m.tcp.translation.vector;
        let d = se.d;
        let e = Vector3::new(-d.y, d.x, 0.0);
        let a = m.tcp.rotation * Vector3::z();
        let turn = geometry::wrap(d.y.atan2(d.x) - a.y.atan2(a.x));
        let d_rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn);
        let rot = d_rot * m.tcp.rotation;
        let origin = m.poses[i].translation.vector;
        // The object's origin relative to the TCP, and its extents relative to the origin
        // (along d, across, down), once the hand is turned: now, along the directions
        // that the turn takes to d and across it.
        let off = d_rot * (origin - tp);
        let (elo, ehi) = extents_along(m, i, &(d_rot.inverse() * d));
        if !elo.x.is_finite() {
            return None;
        }
        let (back, fwd, llo, lhi, zlo, zhi) = (elo.x, ehi.x, elo.y, ehi.y, elo.z, ehi.z);
        let rc = region.center();
        // Deep, clear of the back wall; the hand's front (the finger roots, 4.5 cm behind
        // the TCP) out of the opening.
        let off_d = off.dot(&d);
        let s_goal = (se.back_s - fwd - SIDE_BACK_GAP)
            .min(se.open_s - SIDE_OPENING_GAP + FINGER_ROOTS + off_d);
        if s_goal < rc.dot(&d) - region.half_along(&d) + SIDE_MIN_DEPTH {
            return None;
        }
        // Support under the goal, and room under the ceiling.
        let r = bottom_radius(m, i).max(MIN_FOOT_RADIUS);
        let floor_at = |xy: &V3| {
            m.support_top(tgt.parent, [xy.x, xy.y], r, rc.z + region.aabb_half().z)
                .unwrap_or(rc.z - region.aabb_half().z)
        };
        // Across: the region's centre line, or the nearest line clear of the side walls.
        let body = body_boxes(m, tgt.parent);
        let l0 = rc.dot(&e);
        let clear = |l: f64| {
            let o = d * s_goal + e * l;
            let z = floor_at(&o) + SIDE_CHECK_LIFT;
            !(0..=4).any(|ks| {
                (0..=4).any(|kl| {
                    (0..=2).any(|kz| {
                        let p = d * (s_goal + back + (fwd - back) * ks as f64 / 4.0)
                            + e * (l + llo - SIDE_LATERAL_PAD
                                + (lhi - llo + 2.0 * SIDE_LATERAL_PAD) * kl as f64 / 4.0)
                            + Vector3::new(0.0, 0.0, z + (zhi - zlo) * kz as f64 / 2.0);
                        body.iter().any(|w| w.obb.contains(&p, 0.0))
                    })
                })
            })
        };
        // The middle of the clear stretch nearest the region's centre line (the object
        // drifts a little as it slides).
        let ls: Vec<f64> = (-SIDE_LATERAL_LINES..=SIDE_LATERAL_LINES)
            .map(|k| l0 + SIDE_LATERAL_STEP * k as f64)
            .collect();
        let free: Vec<bool> = ls.iter().map(|&l| clear(l)).collect();
        let near = (0..ls.len())
            .filter(|&k| free[k])
            .min_by(|&x, &y| (ls[x] - l0).abs().total_cmp(&(ls[y] - l0).abs()));
        let l_goal = match near {
            Some(k) => {
                let (mut lo_k, mut hi_k) = (k, k);
                while lo_k > 0 && free[lo_k - 1] {
                    lo_k -= 1;
                }
                while hi_k + 1 < ls.len() && free[hi_k + 1] {
                    hi_k += 1;
                }
                (ls[lo_k] + ls[hi_k]) / 2.0
            }
            None => l0,
        };
        let o = d * s_goal + e * l_goal;
        let support = floor_at(&o);
        if support + RELEASE_HEIGHT + (zhi - zlo) > se.ceiling - SIDE_CEILING_GAP {
            return None;
        }
        self.support = support;
        let hang = zlo + off.z;
        let release = support + RELEASE_HEIGHT - hang;
        let point = Vector3::new(o.x, o.y, support);
        self.point = point;
        self.goal = Vector3::new(point.x - off.x, point.y - off.y, release);
        self.rot = rot;
        let depth = (s_goal + fwd - se.open_s + SIDE_ENTRY_MARGIN).max(0.0);
        let entry = self.goal - d * depth;
        self.side = Some((se, entry));
        self.grip_offset = origin - tp;
        self.zt = (path_top(m, &tp, &entry, PATH_PAD, &[i]) - hang + TRAVEL_CLEARANCE)
            .max(release + TRAVEL_OVER_RELEASE)
            .max(tp.z);
        self.retreat_to = entry + Vector3::new(0.0, 0.0, RETREAT_RISE);
        tr.emit(|| Event::SideEntryPlan {
            d: [d.x, d.y],
            open_s: se.open_s,
            back_s: se.back_s,
            s_goal,
            fwd,
            off_d,
            lateral: l_goal,
            centre: l0,
            goal: self.goal.into(),
            entry: entry.into(),
            ceiling: se.ceiling,
            support,
        });
        Some(())
    }

    /// Down in front of the opening, the object outside it.
    pub(super) fn lower_to_opening(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        let entry = self.side.expect("side").1;
        if dist(m, &entry) < ENTRY_TOL || self.t > ENTRY_TIMEOUT {
            self.last_s = m.tcp.translation.vector.dot(&self.side.expect("side").0.d);
            self.stall = 0;
            self.go(PlacePhase::Slide);
            return self.step(scene, m, tr);
        }
        let v = if m.tcp.translation.vector.z - entry.z > LOWER_FAST_ABOVE {
            LOWER_FAST_SPEED
        } else {
            LOWER_SPEED
        };
        Out::Act(servo(m, &entry, &self.rot, CLOSE, v))
    }

    /// In along the cavity's floor to the goal, until there or the hand stalls.
    pub(super) fn slide(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        self.track(m);
        let d = self.side.expect("side").0.d;
        let s = m.tcp.translation.vector.dot(&d);
        if s > self.last_s + SLIDE_PROGRESS {
            self.stall = 0;
        } else {
            self.stall += 1;
        }
        self.last_s = s;
        tr.emit(|| Event::PlaceSlide {
            t: self.t,
            tcp: m.tcp.translation.vector.into(),
            goal: self.goal.into(),
            rot_err: rot_err(m, &self.rot),
            joints: m.q.as_slice().to_vec(),
        });
        if dist(m, &self.goal) < AT_GOAL_TOL
            || (self.stall >= SLIDE_STALL_STEPS && self.t > SLIDE_MIN_STEPS)
            || self.t > SLIDE_TIMEOUT
        {
            self.go(PlacePhase::Release);
            return self.step(scene, m, tr);
        }
        Out::Act(servo(m, &self.goal, &self.rot, CLOSE, SLIDE_SPEED))
    }

    /// Back out of the opening before going up; then up with the hand turned back to
    /// pointing down, as the next skill expects to start (of three closing angles, the one
    /// the arm reaches best).
    pub(super) fn back_out(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        let entry = self.side.expect("side").1;
        let p = m.tcp.translation.vector;
        let out = Vector3::new(entry.x, entry.y, p.z);
        if dist(m, &out) < BACK_OUT_TOL || self.t > BACK_OUT_TIMEOUT {
            self.backed = true;
            self.retreat_to = out + Vector3::new(0.0, 0.0, RETREAT_RISE);
            let phi = model::closing_angle(&m.tcp.rotation);
            let at = |phi: f64| {
                m.reach_cost(&geometry::Iso::from_parts(
                    self.retreat_to.into(),
                    down_with_closing(phi),
                ))
            };
            let phi = [
                phi,
                phi + std::f64::consts::FRAC_PI_2,
                phi - std::f64::consts::FRAC_PI_2,
            ]
            .into_iter()
            .min_by(|a, b| at(*a).total_cmp(&at(*b)))
            .expect("three");
            self.rot = down_with_closing(phi);
            self.go(PlacePhase::Retreat);
            return self.step(scene, m, tr);
        }
        Out::Act(servo(m, &out, &self.rot, OPEN, BACK_OUT_SPEED))
    }
}
