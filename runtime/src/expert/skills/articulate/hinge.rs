//! Hinges (doors, knobs): push the point of the lever (a door's panel, a knob's fin) 70%
//! of the way out from the axis around the arc toward the goal angle, with closed fingers.

use super::{ArtPhase, Articulate, Joint};
use crate::expert::model::{self, down_with_closing, Model};
use crate::expert::skills::motion::{dist, path_top, rot_err, servo, travel, CLOSE, TIP};
use crate::expert::skills::Out;
use crate::expert::trace::{Event, Trace};
use crate::expert::tuning::articulate::*;
use crate::sim::arm::FINGER_HALF;
use crate::sim::geometry::{Quat, V3};
use nalgebra::{Point3, Vector3};

/// Where and how the closed fingers meet a hinge's lever this step.
struct Lever {
    /// The hand's orientation (pointing down, closing across the lever's radius).
    rot: Quat,
    /// The height the fingers work at.
    z: f64,
    /// Horizontal direction the contact point moves in for the joint moving toward the
    /// goal (unit).
    v: V3,
    /// The TCP just behind the contact point (against `v`), and the point before that.
    behind: V3,
    pre: V3,
}

impl Articulate {
    /// Hinges: push the part's lever point around the hinge toward the goal angle.
    pub(super) fn hinge(&mut self, m: &Model, j: Joint, tr: &mut Trace) -> Out {
        let Some(l) = self.lever(m, j, tr) else {
            return Out::GiveUp;
        };
        self.rot = l.rot;
        match self.phase {
            ArtPhase::Approach | ArtPhase::Engage | ArtPhase::Close => {
                self.hinge_approach(m, j, &l, tr)
            }
            ArtPhase::Move => {
                if j.done || self.t > LEVER_MOVE_TIMEOUT {
                    let p = m.tcp.translation.vector;
                    self.back_to = p - l.v * LEVER_BACK_OFF;
                    self.go(ArtPhase::Back);
                    return self.step_again(m, j, tr);
                }
                // Press into the lever and along the arc.
                let target = l.behind + l.v * LEVER_PRESS;
                Out::Act(servo(m, &target, &l.rot, CLOSE, MOVE_SPEED))
            }
            ArtPhase::Back => {
                if dist(m, &self.back_to) < BACK_TOL || self.t > LEVER_BACK_TIMEOUT {
                    self.back_to.z += UP_RISE;
                    self.go(ArtPhase::Up);
                    return self.step_again(m, j, tr);
                }
                Out::Act(servo(m, &self.back_to, &l.rot, CLOSE, BACK_SPEED))
            }
            ArtPhase::Up | ArtPhase::Release => {
                if dist(m, &self.back_to) < UP_TOL || self.t > UP_TIMEOUT {
                    return Out::Done { held: None };
                }
                Out::Act(servo(m, &self.back_to, &l.rot, CLOSE, UP_SPEED))
            }
        }
    }

