//! `open` / `close` / `turn_on` / `turn_off(target)`: move the joint a target names past
//! its catalog threshold. Drawers (slide joints, [`drawer`]) are pinched at the handle with
//! a horizontal hand and pulled, or pushed shut with a forward-pitched hand; hinges (doors,
//! knobs, [`hinge`]) are pushed along the hinge arc at a lever point. The preparations
//! that widen a drawer or door before an object goes in are in [`prepare`].

mod drawer;
mod hinge;
mod prepare;

use super::motion::FingersClosing;
use super::Out;
use crate::expert::model::Model;
use crate::expert::trace::Trace;
use crate::expert::tuning::articulate::*;
use crate::sim::catalog::Threshold;
use crate::sim::geometry::{Quat, V3};
use nsvla_compiler::scene::model::Scene;

/// Which joint of which entity a target name denotes, and the thresholds.
pub fn joint_target(scene: &Scene, m: &Model, name: &str) -> Option<(usize, usize)> {
    if let Some(i) = m.index(name) {
        let cat = m.entities[i].cat?;
        return if cat.joints.is_empty() {
            None
        } else {
            Some((i, 0))
        };
    }
    let r = scene.region(name)?;
    let i = m.index(&r.target)?;
    let cat = m.entities[i].cat?;
    let j = cat.sites.get(&r.local)?.joint.as_deref()?;
    Some((i, cat.joint_index(j)?))
}

/// Whether drawer `k` of entity `i`, moved to joint value `goal`, has a box over the
/// footprint `lo..hi` (widened by `margin`) and above its bottom.
fn drawer_over(m: &Model, i: usize, k: usize, goal: f64, lo: V3, hi: V3, margin: f64) -> bool {
    let Some(spec) = m.entities[i].cat.and_then(|c| c.joints.get(k)) else {
        return false;
    };
    let axis = m.poses[i].rotation * V3::new(spec.axis[0], spec.axis[1], spec.axis[2]);
    let shift = axis * (goal - m.joints[i][k]);
    m.boxes
        .iter()
        .filter(|b| b.entity == i && b.part == k + 1)
        .any(|b| {
            let (bl, bh) = (b.lo + shift, b.hi + shift);
            bl.x < hi.x + margin
                && bh.x > lo.x - margin
                && bl.y < hi.y + margin
                && bh.y > lo.y - margin
                && bl.z > lo.z
        })
}

/// The joint a step works on: joint `k` of entity `i`, the value it goes to, and whether it
/// is there (both fixed when the step starts).
#[derive(Clone, Copy, Debug)]
struct Joint {
    i: usize,
    k: usize,
    goal: f64,
    done: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum ArtPhase {
    Approach,
    Engage,
    Close,
    Move,
    Release,
    Back,
    Up,
}

/// Drawers (slide joints): pinch the handle with a horizontal hand and pull, or push the
/// handle's front. Hinges (doors, knobs): push a lever point along its arc.
pub struct Articulate {
    target: String,
    /// Move the joint toward its "open"/"on" side (true) or "closed"/"off" side.
    open: bool,
    /// Threshold names ("open"/"close" or "turnon"/"turnoff").
    which: &'static str,
    phase: ArtPhase,
    t: u32,
    zt: f64,
    /// The fingers closing on a drawer's handle.
    closing: FingersClosing,
    back_to: V3,
    rot: Quat,
    /// Which way the closing axis of a horizontal hand points (+1 up, -1 down).
    up: f64,
    /// Open a drawer as far as it goes, not just past the threshold.
    full: bool,
    /// Steps spent over a door's or knob's pre-contact point with the hand not turning
    /// there, and whether the closing axis was flipped half a turn for it (the wrist at
    /// its limit the one way).
    stuck: u32,
    flip: bool,
}

impl Articulate {
    pub fn new(target: String, open: bool, which: &'static str) -> Articulate {
        Articulate {
            target,
            open,
            which,
            phase: ArtPhase::Approach,
            t: 0,
            zt: 0.0,
            closing: FingersClosing::new(1.0),
            back_to: V3::zeros(),
            rot: Quat::identity(),
            up: 1.0,
            full: false,
            stuck: 0,
            flip: false,
        }
    }

