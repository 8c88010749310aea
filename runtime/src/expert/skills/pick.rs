//! `pick(object)`: plan a grasp from the collision geometry, go to the pre-grasp point
//! above it (or behind a handle), descend, close until the fingers stop, lift and check
//! that the object rose with the hand; otherwise retry (three times), then give up.

use super::motion::{
    dist, grip_for, path_top, rot_err, servo, travel, FingersClosing, CLOSE, OPEN, TIP,
};
use super::Out;
use crate::expert::grasp::{self, Grasp};
use crate::expert::model::Model;
use crate::expert::trace::{Event, Trace};
use crate::expert::tuning::pick::*;
use crate::sim::geometry::{self, V3};
use nalgebra::Vector3;

#[derive(Clone, Copy, Debug, PartialEq)]
enum PickPhase {
    Plan,
    Approach,
    Descend,
    Close,
    Lift,
    Retry,
}

pub struct Pick {
    obj: String,
    phase: PickPhase,
    t: u32,
    grasp: Option<Grasp>,
    pre: V3,
    zt: f64,
    tries: u32,
    obj_z0: f64,
    /// The fingers closing on the object.
    closing: FingersClosing,
    /// Control steps spent at the pre-grasp point without the hand's turn converging.
    stuck: u32,
    /// Grasp the object's handle with the hand horizontal if it can (the next step slides
    /// it into a cavity).
    pub prefer_handle: bool,
}

impl Pick {
    pub fn new(obj: String) -> Pick {
        Pick {
            obj,
            phase: PickPhase::Plan,
            t: 0,
            grasp: None,
            pre: V3::zeros(),
            zt: 0.0,
            tries: 0,
            obj_z0: 0.0,
            closing: FingersClosing::new(1.0),
            stuck: 0,
            prefer_handle: false,
        }
    }

    fn go(&mut self, p: PickPhase) {
        self.phase = p;
        self.t = 0;
    }

