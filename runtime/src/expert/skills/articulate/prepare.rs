//! Preparations before an object goes into a container, run by the expert as extra skills
//! (their failure is not the step's):
//! - [`Articulate::widen_drawer`]: before the hand picks an object that the next step puts
//!   into a drawer (a region on a slide joint) not pulled out as far as it goes, the drawer
//!   is pulled out fully (the room a bowl needs to be lowered in past the drawer above);
//!   not when the drawer would then come over the object to be picked (the wrist could no
//!   longer get down to it). Plain `open` steps stop a margin past the threshold;
//! - [`Articulate::clear_from_under`]: before an `open` of a drawer that the next steps put
//!   an object into, an object the drawer pulled out would come over is moved aside first,
//!   to the nearest free table spot the arm reaches well, clear of the drawer's swept
//!   footprint (with room for the hand beside the object's rim);
//! - [`Articulate::widen_door`]: before an object is slid into a side-entry cavity (a
//!   microwave's), the container's door is swung open most of the way (not onto its stop:
//!   pressed there, a door springs back), so that the arm reaching in passes clear of it.

use super::{drawer_over, joint_target, Articulate};
use crate::expert::model::{self, Model};
use crate::expert::skills::pick::Pick;
use crate::expert::skills::pick_place::PickPlace;
use crate::expert::skills::place::Place;
use crate::expert::skills::side_entry::side_entry;
use crate::expert::trace::{Event, Trace};
use crate::expert::tuning::articulate::*;
use crate::sim::geometry::{self, V3};
use nalgebra::Vector3;
use nsvla_compiler::scene::model::Scene;

impl Articulate {
    /// For a drawer (a slide joint) that `target` names and that is not pulled out as far
    /// as it goes: the skill pulling it out fully, the drawer's entity and joint, and the
    /// joint value it goes to.
    fn full_pull(
        scene: &Scene,
        m: &Model,
        target: &str,
    ) -> Option<(Articulate, usize, usize, f64)> {
        let (i, k) = joint_target(scene, m, target)?;
        if !m.entities[i].cat?.joints[k].is_slide() {
            return None;
        }
        let mut art = Articulate::new(target.to_string(), true, "open");
        art.full = true;
        let (goal, done) = art.goal(m, i, k)?;
        (!done).then_some((art, i, k, goal))
    }

    /// If `target` names a drawer (a region on a slide joint) that is not pulled out as
    /// far as it goes, the skill that pulls it out (run before an object is put in it).
    pub fn widen_drawer(
        scene: &Scene,
        m: &Model,
        target: &str,
        object: &str,
    ) -> Option<Articulate> {
        if m.index(target).is_some() {
            return None;
        }
        let (art, i, k, goal) = Self::full_pull(scene, m, target)?;
        // Not if the drawer pulled out further would come over the object to be picked
        // (the wrist could no longer get down to it).
        if let Some(j) = m.index(object) {
            let (olo, ohi) = m.aabb(j);
            if drawer_over(m, i, k, goal, olo, ohi, 0.0) {
                return None;
            }
        }
        Some(art)
    }

    /// Before drawer `target` is opened for `object` that a later step puts in it: if the
    /// drawer pulled out would come over the object (the hand could then no longer get down
    /// to it), the object moved aside first to a free spot of the table nearby, clear of
    /// the drawer's swept footprint. `None` if there is no need or no such spot.
    pub fn clear_from_under(
        scene: &Scene,
        m: &Model,
        target: &str,
        object: &str,
        tr: &mut Trace,
    ) -> Option<PickPlace> {
        let (_, i, k, goal) = Self::full_pull(scene, m, target)?;
        let j = m.index(object)?;
        let (olo, ohi) = m.aabb(j);
        // Room for the hand beside the object's rim.
        let over = |lo: V3, hi: V3| drawer_over(m, i, k, goal, lo, hi, HAND_ROOM);
        tr.emit(|| Event::ClearFromUnder {
            object: object.to_string(),
            drawer_goal: goal,
            over: over(olo, ohi),
        });
        if !over(olo, ohi) {
            return None;
        }
        let p0 = m.poses[j].translation.vector;
        let (lo_off, hi_off) = (olo - p0, ohi - p0);
        let r = ((ohi - olo).x.max((ohi - olo).y) / 2.0).max(CLEAR_MIN_RADIUS);
        let (tlo, thi) = m.aabb(m.arena);

        // (An arena without collision boxes of its own: the arm's reach decides.)
        let on_table = |p: &V3| {
            (thi - tlo).x <= 0.0
                || (p.x > tlo.x + r + TABLE_EDGE
                    && p.x < thi.x - r - TABLE_EDGE
                    && p.y > tlo.y + r + TABLE_EDGE
                    && p.y < thi.y - r - TABLE_EDGE)
        };
        let mut best: Option<(f64, V3)> = None;
        for step in 1..=RINGS {
            let dist = RING_STEP * step as f64;
            for a in 0..RING_DIRECTIONS {
                let th = a as f64 * std::f64::consts::TAU / RING_DIRECTIONS as f64;
                let p = p0 + Vector3::new(th.cos(), th.sin(), 0.0) * dist;
                if !on_table(&p) || over(p + lo_off, p + hi_off) {
                    continue;
                }
                // Nothing else there, nor under the drawer as it is now.
                let free = m
                    .height_at(
                        &model::disc([p.x, p.y], r + FREE_MARGIN),
                        |b| b.entity != j && !m.entities[b.entity].arena,
                        f64::INFINITY,
                    )
                    .is_none();
                if !free {
                    continue;
                }
                let above = geometry::Iso::from_parts(
                    Vector3::new(p.x, p.y, ohi.z + REACH_ABOVE).into(),
                    m.tcp.rotation,
                );
                let cost = dist + REACH_WEIGHT * m.reach_cost(&above);
                if best.is_none_or(|(c, _)| cost < c) {
                    best = Some((cost, p));
                }
            }
            if best.is_some() {
                break;
            }
        }
        tr.emit(|| Event::ClearSpot {
            object: object.to_string(),
            spot: best.map(|b| b.1.into()),
        });
        let (_, p) = best?;
        let place = Place::at_point(object.to_string(), p);
        Some(PickPlace::new(
            Some(Pick::new(object.to_string())),
            place,
            0,
        ))
    }

    /// Before an object is slid into side-entry region `target` (a microwave's cavity):
    /// its container's door swung open most of the way, so that the arm reaching in
    /// passes clear of it. `None` if there is no door or it is open that far already.
    pub fn widen_door(scene: &Scene, m: &Model, target: &str) -> Option<Articulate> {
        side_entry(scene, m, target)?;
        let r = scene.region(target)?;
        let i = m.index(&r.target)?;
        let cat = m.entities[i].cat?;
        if cat.joints.len() != 1 || cat.joints[0].is_slide() {
            return None;
        }
        let mut art = Articulate::new(r.target.clone(), true, "open");
        art.full = true;
        let (_, done) = art.goal(m, i, 0)?;
        (!done).then_some(art)
    }
}