    fn go(&mut self, p: ArtPhase) {
        self.phase = p;
        self.t = 0;
    }

    /// The goal joint value and whether the joint is already past it.
    fn goal(&self, m: &Model, i: usize, k: usize) -> Option<(f64, bool)> {
        let cat = m.entities[i].cat?;
        let t: Threshold = cat.threshold(self.which)?;
        let q = m.joints[i].get(k).copied()?;
        let [lo, hi] = cat.joints[k].range;
        // A drawer to be widened is opened as far as it goes (the room a bowl needs to be
        // lowered in past the drawer above); everything else a margin past the threshold,
        // inside the joint range.
        // A door to be widened goes most of the way to its stop (pressed onto the stop, a
        // door springs back).
        let full = self.full && self.open;
        let stop = if cat.joints[k].is_slide() {
            FULL_STOP_SLIDE
        } else {
            FULL_STOP_HINGE
        };
        let goal = match t {
            Threshold::Lt(_) | Threshold::Le(_) if full => lo + stop,
            Threshold::Gt(_) | Threshold::Ge(_) if full => hi - stop,
            Threshold::Lt(v) | Threshold::Le(v) => {
                (v - PAST_THRESHOLD * (v - lo).abs().max(MIN_RANGE)).max(lo + RANGE_MARGIN)
            }
            Threshold::Gt(v) | Threshold::Ge(v) => {
                (v + PAST_THRESHOLD * (hi - v).abs().max(MIN_RANGE)).min(hi - RANGE_MARGIN)
            }
        };
        let slack = if cat.joints[k].is_slide() {
            FULL_SLACK_SLIDE
        } else {
            FULL_SLACK_HINGE
        };
        let done = match t {
            Threshold::Lt(_) | Threshold::Le(_) if full => q <= goal + slack,
            Threshold::Gt(_) | Threshold::Ge(_) if full => q >= goal - slack,
            Threshold::Lt(_) | Threshold::Le(_) => q <= goal + 0.5 * (t.value() - goal),
            Threshold::Gt(_) | Threshold::Ge(_) => q >= goal - 0.5 * (goal - t.value()),
        };
        Some((goal, done && t.holds(q)))
    }

    /// Whether the joint that `target` names is past this skill's threshold now.
    pub fn holds_now(&self, scene: &Scene, m: &Model) -> Option<bool> {
        let (i, k) = joint_target(scene, m, &self.target)?;
        let t = m.entities[i].cat?.threshold(self.which)?;
        Some(t.holds(*m.joints[i].get(k)?))
    }
}

impl Articulate {
    /// The phase's name, for reports.
    pub fn phase_name(&self) -> &'static str {
        match self.phase {
            ArtPhase::Approach => "articulate:approach",
            ArtPhase::Engage => "articulate:engage",
            ArtPhase::Close => "articulate:grip",
            ArtPhase::Move => "articulate:move",
            ArtPhase::Release => "articulate:release",
            ArtPhase::Back => "articulate:back",
            ArtPhase::Up => "articulate:up",
        }
    }

    pub fn step(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        let Some((i, k)) = joint_target(scene, m, &self.target) else {
            return Out::GiveUp;
        };
        if m.entities[i].cat.is_none() {
            return Out::GiveUp;
        }
        let Some((goal, done)) = self.goal(m, i, k) else {
            return Out::GiveUp;
        };
        self.step_again(m, Joint { i, k, goal, done }, tr)
    }

    /// The step of the current phase for joint `j` (again after a phase change: the
    /// geometry is recomputed, the goal is not).
    fn step_again(&mut self, m: &Model, j: Joint, tr: &mut Trace) -> Out {
        self.t += 1;
        let cat = m.entities[j.i].cat.expect("checked");
        if cat.joints[j.k].is_slide() {
            self.drawer(m, j, tr)
        } else {
            self.hinge(m, j, tr)
        }
    }
}