    /// The phase's name, for reports.
    pub fn phase_name(&self) -> &'static str {
        match self.phase {
            PickPhase::Plan => "pick:plan",
            PickPhase::Approach => "pick:approach",
            PickPhase::Descend => "pick:descend",
            PickPhase::Close => "pick:close",
            PickPhase::Lift => "pick:lift",
            PickPhase::Retry => "pick:retry",
        }
    }

    /// How many times the grasp was planned again after a failed one.
    pub fn tries(&self) -> u32 {
        self.tries
    }

    pub fn step(&mut self, m: &Model, tr: &mut Trace) -> Out {
        let Some(i) = m.index(&self.obj) else {
            return Out::GiveUp;
        };
        self.t += 1;
        match self.phase {
            PickPhase::Plan => self.plan(m, i, tr),
            PickPhase::Approach => self.approach(m, tr),
            PickPhase::Descend => self.descend(m, i, tr),
            PickPhase::Close => self.close(m, i, tr),
            PickPhase::Lift => self.lift(m, i, tr),
            PickPhase::Retry => self.retry(m, i, tr),
        }
    }

    /// Plan the grasp, the pre-grasp point and the travel height, then approach.
    fn plan(&mut self, m: &Model, i: usize, tr: &mut Trace) -> Out {
        self.stuck = 0;
        let Some(g) = self.choose_grasp(m, i, tr) else {
            return Out::GiveUp;
        };
        (self.pre, self.zt) = Self::pre_grasp(m, i, &g);
        self.grasp = Some(g);
        self.go(PickPhase::Approach);
        self.step(m, tr)
    }

    /// The grasp of object `i`: its handle's, if one is preferred and the arm reaches it
    /// well, else an ordinary grasp.
    fn choose_grasp(&self, m: &Model, i: usize, tr: &mut Trace) -> Option<Grasp> {
        // A handle grasp only where the arm reaches it well (the hand horizontal
        // low over the table); the last try falls back to the ordinary grasps.
        // Of the two rolls of the hand, the one that keeps the wrist up (its link
        // origins at least 6 cm over the table: the links are 5 cm thick), then
        // the one reached with the joints farther from their limits.
        let cost = |g: &Grasp| {
            let (c, wrist) = m.reach(&geometry::Iso::from_parts(g.pos.into(), g.rotation()));
            c + if wrist < WRIST_MIN_HEIGHT {
                WRIST_LOW_COST
            } else {
                0.0
            }
        };
        let handle = (self.prefer_handle && self.tries < HANDLE_TRIES)
            .then(|| grasp::plan_handle(m, i))
            .flatten()
            .map(|g| {
                let mut h = g;
                h.phi = geometry::wrap(g.phi + std::f64::consts::PI);
                let (cg, ch) = (cost(&g), cost(&h));
                if ch < cg {
                    (h, ch)
                } else {
                    (g, cg)
                }
            })
            .filter(|(g, c)| {
                tr.emit(|| Event::HandleGrasp {
                    pos: g.pos.into(),
                    phi: g.phi,
                    reach_cost: *c,
                });
                *c < HANDLE_MAX_REACH_COST
            })
            .map(|(g, _)| g);
        handle.or_else(|| grasp::plan(m, i))
    }

    /// The pre-grasp point of grasp `g` of object `i`, and the height to travel there at.
    fn pre_grasp(m: &Model, i: usize, g: &Grasp) -> (V3, f64) {
        let tcp = m.tcp.translation.vector;
        match g.approach {
            // Horizontal: down behind the handle, then in along the approach.
            Some(a) => {
                let pre = g.pos - a * HANDLE_BACKOFF;
                let zt = (path_top(m, &tcp, &pre, PATH_PAD, &[]) + TIP + HANDLE_TRAVEL_CLEARANCE)
                    .max(g.pos.z + HANDLE_TRAVEL_MIN_RISE)
                    .max(tcp.z.min(g.pos.z + HANDLE_TRAVEL_KEEP));
                (pre, zt)
            }
            None => {
                let (_, hi) = m.aabb(i);
                let floor = m.gripper_floor(
                    [g.pos.x, g.pos.y],
                    [g.phi.cos(), g.phi.sin()],
                    2.0 * g.open,
                    &[i],
                    PRE_FLOOR_MARGIN,
                );
                let pre_z = (g.pos.z + PRE_GRASP_RISE)
                    .max(hi.z + TIP + PRE_OVER_TOP)
                    .max(floor + PRE_OVER_FLOOR);
                let pre = Vector3::new(g.pos.x, g.pos.y, pre_z);
                let zt = (path_top(m, &tcp, &pre, PATH_PAD, &[]) + TIP + TRAVEL_CLEARANCE)
                    .max(pre_z)
                    .max(tcp.z.min(pre_z + TRAVEL_KEEP));
                (pre, zt)
            }
        }
    }

    /// To the pre-grasp point at the travel height, the hand turned as planned.
    fn approach(&mut self, m: &Model, tr: &mut Trace) -> Out {
        let g = self.grasp.expect("planned");
        tr.emit(|| Event::PickApproach {
            t: self.t,
            kind: g.kind,
            pre: self.pre.into(),
            grasp: g.pos.into(),
            phi: g.phi,
            tcp: m.tcp.translation.vector.into(),
            travel_z: self.zt,
        });
        let q = g.rotation();
        let w = travel(m, &self.pre, self.zt);
        if dist(m, &self.pre) < AT_PRE_TOL && rot_err(m, &q) < AT_PRE_TURN_TOL {
            self.go(PickPhase::Descend);
            return self.step(m, tr);
        }
        // In place but the wrist cannot turn there (joint 7 at its limit): the same
        // grasp with the fingers swapped is half a turn away the other way.
        if dist(m, &self.pre) < AT_PRE_TOL {
            self.stuck += 1;
            if self.stuck == SWAP_AFTER {
                if let Some(g) = self.grasp.as_mut() {
                    g.phi = geometry::wrap(g.phi + std::f64::consts::PI);
                }
            }
        }
        if self.t > APPROACH_TIMEOUT {
            self.go(PickPhase::Retry);
        }
        Out::Act(servo(m, &w, &q, grip_for(g.open), APPROACH_SPEED))
    }

    /// Down to the grasp point, slower for the last 3 cm.
    fn descend(&mut self, m: &Model, i: usize, tr: &mut Trace) -> Out {
        let g = self.grasp.expect("planned");
        tr.emit(|| Event::PickDescend {
            t: self.t,
            grasp: g.pos.into(),
            tcp: m.tcp.translation.vector.into(),
            object: m.poses[i].translation.vector.into(),
            gripper: m.gripper,
        });
        let q = g.rotation();
        if dist(m, &g.pos) < AT_GRASP_TOL || self.t > DESCEND_TIMEOUT {
            self.closing = FingersClosing::new(m.gripper);
            self.go(PickPhase::Close);
            return self.step(m, tr);
        }
        let v = if m.tcp.translation.vector.z - g.pos.z > DESCEND_SLOW_BELOW {
            DESCEND_SPEED
        } else {
            DESCEND_SLOW_SPEED
        };
        Out::Act(servo(m, &g.pos, &q, grip_for(g.open), v))
    }

    /// Close until the fingers stop; nothing between them is a miss (retry).
    fn close(&mut self, m: &Model, i: usize, tr: &mut Trace) -> Out {
        let g = self.grasp.expect("planned");
        let q = g.rotation();
        if self.closing.stopped(m.gripper, self.t) {
            if m.gripper < EMPTY_OPENING {
                self.go(PickPhase::Retry);
                return self.step(m, tr);
            }
            self.obj_z0 = m.poses[i].translation.vector.z;
            self.go(PickPhase::Lift);
            return self.step(m, tr);
        }
        Out::Act(servo(m, &g.pos, &q, CLOSE, CLOSE_SPEED))
    }

    /// Lift; done once risen the lift height with the object following the hand, a retry
    /// if it stays behind or the fingers closed on nothing.
    fn lift(&mut self, m: &Model, i: usize, tr: &mut Trace) -> Out {
        let g = self.grasp.expect("planned");
        let q = g.rotation();
        let top = g.pos + Vector3::new(0.0, 0.0, LIFT_HEIGHT);
        let risen = m.tcp.translation.vector.z - g.pos.z;
        let obj_risen = m.poses[i].translation.vector.z - self.obj_z0;
        if risen > LIFT_CHECK {
            if obj_risen > FOLLOW_RATIO * risen && m.gripper > HOLD_MIN_OPENING {
                if risen > LIFT_HEIGHT - LIFT_TOL {
                    return Out::Done {
                        held: Some(self.obj.clone()),
                    };
                }
            } else {
                self.go(PickPhase::Retry);
                return self.step(m, tr);
            }
        }
        if self.t > LIFT_TIMEOUT {
            self.go(PickPhase::Retry);
            return self.step(m, tr);
        }
        Out::Act(servo(m, &top, &q, CLOSE, LIFT_SPEED))
    }

    /// Open and back up to the pre-grasp height, then plan again (at most three times).
    fn retry(&mut self, m: &Model, i: usize, tr: &mut Trace) -> Out {
        if self.t == 1 {
            tr.emit(|| Event::PickRetry {
                tcp: m.tcp.translation.vector.into(),
                object: m.poses[i].translation.vector.into(),
                gripper: m.gripper,
            });
        }
        let up = Vector3::new(
            m.tcp.translation.vector.x,
            m.tcp.translation.vector.y,
            self.pre.z,
        );
        if self.t > RETRY_MIN_STEPS
            && (m.tcp.translation.vector.z > self.pre.z - RETRY_TOL || self.t > RETRY_TIMEOUT)
        {
            self.tries += 1;
            if self.tries > MAX_RETRIES {
                return Out::GiveUp;
            }
            self.go(PickPhase::Plan);
            return self.step(m, tr);
        }
        let q = m.tcp.rotation;
        Out::Act(servo(m, &up, &q, OPEN, RETRY_SPEED))
    }
}
