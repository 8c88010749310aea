//! The expert's skills: one phase machine per primitive kind, each in its own file, and
//! [`Skill`], the one a plan step runs. A skill's `step` reads the [`Model`] of the current
//! observation and returns what to do now ([`Out`]): an action, done (with what the hand
//! holds), dropped, or give up. Every phase has a timeout.
//!
//! Skills: [`pick`], [`place`], [`pick_place`] (a place of an object not in the hand),
//! [`push`], [`articulate`] (drawers, doors, knobs), [`rotate`]. Shared helpers:
//! [`motion`] (servo, travel), [`target`] (what a target name denotes), [`shape`] (an
//! object's extents), [`side_entry`](mod@side_entry) (cavities entered from the side).

pub mod articulate;
pub mod motion;
pub mod pick;
pub mod pick_place;
pub mod place;
pub mod push;
pub mod rotate;
pub mod shape;
pub mod side_entry;
pub mod target;

use super::model::Model;
use super::trace::Trace;
use super::Task;
use crate::obs::Action;
use crate::sim::geometry::V3;
pub use articulate::{joint_target, Articulate};
use nsvla_compiler::scene::model::Scene;
use pick::Pick;
pub use pick_place::PickPlace;
use place::Place;
use push::Push;
use rotate::Rotate;
use side_entry::side_entry;

/// What a skill does this step.
pub enum Out {
    Act(Action),
    Done {
        held: Option<String>,
    },
    /// The held object left the hand before it was released.
    Dropped,
    GiveUp,
}

/// A skill executing one task.
pub enum Skill {
    Pick(Pick),
    Place(Place),
    PickPlace(Box<PickPlace>),
    Push(Push),
    Articulate(Articulate),
    Rotate(Box<Rotate>),
}

/// A pick of `object` for a place into `into` (an inside-place's target): the handle is
/// grasped, the hand horizontal, where that place must enter from the side.
fn pick_for(scene: &Scene, m: &Model, object: String, into: Option<&str>) -> Pick {
    let mut p = Pick::new(object);
    p.prefer_handle = into.is_some_and(|t| side_entry(scene, m, t).is_some());
    p
}

impl Skill {
    /// The skill for `task`; `next` is the plan's following task (a pick looks ahead to
    /// the place it serves).
    pub fn new(
        task: Task,
        scene: &Scene,
        model: &Model,
        held: Option<String>,
        slot: (usize, usize),
        next: Option<&Task>,
    ) -> Skill {
        match task {
            Task::Pick { object } => {
                let into = match next {
                    Some(Task::Place {
                        object: o,
                        target,
                        inside: true,
                    }) if *o == object => Some(target.as_str()),
                    _ => None,
                };
                Skill::Pick(pick_for(scene, model, object, into))
            }
            Task::Place {
                object,
                target,
                inside,
            } => {
                let mut place = Place::new(object.clone(), target, inside);
                place.slot = slot.0;
                place.slots = slot.1;
                if held.as_deref() == Some(object.as_str()) {
                    Skill::Place(place)
                } else {
                    // Not in the hand (an earlier pick failed or the plan omits it): pick first.
                    let pick = pick_for(scene, model, object, place.into_target());
                    Skill::PickPlace(Box::new(PickPlace::new(Some(pick), place, 0)))
                }
            }
            Task::Push { object, target } => Skill::Push(Push::new(object, target)),
            Task::Open { target } => Skill::Articulate(Articulate::new(target, true, "open")),
            Task::Close { target } => Skill::Articulate(Articulate::new(target, false, "close")),
            Task::TurnOn { target } => Skill::Articulate(Articulate::new(target, true, "turnon")),
            Task::TurnOff { target } => {
                Skill::Articulate(Articulate::new(target, false, "turnoff"))
            }
            Task::Rotate { object, left } => {
                let home = model
                    .index(&object)
                    .map(|i| model.poses[i].translation.vector)
                    .unwrap_or_else(V3::zeros);
                Skill::Rotate(Box::new(Rotate::new(object, left, home)))
            }
        }
    }

    /// The active phase's name, for reports.
    pub fn phase_name(&self) -> &'static str {
        match self {
            Skill::Pick(p) => p.phase_name(),
            Skill::Place(p) => p.phase_name(),
            Skill::PickPlace(pp) => pp.phase_name(),
            Skill::Push(p) => p.phase_name(),
            Skill::Articulate(a) => a.phase_name(),
            Skill::Rotate(r) => r.phase_name(),
        }
    }

    pub fn retries(&self) -> u32 {
        match self {
            Skill::Pick(p) => p.tries(),
            Skill::PickPlace(pp) => pp.tries(),
            _ => 0,
        }
    }

    pub fn step(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        // A dropped object is picked up again (a bounded number of times).
        let out = self.step_inner(scene, m, tr);
        if let Out::Dropped = out {
            let (place, drops) = match self {
                Skill::Place(p) => (p.again(), 0),
                Skill::PickPlace(pp) => {
                    let (p, drops) = pp.place();
                    (p.again(), drops)
                }
                _ => return Out::GiveUp,
            };
            if drops >= 2 {
                return Out::GiveUp;
            }
            let pick = pick_for(scene, m, place.object().to_string(), place.into_target());
            *self = Skill::PickPlace(Box::new(PickPlace::new(Some(pick), place, drops + 1)));
            return self.step_inner(scene, m, tr);
        }
        out
    }

    fn step_inner(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        match self {
            Skill::Pick(p) => p.step(m, tr),
            Skill::Place(p) => p.step(scene, m, tr),
            Skill::PickPlace(pp) => pp.step(scene, m, tr),
            Skill::Push(p) => p.step(scene, m, tr),
            Skill::Articulate(a) => a.step(scene, m, tr),
            Skill::Rotate(r) => r.step(scene, m, tr),
        }
    }
}
