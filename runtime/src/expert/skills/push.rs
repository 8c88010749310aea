//! `push_to(object, target)`: push the object along the table with closed fingers, the
//! hand pitched back over it with the finger tips trailing, until it is inside the target
//! region; the push direction bends where the straight one is blocked.
//!
//! The hand is pitched [`PUSH_PITCH`] back over the object, finger tips trailing: the hand
//! and wrist stay off what stands behind the object (a cabinet's front and handles), and
//! the fingers' leaning faces hold a sloped rim down (upright fingers tipped a plate up and
//! over the cream cheese). The push direction turns in 20 degree steps where the pusher's
//! spot behind the object is taken, or a fixture or an object no lighter than the pushed
//! one is in the way (a lighter one is shoved along); it bends back toward the straight
//! line once that is free, and a push that stalls tries another direction.

use super::motion::{dist, path_top, servo, travel, CLOSE, PUSH_PITCH, TIP};
use super::shape::extents_along;
use super::target::resolve_target;
use super::Out;
use crate::expert::model::{self, Model};
use crate::expert::trace::{Event, Trace};
use crate::expert::tuning::push::*;
use crate::sim::arm::FINGER_HALF;
use crate::sim::geometry::{Obb, Quat, V3};
use nalgebra::Vector3;
use nsvla_compiler::scene::model::Scene;

#[derive(Clone, Copy, Debug, PartialEq)]
enum PushPhase {
    Approach,
    Push,
    Retreat,
}

/// What a push step works with: the object, the goal point, the push height, the target
/// region (if the target is one).
struct PushAt {
    i: usize,
    goal: V3,
    push_z: f64,
    region: Option<Obb>,
}

pub struct Push {
    obj: String,
    target: String,
    phase: PushPhase,
    t: u32,
    zt: f64,
    retreat_to: V3,
    /// The push direction's turn from the straight line to the goal (rad): where the
    /// straight push would put the hand into a fixture, the object is pushed at an angle
    /// (re-chosen as it moves, so the path bends toward the goal).
    turn: f64,
    /// Control steps since `turn` was chosen, and where the object was then.
    since_turn: u32,
    turn_from: V3,
}

impl Push {
    pub fn new(obj: String, target: String) -> Push {
        Push {
            obj,
            target,
            phase: PushPhase::Approach,
            t: 0,
            zt: 0.0,
            retreat_to: V3::zeros(),
            turn: 0.0,
            since_turn: 0,
            turn_from: V3::zeros(),
        }
    }

    /// The smallest turn of the push direction (0, ±20°, ... ±80°) whose pusher spot the
    /// closed gripper can reach at the push height without meeting anything but the object,
    /// and along which the object's next 5 cm are clear of other things on the table.
    /// `avoid`: a turn that just stalled (skipped).
    fn choose_turn(m: &Model, i: usize, goal: &V3, push_z: f64, avoid: Option<f64>) -> f64 {
        let (lo, hi) = m.aabb(i);
        let r = AHEAD_RADIUS * ((hi.x - lo.x).min(hi.y - lo.y) / 2.0);
        let o = m.poses[i].translation.vector;
        let mut spot_only = None;
        for k in 0..TURNS {
            let mag = ((k + 1) / 2) as f64 * TURN_STEP_DEG.to_radians();
            let turn = if k % 2 == 1 { mag } else { -mag };
            if avoid.is_some_and(|a| (a - turn).abs() < 1e-6) {
                continue;
            }
            let (p, d, q) = Self::pusher(m, i, goal, push_z, 0.0, turn);
            let phi = model::closing_angle(&q);
            let floor = m.gripper_floor(
                [p.x, p.y],
                [phi.cos(), phi.sin()],
                0.0,
                &[i],
                SPOT_FLOOR_MARGIN,
            );
            if floor > push_z + SPOT_TOL {
                continue;
            }
            spot_only.get_or_insert(turn);
            let ahead = o + d * AHEAD;
            // What blocks the way: fixtures, and objects no lighter than the pushed one
            // (a lighter one is shoved along).
            let mass = |k: usize| {
                m.entities[k]
                    .cat
                    .and_then(|c| c.mass)
                    .unwrap_or(DEFAULT_MASS)
            };
            let own = mass(i);
            let blocked = m
                .height_at(
                    &model::disc([ahead.x, ahead.y], r),
                    |b| {
                        b.entity != i
                            && !m.entities[b.entity].arena
                            && (m.entities[b.entity].fixture || mass(b.entity) >= own)
                    },
                    f64::INFINITY,
                )
                .is_some_and(|z| z > lo.z.max(m.surface_z) + BLOCK_TOL);
            if !blocked {
                return turn;
            }
        }
        spot_only.unwrap_or(0.0)
    }

