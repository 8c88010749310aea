//! A place whose object is not in the hand (an earlier pick failed, the plan omits it, the
//! object was dropped): pick it, then place it.

use super::pick::Pick;
use super::place::Place;
use super::Out;
use crate::expert::model::Model;
use crate::expert::trace::Trace;
use nsvla_compiler::scene::model::Scene;

/// Pick then place (a place whose object is not in the hand).
pub struct PickPlace {
    pick: Option<Pick>,
    place: Place,
    drops: u32,
}

impl PickPlace {
    /// Pick with `pick` (if given), then place with `place`; `drops` counts the re-picks
    /// after the object was dropped so far.
    pub fn new(pick: Option<Pick>, place: Place, drops: u32) -> PickPlace {
        PickPlace { pick, place, drops }
    }

    /// The place, and how often the object was dropped and picked again.
    pub fn place(&self) -> (&Place, u32) {
        (&self.place, self.drops)
    }

    /// The phase's name, for reports.
    pub fn phase_name(&self) -> &'static str {
        match &self.pick {
            Some(p) => p.phase_name(),
            None => self.place.phase_name(),
        }
    }

    /// The pick's retries (0 once it is done).
    pub fn tries(&self) -> u32 {
        self.pick.as_ref().map(|p| p.tries()).unwrap_or(0)
    }

    pub fn step(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        if let Some(p) = &mut self.pick {
            match p.step(m, tr) {
                Out::Done { .. } => self.pick = None,
                other => return other,
            }
        }
        self.place.step(scene, m, tr)
    }
}
