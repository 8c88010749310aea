//! Drawers (slide joints): pull by pinching the handle's bar with a horizontal hand (of
//! its two rolls, the one the arm reaches), push shut by pressing the bar's front with the
//! closed fingers of a hand pitched forward (the wrist clear of the handle above).
//!
//! Pushing shut, the hand points down pitched [`PUSH_PITCH`] toward the cabinet
//! (`model::down_pitched`): the finger tips lead, and the wrist capsule stays clear of the
//! handle of the drawer above (a horizontal hand is ~19 cm tall across its fingers and
//! cannot get down to a bottom drawer).

use super::{ArtPhase, Articulate, Joint};
use crate::expert::model::{self, horizontal_up, Model};
use crate::expert::skills::motion::{
    dist, grip_for, path_top, rot_err, servo, travel, FingersClosing, CLOSE, OPEN, PUSH_PITCH, TIP,
};
use crate::expert::skills::Out;
use crate::expert::trace::{Event, Trace};
use crate::expert::tuning::articulate::*;
use crate::sim::arm::FINGER_HALF;
use crate::sim::geometry::{self, Quat, V3};
use nalgebra::Vector3;

/// How the hand works a drawer this step: along which directions, where, turned how.
struct DrawerGrip {
    /// The joint's axis in the world, and its horizontal part (into the cabinet, unit).
    axis_w: V3,
    a: V3,
    /// The joint value now.
    q: f64,
    /// The hand's orientation, where it engages the handle, and the point before that.
    rot: Quat,
    engage: V3,
    pre: V3,
}

impl Articulate {
    pub(super) fn drawer(&mut self, m: &Model, j: Joint, tr: &mut Trace) -> Out {
        let Some(g) = self.drawer_grip(m, j, tr) else {
            return Out::GiveUp;
        };
        self.rot = g.rot;
        match self.phase {
            ArtPhase::Approach => self.drawer_approach(m, j, &g, tr),
            ArtPhase::Engage => self.drawer_engage(m, j, &g, tr),
            ArtPhase::Close => self.drawer_close(m, j, &g, tr),
            ArtPhase::Move => self.drawer_move(m, j, &g, tr),
            ArtPhase::Release => self.drawer_release(m, j, &g, tr),
            ArtPhase::Back => self.drawer_back(m, j, tr),
            ArtPhase::Up => {
                if dist(m, &self.back_to) < UP_TOL || self.t > UP_TIMEOUT {
                    return Out::Done { held: None };
                }
                Out::Act(servo(m, &self.back_to, &g.rot, OPEN, UP_SPEED))
            }
        }
    }

    /// The drawer's handle (the part's box farthest out, against the axis) and how the
    /// hand works it: pull by pinching the bar's middle with a horizontal hand (at the
    /// first step, of its two rolls the one the arm reaches better); push by pressing the
    /// bar's front with the side of the closed fingers, the hand pointing down (a
    /// horizontal hand is ~19 cm tall across its fingers and cannot get down to a bottom
    /// drawer). `None` if the part has no box.
    fn drawer_grip(&mut self, m: &Model, j: Joint, tr: &mut Trace) -> Option<DrawerGrip> {
        let Joint { i, k, goal, .. } = j;
        let cat = m.entities[i].cat.expect("checked");
        let spec = &cat.joints[k];
        let axis_w =
            m.poses[i].rotation * V3::new(spec.axis[0], spec.axis[1], spec.axis[2]).normalize();
        let a = Vector3::new(axis_w.x, axis_w.y, 0.0).normalize(); // into the cabinet
        let q = m.joints[i][k];
        let h = m
            .boxes
            .iter()
            .filter(|b| b.entity == i && b.part == k + 1)
            .min_by(|x, y| x.obb.center().dot(&a).total_cmp(&y.obb.center().dot(&a)))?;
        let hc = h.obb.center();
        let depth = h.obb.half_along(&a);
        // Of the two horizontal hands (closing axis up or down), the one the arm reaches.
        if self.phase == ArtPhase::Approach && self.t <= 1 {
            let p = hc - a * HANDLE_BACKOFF;
            let c1 = m.reach_cost(&geometry::Iso::from_parts(
                nalgebra::Translation3::from(p),
                horizontal_up([a.x, a.y], 1.0),
            ));
            let c2 = m.reach_cost(&geometry::Iso::from_parts(
                nalgebra::Translation3::from(p),
                horizontal_up([a.x, a.y], -1.0),
            ));
            self.up = if c1 <= c2 { 1.0 } else { -1.0 };
        }
        let (rot, engage, pre) = if self.open {
            let rot = horizontal_up([a.x, a.y], self.up);
            (rot, hc, hc - a * HANDLE_BACKOFF)
        } else {
            let phi = model::nearest_closing(
                a.y.atan2(a.x) + std::f64::consts::FRAC_PI_2,
                model::closing_angle(&m.tcp.rotation),
            );
            // Pitched forward: the fingers' lower front edge leads the hand by `lead`, and
            // the wrist (a 4.5 cm capsule above the hand) stays clear of the handle of the
            // drawer above.
            let rot = model::down_pitched(phi, [a.x, a.y], PUSH_PITCH);
            let lead = TIP * PUSH_PITCH.sin() + FINGER_HALF[0] * PUSH_PITCH.cos();
            let mut e = hc - a * (depth + lead + PUSH_GAP);
            // Finger tips clear of the table and of the cabinet's other parts.
            let part = k + 1;
            let floor = m.gripper_floor_where(
                [e.x, e.y],
                [phi.cos(), phi.sin()],
                0.0,
                |b| !(b.entity == i && b.part == part),
                PUSH_FLOOR_MARGIN,
            );
            e.z = e.z.max(floor);
            (rot, e, e - a * PUSH_BACKOFF)
        };
        tr.emit(|| Event::Drawer {
            phase: self.phase_name(),
            t: self.t,
            q,
            goal,
            handle: hc.into(),
            engage: engage.into(),
            tcp: m.tcp.translation.vector.into(),
        });
        Some(DrawerGrip {
            axis_w,
            a,
            q,
            rot,
            engage,
            pre,
        })
    }

