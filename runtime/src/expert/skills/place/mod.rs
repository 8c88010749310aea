//! `place_on` / `place_in` / `place_rel(object, target)` with the object in the hand:
//! plan the release pose (turning the object to fit a narrow region, the hand to get lower
//! into a container), lift to a safe height, carry, lower until the object is about 1 cm
//! over its support (or, into a container, as low as the gripper clears its walls), open
//! gently, retreat. A drop on the way is reported ([`Out::Dropped`]) for a re-pick.
//!
//! Lowering into a container uses exact hand and finger footprints
//! (`Model::gripper_floor_exact`: separating axes against the boxes' projections) and tries
//! the hand turned in 15 degree steps (a quarter turn may let it go lower: the hand is
//! long across its fingers); the last 2 cm go slowly, and the object is released as soon
//! as its lowest point is on the support (pressing on pushes a thin-walled bowl through a
//! thin drawer floor). Into a side-entry region the plan is [`side`]'s.

mod side;
mod spots;

use super::motion::{dist, path_top, rot_err, servo, CLOSE, OPEN};
use super::shape::{bottom_radius, fits_rotated, footprint, turned_extent};
use super::side_entry::{side_entry, SideEntry};
use super::target::{resolve_target, Target};
use super::Out;
use crate::expert::model::{self, Model};
use crate::expert::trace::{Event, Trace};
use crate::expert::tuning::place::*;
use crate::sim::geometry::{self, Obb, Quat, V3};
use nalgebra::{UnitQuaternion, Vector3};
use nsvla_compiler::scene::model::Scene;
use spots::{open_point, slot_point};

#[derive(Clone, Copy, Debug, PartialEq)]
enum PlacePhase {
    Plan,
    Lift,
    Carry,
    Lower,
    /// Side entry: in along the floor of the cavity.
    Slide,
    Release,
    Retreat,
}

pub struct Place {
    obj: String,
    target: String,
    inside: bool,
    phase: PlacePhase,
    t: u32,
    /// TCP goal over the target and the release height.
    goal: V3,
    rot: Quat,
    zt: f64,
    /// The hand's last height while lowering, or its last position along the way in
    /// while sliding into a cavity; `stall` counts the steps it did not progress.
    last_z: f64,
    last_s: f64,
    stall: u32,
    retreat_to: V3,
    /// Put the object's origin over this point on whatever is below (instead of a target).
    fixed: Option<V3>,
    /// The point the object's origin should end over.
    point: V3,
    /// The object's offset from the TCP when the place started (to notice drops).
    grip_offset: V3,
    /// Height of the surface the object is put down on.
    support: f64,
    /// This is the `slot`-th of `slots` objects the plan puts on the same target.
    pub slot: usize,
    pub slots: usize,
    /// Into a side-entry region: where the hand goes down in front of the opening (the
    /// object outside), and whether it has backed out there again after the release.
    side: Option<(SideEntry, V3)>,
    backed: bool,
}

impl Place {
    pub fn new(obj: String, target: String, inside: bool) -> Place {
        Place {
            obj,
            target,
            inside,
            phase: PlacePhase::Plan,
            t: 0,
            goal: V3::zeros(),
            rot: Quat::identity(),
            zt: 0.0,
            last_z: 0.0,
            last_s: 0.0,
            stall: 0,
            retreat_to: V3::zeros(),
            fixed: None,
            point: V3::zeros(),
            grip_offset: V3::zeros(),
            support: f64::NEG_INFINITY,
            slot: 0,
            slots: 1,
            side: None,
            backed: false,
        }
    }

    /// A place of `obj` with its origin over `p` on whatever is below (no target name).
    pub fn at_point(obj: String, p: V3) -> Place {
        let mut place = Place::new(obj, String::new(), false);
        place.fixed = Some(p);
        place
    }

    /// The same place, planned afresh (after the object was dropped and is picked again).
    pub fn again(&self) -> Place {
        let mut place = Place::new(self.obj.clone(), self.target.clone(), self.inside);
        place.slot = self.slot;
        place.slots = self.slots;
        place
    }

    /// The object placed.
    pub fn object(&self) -> &str {
        &self.obj
    }

    /// The target of an inside-place (`None` for a place onto something).
    pub fn into_target(&self) -> Option<&str> {
        self.inside.then_some(self.target.as_str())
    }