    /// The lever (for a door, the big panel; for a knob, its tallest box, the fin) and the
    /// contact on it: the point of the lever farthest from the axis, 70% of the way out,
    /// met low enough, clear of everything else under the closed fingers. `None` if the
    /// part has no box.
    fn lever(&self, m: &Model, j: Joint, tr: &mut Trace) -> Option<Lever> {
        let Joint { i, k, goal, .. } = j;
        let cat = m.entities[i].cat.expect("checked");
        let spec = &cat.joints[k];
        let pose = m.poses[i];
        let axis_w = pose.rotation * V3::new(spec.axis[0], spec.axis[1], spec.axis[2]).normalize();
        let pivot = (pose * Point3::new(spec.pos[0], spec.pos[1], spec.pos[2])).coords;
        let q = m.joints[i][k];
        let sign = if goal > q { 1.0 } else { -1.0 };
        let parts: Vec<&model::WBox> = m
            .boxes
            .iter()
            .filter(|b| b.entity == i && b.part == k + 1)
            .collect();
        let lever = parts.iter().max_by(|x, y| {
            let kx = (x.hi.z - x.lo.z) * (x.hi - x.lo).xy().norm();
            let ky = (y.hi.z - y.lo.z) * (y.hi - y.lo).xy().norm();
            kx.total_cmp(&ky)
        })?;
        let c = lever.obb.center();
        let mut far = c;
        let mut fr = 0.0;
        for s in 0..8 {
            let sv = V3::new(
                if s & 1 == 0 { -1.0 } else { 1.0 },
                if s & 2 == 0 { -1.0 } else { 1.0 },
                if s & 4 == 0 { -1.0 } else { 1.0 },
            );
            let p = (lever.obb.pose * Point3::from(lever.obb.half.component_mul(&sv))).coords;
            let r = (p - pivot).xy().norm();
            if r > fr {
                fr = r;
                far = p;
            }
        }
        let radial = (far - pivot).xy();
        let rdir = Vector3::new(radial.x, radial.y, 0.0).normalize();
        let reach = LEVER_REACH * fr.max(MIN_LEVER_RADIUS);
        let contact = Vector3::new(pivot.x, pivot.y, 0.0) + rdir * reach;
        // Direction the contact point moves for the joint moving toward the goal.
        let v = axis_w.cross(&rdir) * sign;
        let v = Vector3::new(v.x, v.y, 0.0).normalize();
        // Lever half thickness along v.
        let thick = lever.obb.half_along(&v);
        let standoff = thick + FINGER_HALF[0] + STANDOFF_GAP;
        let flip = if self.flip { std::f64::consts::PI } else { 0.0 };
        let phi =
            model::nearest_closing(rdir.y.atan2(rdir.x), model::closing_angle(&m.tcp.rotation))
                + flip;
        let rot = down_with_closing(phi);
        // Low enough to meet the lever, clear of everything else (other parts of the fixture,
        // the table) under the closed fingers.
        let spot = Vector3::new(contact.x, contact.y, 0.0) - v * standoff;
        let lever_part = k + 1;
        let floor = m.gripper_floor_where(
            [spot.x, spot.y],
            [phi.cos(), phi.sin()],
            0.0,
            |b| !(b.entity == i && b.part == lever_part),
            LEVER_FLOOR_MARGIN,
        );
        let z = c.z.max(lever.lo.z + LEVER_BOTTOM).max(floor);
        let behind = Vector3::new(contact.x, contact.y, z) - v * standoff;
        let pre = behind - v * LEVER_BACKOFF;
        tr.emit(|| Event::Hinge {
            phase: self.phase_name(),
            t: self.t,
            q,
            goal,
            pivot: pivot.into(),
            far: far.into(),
            contact: contact.into(),
            v: v.into(),
            behind: behind.into(),
            pre: pre.into(),
            tcp: m.tcp.translation.vector.into(),
            rot_err: rot_err(m, &rot),
            joints: m.q.as_slice().to_vec(),
            travel_z: self.zt,
        });
        Some(Lever {
            rot,
            z,
            v,
            behind,
            pre,
        })
    }

    /// To the point before the contact, down beside the lever only with the hand turned as
    /// planned (a long hand still turning sweeps into the door); a hand that does not turn
    /// there (the wrist at its limit) flips its closing axis half a turn.
    fn hinge_approach(&mut self, m: &Model, j: Joint, l: &Lever, tr: &mut Trace) -> Out {
        let (rot, pre) = (&l.rot, &l.pre);
        if j.done && self.t <= 1 {
            return Out::Done { held: None };
        }
        if self.t == 1 {
            let tcp = m.tcp.translation.vector;
            self.zt = (path_top(m, &tcp, pre, PATH_PAD, &[]) + TIP + LEVER_TRAVEL_CLEARANCE)
                .max(l.z + LEVER_TRAVEL_OVER);
        }
        if dist(m, pre) < LEVER_AT_PRE_TOL && rot_err(m, rot) < LEVER_AT_PRE_TURN_TOL {
            self.go(ArtPhase::Move);
            return self.step_again(m, j, tr);
        }
        if self.t > APPROACH_TIMEOUT {
            return Out::GiveUp;
        }
        let mut w = travel(m, pre, self.zt);
        let tcp = m.tcp.translation.vector;
        if (tcp - pre).xy().norm() < TURNING_NEAR && rot_err(m, rot) > TURNING_TOL {
            w = Vector3::new(pre.x, pre.y, tcp.z.max(self.zt));
            self.stuck += 1;
            if self.stuck == FLIP_AFTER {
                self.flip = !self.flip;
            }
        }
        Out::Act(servo(m, &w, rot, CLOSE, APPROACH_SPEED))
    }
}