    /// To the point before the handle: the hand turned while high, then in level with it.
    fn drawer_approach(&mut self, m: &Model, j: Joint, g: &DrawerGrip, tr: &mut Trace) -> Out {
        let (rot, pre) = (&g.rot, &g.pre);
        if j.done && self.t == 1 {
            return Out::Done { held: None };
        }
        if self.t == 1 {
            let tcp = m.tcp.translation.vector;
            self.zt = (path_top(m, &tcp, pre, PATH_PAD, &[]) + DRAWER_TRAVEL_CLEARANCE)
                .max(pre.z)
                .max(tcp.z);
        }
        let w = if rot_err(m, rot) > TURN_HIGH_TOL {
            Vector3::new(
                m.tcp.translation.vector.x,
                m.tcp.translation.vector.y,
                self.zt,
            )
        } else {
            travel(m, pre, self.zt)
        };
        if dist(m, pre) < DRAWER_AT_PRE_TOL && rot_err(m, rot) < DRAWER_AT_PRE_TURN_TOL {
            self.go(ArtPhase::Engage);
            return self.step_again(m, j, tr);
        }
        if self.t > APPROACH_TIMEOUT {
            return Out::GiveUp;
        }
        let grip = if self.open {
            grip_for(PULL_OPENING)
        } else {
            CLOSE
        };
        Out::Act(servo(m, &w, rot, grip, APPROACH_SPEED))
    }

    /// Onto the handle: the open fingers around the bar (then close), or the closed
    /// fingers against its front (then push).
    fn drawer_engage(&mut self, m: &Model, j: Joint, g: &DrawerGrip, tr: &mut Trace) -> Out {
        let grip = if self.open {
            grip_for(PULL_OPENING)
        } else {
            CLOSE
        };
        if dist(m, &g.engage) < ENGAGE_TOL || self.t > ENGAGE_TIMEOUT {
            if self.open {
                self.closing = FingersClosing::new(m.gripper);
                self.go(ArtPhase::Close);
            } else {
                self.go(ArtPhase::Move);
            }
            return self.step_again(m, j, tr);
        }
        Out::Act(servo(m, &g.engage, &g.rot, grip, ENGAGE_SPEED))
    }

    /// Close on the bar until the fingers stop.
    fn drawer_close(&mut self, m: &Model, j: Joint, g: &DrawerGrip, tr: &mut Trace) -> Out {
        if self.closing.stopped(m.gripper, self.t) {
            self.go(ArtPhase::Move);
            return self.step_again(m, j, tr);
        }
        Out::Act(servo(m, &g.engage, &g.rot, CLOSE, GRIP_SPEED))
    }

    /// Pull or push the handle along the axis until the joint is at its goal.
    fn drawer_move(&mut self, m: &Model, j: Joint, g: &DrawerGrip, tr: &mut Trace) -> Out {
        if j.done || self.t > DRAWER_MOVE_TIMEOUT {
            self.go(ArtPhase::Release);
            return self.step_again(m, j, tr);
        }
        // The engage point moves with the drawer: aim at where it will be at the goal,
        // pressing a little further when pushing.
        let dq = j.goal - g.q;
        let press = if self.open { 0.0 } else { PUSH_PRESS };
        let target = g.engage + g.axis_w * dq + g.a * press;
        Out::Act(servo(m, &target, &g.rot, CLOSE, MOVE_SPEED))
    }

    /// Open the fingers where the hand is.
    fn drawer_release(&mut self, m: &Model, j: Joint, g: &DrawerGrip, tr: &mut Trace) -> Out {
        if self.t > RELEASE_STEPS {
            self.back_to = m.tcp.translation.vector - g.a * DRAWER_BACK_OFF;
            self.go(ArtPhase::Back);
            return self.step_again(m, j, tr);
        }
        Out::Act(servo(
            m,
            &m.tcp.translation.vector.clone(),
            &g.rot,
            OPEN,
            HOLD_SPEED,
        ))
    }

    /// Back off the handle, away from the cabinet.
    fn drawer_back(&mut self, m: &Model, j: Joint, tr: &mut Trace) -> Out {
        if dist(m, &self.back_to) < BACK_TOL || self.t > DRAWER_BACK_TIMEOUT {
            self.back_to.z += UP_RISE;
            self.go(ArtPhase::Up);
            return self.step_again(m, j, tr);
        }
        Out::Act(servo(m, &self.back_to, &self.rot, OPEN, BACK_SPEED))
    }
}