    /// The pusher's TCP position behind the object for pushing it toward `goal` (the
    /// direction turned by `turn`), and the push direction.
    fn pusher(
        m: &Model,
        i: usize,
        goal: &V3,
        push_z: f64,
        press: f64,
        turn: f64,
    ) -> (V3, V3, Quat) {
        let o = m.poses[i].translation.vector;
        let mut d = (goal - o).xy();
        if d.norm() < 1e-6 {
            d = nalgebra::Vector2::new(1.0, 0.0);
        }
        let d = nalgebra::Rotation2::new(turn) * d;
        let d = Vector3::new(d.x, d.y, 0.0).normalize();
        // Object half extent along d at the push height.
        let ext = (-extents_along(m, i, &d).0.x).max(0.0);
        // The closing axis across the push. The hand pitched back over the object, the
        // finger tips trailing: the hand and wrist then keep off whatever stands behind the
        // object (a cabinet's front and its handles), and the fingers' front faces lean
        // down onto the object's edge, so a sloped rim is held down rather than climbed
        // (upright fingers tipped plates up and over obstacles).
        let phi = d.y.atan2(d.x) + std::f64::consts::FRAC_PI_2;
        let phi = model::nearest_closing(phi, model::closing_angle(&m.tcp.rotation));
        let q = model::down_pitched(phi, [-d.x, -d.y], PUSH_PITCH);
        let p = o - d * (ext + FINGER_HALF[0] + PUSHER_GAP - press);
        (Vector3::new(p.x, p.y, push_z), d, q)
    }