    /// The phase's name, for reports.
    pub fn phase_name(&self) -> &'static str {
        match self.phase {
            PlacePhase::Plan => "place:plan",
            PlacePhase::Lift => "place:lift",
            PlacePhase::Carry => "place:carry",
            PlacePhase::Lower => "place:lower",
            PlacePhase::Slide => "place:slide",
            PlacePhase::Release => "place:release",
            PlacePhase::Retreat => "place:retreat",
        }
    }

    fn go(&mut self, p: PlacePhase) {
        self.phase = p;
        self.t = 0;
    }

    /// Plan the release: where the TCP goes (over the target point, at the release height),
    /// the hand's orientation there, the travel height and the retreat point.
    fn plan(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Option<()> {
        let i = m.index(&self.obj)?;
        let tgt = match self.fixed {
            Some(p) => Target {
                point: p,
                region: None,
                parent: m.arena,
                on_object: false,
                moving: false,
            },
            None => resolve_target(scene, m, &self.target, self.inside)?,
        };
        // A hand held horizontally (a handle grasp) slides the object into a cavity.
        if self.inside && !tgt.moving && (m.tcp.rotation * Vector3::z()).z.abs() < HORIZONTAL_HAND {
            if let Some(se) = side_entry(scene, m, &self.target) {
                return self.plan_side(m, i, &tgt, se, tr);
            }
        }
        let tcp = m.tcp;
        let tp = tcp.translation.vector;
        let obj_pose = m.poses[i];
        self.grip_offset = obj_pose.translation.vector - tp;
        let (hlo, hhi) = m.aabb(i);
        let o_after = obj_pose.translation.vector;
        let mut tgt = tgt;
        if let (Some(b), false) = (&tgt.region, tgt.on_object) {
            tgt.point = slot_point(m, i, b, self.slot, self.slots);
            if self.inside {
                let foot = (hlo - o_after, hhi - o_after);
                tgt.point = open_point(m, i, b, tgt.point, foot, tr);
            }
        }
        // Orientation: keep the grasp, but turn the object to fit a narrow region.
        let mut rot = tcp.rotation;
        if let (Some(b), false) = (&tgt.region, tgt.on_object) {
            rot = Self::turn_to_fit(m, i, b, rot);
        }
        if let (true, Some(b)) = (self.inside, tgt.region.as_ref()) {
            rot = self.turn_to_lower(m, i, &tgt.point, b, rot);
        }
        // The object's lowest point below the TCP once the hand is turned as planned.
        let hang = turned_extent(m, i, &tp, &(rot * tcp.rotation.inverse()))
            .0
            .z
            - tp.z;
        let support = self.support_height(m, i, &tgt);
        self.support = support;
        let mut release = support + RELEASE_HEIGHT - hang;
        // The gripper must clear everything else at the goal (container walls, neighbours).
        let (xy, floor) = self.goal_for(m, i, &tgt.point, &rot);
        // Only the hand and finger boxes above the support count, so take the floor only
        // when it is above the support-based height.
        release = release.max(floor);
        self.goal = Vector3::new(xy.x, xy.y, release);
        tr.emit(|| Event::PlacePlan {
            point: tgt.point.into(),
            goal: self.goal.into(),
            support,
            floor,
            hang,
            phi: model::closing_angle(&rot),
        });
        self.point = tgt.point;
        self.rot = rot;
        self.zt = (path_top(m, &tp, &self.goal, PATH_PAD, &[i]) - hang + TRAVEL_CLEARANCE)
            .max(release + TRAVEL_OVER_RELEASE)
            .max(tp.z);
        self.retreat_to = self.goal + Vector3::new(0.0, 0.0, RETREAT_RISE);
        Some(())
    }

    /// The hand orientation `rot` turned about the vertical so that object `i` fits region
    /// box `b`: of the object yaws aligned with the box, the fitting one nearest the
    /// current yaw (`rot` if the object fits as it is, or in no aligned yaw).
    fn turn_to_fit(m: &Model, i: usize, b: &Obb, rot: Quat) -> Quat {
        let oyaw = geometry::yaw_of(&m.poses[i].rotation);
        let (ex, ey) = footprint(m, i, oyaw);
        let byaw = geometry::yaw_of(&b.pose.rotation);
        let (bx, by) = (b.half.x, b.half.y);
        let fits = |ox: f64, oy: f64| ox / 2.0 <= bx + FIT_SLACK && oy / 2.0 <= by + FIT_SLACK;
        if fits_rotated(ex, ey, oyaw, byaw, bx, by) {
            return rot;
        }
        let mut best: Option<(f64, f64)> = None;
        for k in 0..4 {
            let want = byaw + k as f64 * std::f64::consts::FRAC_PI_2;
            let d = geometry::wrap(want - oyaw);
            let (wx, wy) = if k % 2 == 0 { (ex, ey) } else { (ey, ex) };
            if fits(wx, wy) && best.is_none_or(|(bd, _)| d.abs() < bd.abs()) {
                best = Some((d, want));
            }
        }
        match best {
            Some((d, _)) => UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d) * rot,
            None => rot,
        }
    }

    /// Into a container, a quarter turn of the hand may let it go lower (the hand is long
    /// across its fingers: parallel to a cabinet's front it clears it, across it not): of
    /// the turns of `rot` in 15 degree steps up to a quarter turn either way, the smallest
    /// first, the one with the lowest gripper floor over `point` (a turn must buy at least
    /// 5 mm), keeping object `i` within region box `b`.
    fn turn_to_lower(&self, m: &Model, i: usize, point: &V3, b: &Obb, rot: Quat) -> Quat {
        let oyaw = geometry::yaw_of(&m.poses[i].rotation);
        let (ex, ey) = footprint(m, i, oyaw);
        let round = (ex - ey).abs() < ROUND_TOL;
        let (_, f0) = self.goal_for(m, i, point, &rot);
        let mut best = (f0, rot);
        let turns: Vec<f64> = (1..=HAND_TURN_DIVISIONS)
            .flat_map(|k| {
                let a = k as f64 * std::f64::consts::FRAC_PI_2 / HAND_TURN_DIVISIONS as f64;
                [a, -a]
            })
            .collect();
        for turn in turns {
            let fits = round
                || fits_rotated(
                    ex,
                    ey,
                    oyaw + turn,
                    geometry::yaw_of(&b.pose.rotation),
                    b.half.x,
                    b.half.y,
                );
            let cand = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn) * rot;
            let (_, f) = self.goal_for(m, i, point, &cand);
            if fits && f < best.0 - HAND_TURN_GAIN {
                best = (f, cand);
            }
        }
        best.1
    }

    /// Where the TCP goes (xy) so that object `i`'s origin ends over `point`, for a hand
    /// orientation `rot`; and the lowest the gripper gets there.
    fn goal_for(&self, m: &Model, i: usize, point: &V3, rot: &Quat) -> (V3, f64) {
        let tp = m.tcp.translation.vector;
        let d_rot = rot * m.tcp.rotation.inverse();
        let off = d_rot * (m.poses[i].translation.vector - tp); // object origin relative to TCP, after the turn
        let xy = point - off;
        let phi = model::closing_angle(rot);
        let closing = [phi.cos(), phi.sin()];
        let floor = if self.inside {
            // Into a container the hand goes down between fixtures: exact footprints.
            m.gripper_floor_exact([xy.x, xy.y], closing, m.gripper, &[i], FLOOR_MARGIN)
        } else {
            m.gripper_floor([xy.x, xy.y], closing, m.gripper, &[i], FLOOR_MARGIN)
        };
        (xy, floor)
    }

    /// The height of the support under object `i`'s footprint (its bottom part) at the
    /// target point: the object stacked on, what stands on the table there, or the
    /// region's own floor.
    fn support_height(&self, m: &Model, i: usize, tgt: &Target) -> f64 {
        let foot = bottom_radius(m, i);
        let r = foot.max(MIN_FOOT_RADIUS);
        let p = tgt.point;
        let below = match &tgt.region {
            Some(b) if self.inside => b.center().z + b.aabb_half().z,
            _ => f64::INFINITY,
        };
        if tgt.on_object {
            m.support_top(tgt.parent, [p.x, p.y], r, f64::INFINITY)
                .unwrap_or(m.surface_z)
        } else if m.entities[tgt.parent].arena {
            m.height_at(
                &model::disc([p.x, p.y], r),
                |b| b.entity != i,
                f64::INFINITY,
            )
            .unwrap_or(m.surface_z)
            .max(m.surface_z)
        } else {
            m.support_top(tgt.parent, [p.x, p.y], r, below)
                .unwrap_or_else(|| {
                    tgt.region
                        .map(|b| b.center().z - b.aabb_half().z)
                        .unwrap_or(m.surface_z)
                })
        }
    }

    /// Keep the object's origin over the target point as it swings in the grasp (only once
    /// the hand is turned as planned).
    fn track(&mut self, m: &Model) {
        let Some(i) = m.index(&self.obj) else { return };
        if rot_err(m, &self.rot) > TRACK_TURN_TOL {
            return;
        }
        let off = m.poses[i].translation.vector - m.tcp.translation.vector;
        self.goal.x = self.point.x - off.x;
        self.goal.y = self.point.y - off.y;
    }

    /// True if the object no longer moves with the hand.
    fn dropped(&self, m: &Model) -> bool {
        let Some(i) = m.index(&self.obj) else {
            return true;
        };
        let off = m.poses[i].translation.vector - m.tcp.translation.vector;
        m.gripper < DROP_OPENING || (off - self.grip_offset).norm() > DROP_SHIFT
    }

    pub fn step(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        self.t += 1;
        if matches!(self.phase, PlacePhase::Lift | PlacePhase::Carry) && self.dropped(m) {
            return Out::Dropped;
        }
        match self.phase {
            PlacePhase::Plan => {
                if self.plan(scene, m, tr).is_none() {
                    return Out::GiveUp;
                }
                self.go(PlacePhase::Lift);
                self.step(scene, m, tr)
            }
            PlacePhase::Lift => self.lift(scene, m, tr),
            PlacePhase::Carry => self.carry(scene, m, tr),
            PlacePhase::Lower if self.side.is_some() => self.lower_to_opening(scene, m, tr),
            PlacePhase::Slide => self.slide(scene, m, tr),
            PlacePhase::Lower => self.lower(scene, m, tr),
            PlacePhase::Release => self.release(scene, m, tr),
            PlacePhase::Retreat if self.side.is_some() && !self.backed => {
                self.back_out(scene, m, tr)
            }
            PlacePhase::Retreat => self.retreat(m),
        }
    }

    /// Straight up to the travel height.
    fn lift(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        let p = m.tcp.translation.vector;
        let up = Vector3::new(p.x, p.y, self.zt);
        if p.z > self.zt - LIFT_TOL || self.t > LIFT_TIMEOUT {
            self.go(PlacePhase::Carry);
            return self.step(scene, m, tr);
        }
        Out::Act(servo(m, &up, &m.tcp.rotation.clone(), CLOSE, LIFT_SPEED))
    }

    /// Across at the travel height to above the goal (or the side entry's entry point),
    /// turning the hand as planned.
    fn carry(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        let over = match self.side {
            Some((_, entry)) => entry,
            None => {
                self.track(m);
                self.goal
            }
        };
        let above = Vector3::new(over.x, over.y, self.zt);
        if (dist(m, &above) < CARRY_TOL && rot_err(m, &self.rot) < CARRY_TURN_TOL)
            || self.t > CARRY_TIMEOUT
        {
            self.last_z = m.tcp.translation.vector.z;
            self.stall = 0;
            self.go(PlacePhase::Lower);
            return self.step(scene, m, tr);
        }
        Out::Act(servo(m, &above, &self.rot, CLOSE, CARRY_SPEED))
    }

    /// Down to the release height, until there, the object down on its support, or the
    /// hand stalls.
    fn lower(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        self.track(m);
        let z = m.tcp.translation.vector.z;
        if z < self.last_z - LOWER_PROGRESS {
            self.stall = 0;
        } else {
            self.stall += 1;
        }
        self.last_z = z;
        // The object down on its support (sooner than planned: it slipped in the
        // grasp): pressing on would push thin walls through a thin floor.
        let landed = m
            .index(&self.obj)
            .is_some_and(|i| m.aabb(i).0.z <= self.support + LANDED_TOL);
        if dist(m, &self.goal) < AT_GOAL_TOL
            || landed
            || (self.stall >= LOWER_STALL_STEPS && self.t > LOWER_MIN_STEPS)
            || self.t > LOWER_TIMEOUT
        {
            self.go(PlacePhase::Release);
            return self.step(scene, m, tr);
        }
        // The last centimetres into a container slowly: a thin-walled object pressed
        // onto a thin floor by the moving hand can be pushed through it.
        let v = if z - self.goal.z > LOWER_FAST_ABOVE {
            LOWER_FAST_SPEED
        } else if self.inside && z - self.goal.z < LOWER_SLOW_BELOW {
            LOWER_SLOW_SPEED
        } else {
            LOWER_SPEED
        };
        Out::Act(servo(m, &self.goal, &self.rot, CLOSE, v))
    }

    /// Open gently, holding still.
    fn release(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        let p = m.tcp.translation.vector;
        if self.t > RELEASE_STEPS {
            self.retreat_to = Vector3::new(p.x, p.y, p.z + RETREAT_RISE);
            self.go(PlacePhase::Retreat);
            return self.step(scene, m, tr);
        }
        // Open gently: a snap open kicks light objects.
        let g = (CLOSE - RELEASE_RATE * self.t as f64).max(OPEN);
        Out::Act(servo(m, &p, &self.rot, g, HOLD_SPEED))
    }

    /// Up to the retreat point (after a side entry, with the hand turned down again).
    fn retreat(&mut self, m: &Model) -> Out {
        let turned = self.side.is_none() || rot_err(m, &self.rot) < RETREAT_TURN_TOL;
        let limit = if self.side.is_some() {
            SIDE_RETREAT_TIMEOUT
        } else {
            RETREAT_TIMEOUT
        };
        if (dist(m, &self.retreat_to) < RETREAT_TOL && turned) || self.t > limit {
            return Out::Done { held: None };
        }
        Out::Act(servo(m, &self.retreat_to, &self.rot, OPEN, RETREAT_SPEED))
    }
}