    /// The phase's name, for reports.
    pub fn phase_name(&self) -> &'static str {
        match self.phase {
            PushPhase::Approach => "push:approach",
            PushPhase::Push => "push:push",
            PushPhase::Retreat => "push:retreat",
        }
    }

    pub fn step(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        let Some(i) = m.index(&self.obj) else {
            return Out::GiveUp;
        };
        let Some(tgt) = resolve_target(scene, m, &self.target, false) else {
            return Out::GiveUp;
        };
        self.t += 1;
        let (lo, _) = m.aabb(i);
        let push_z = lo.z.max(m.surface_z) + PUSH_HEIGHT;
        let goal = tgt.point;
        tr.emit(|| Event::Push {
            phase: self.phase_name(),
            t: self.t,
            turn: self.turn,
            object: m.poses[i].translation.vector.into(),
            goal: goal.into(),
            tcp: m.tcp.translation.vector.into(),
            region: tgt.region.map(|b| (b.center().into(), b.half.into())),
        });
        let at = PushAt {
            i,
            goal,
            push_z,
            region: tgt.region,
        };
        match self.phase {
            PushPhase::Approach => self.approach(scene, m, &at, tr),
            PushPhase::Push => self.push(scene, m, &at, tr),
            PushPhase::Retreat => {
                if dist(m, &self.retreat_to) < RETREAT_TOL || self.t > RETREAT_TIMEOUT {
                    return Out::Done { held: None };
                }
                Out::Act(servo(
                    m,
                    &self.retreat_to,
                    &m.tcp.rotation.clone(),
                    CLOSE,
                    RETREAT_SPEED,
                ))
            }
        }
    }

    /// To the pusher spot behind the object (the direction chosen at the first step), at
    /// the travel height, then down.
    fn approach(&mut self, scene: &Scene, m: &Model, at: &PushAt, tr: &mut Trace) -> Out {
        let PushAt {
            i, goal, push_z, ..
        } = *at;
        if self.t == 1 {
            self.turn = Self::choose_turn(m, i, &goal, push_z, None);
        }
        let (p, _, q) = Self::pusher(m, i, &goal, push_z, 0.0, self.turn);
        if self.t == 1 {
            let tcp = m.tcp.translation.vector;
            self.zt = (path_top(m, &tcp, &p, PATH_PAD, &[]) + TIP + TRAVEL_CLEARANCE)
                .max(push_z + TRAVEL_OVER_PUSH);
        }
        if dist(m, &p) < AT_SPOT_TOL || self.t > APPROACH_TIMEOUT {
            self.go(PushPhase::Push);
            return self.step(scene, m, tr);
        }
        let w = travel(m, &p, self.zt);
        Out::Act(servo(m, &w, &q, CLOSE, APPROACH_SPEED))
    }

    /// Push until the object is inside the target: a turned push bends back toward the
    /// straight line once that is free; a push that stalls (the object blocked) tries
    /// another direction; a hand off the line behind the object goes back behind it.
    fn push(&mut self, scene: &Scene, m: &Model, at: &PushAt, tr: &mut Trace) -> Out {
        let PushAt {
            i, goal, push_z, ..
        } = *at;
        let o = m.poses[i].translation.vector;
        let inside = match &at.region {
            Some(b) => {
                let l = b.local(&o);
                l.x.abs() <= b.half.x - INSIDE_MARGIN.min(b.half.x * INSIDE_MARGIN_FRACTION)
                    && l.y.abs() <= b.half.y - INSIDE_MARGIN.min(b.half.y * INSIDE_MARGIN_FRACTION)
            }
            None => (goal - o).xy().norm() < GOAL_TOL,
        };
        if inside || self.t > PUSH_TIMEOUT {
            let p = m.tcp.translation.vector;
            self.retreat_to = Vector3::new(p.x, p.y, p.z + RETREAT_RISE);
            self.go(PushPhase::Retreat);
            return self.step(scene, m, tr);
        }
        self.since_turn += 1;
        if self.since_turn == 1 {
            self.turn_from = o;
        }
        if self.since_turn > STALL_STEPS && (o - self.turn_from).xy().norm() < STALL_DIST {
            self.turn = Self::choose_turn(m, i, &goal, push_z, Some(self.turn));
            self.since_turn = 0;
        } else if self.turn != 0.0
            && self.since_turn > STRAIGHTEN_AFTER
            && self.since_turn.is_multiple_of(STRAIGHTEN_EVERY)
        {
            let t = Self::choose_turn(m, i, &goal, push_z, None);
            if t.abs() < self.turn.abs() {
                self.turn = t;
                self.since_turn = 0;
            }
        }
        let (p, d, q) = Self::pusher(m, i, &goal, push_z, PRESS, self.turn);
        // Re-position behind the object if it drifted sideways (from above when
        // far off, so as not to drag it along).
        let tcp = m.tcp.translation.vector;
        let lateral = (tcp - p) - d * (tcp - p).dot(&d);
        let target = if lateral.norm() > LATERAL_TOL {
            Self::pusher(m, i, &goal, push_z, 0.0, self.turn).0 - d * REPOSITION_BACK
        } else {
            p
        };
        Out::Act(servo(m, &target, &q, CLOSE, PUSH_SPEED))
    }

    fn go(&mut self, p: PushPhase) {
        self.phase = p;
        self.t = 0;
    }
}
