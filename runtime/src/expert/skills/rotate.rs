//! `rotate(object, direction)`: grasp, turn a quarter turn about the vertical, put the
//! object back down where it was.

use super::motion::{servo, CLOSE};
use super::pick::Pick;
use super::place::Place;
use super::Out;
use crate::expert::model::Model;
use crate::expert::trace::Trace;
use crate::expert::tuning::place::{TWIST_SPEED, TWIST_TIMEOUT, TWIST_TOL};
use crate::sim::geometry::{self, V3};
use nalgebra::{UnitQuaternion, Vector3};
use nsvla_compiler::scene::model::Scene;

/// Grasp, turn a quarter turn about the vertical, put back down where it was.
pub struct Rotate {
    object: String,
    left: bool,
    pick: Option<Pick>,
    twist: Option<(u32, f64)>,
    put: Option<Place>,
    home: V3,
}

impl Rotate {
    /// Turn `object` a quarter turn (to the left if `left`) and put it down with its origin
    /// over `home`.
    pub fn new(object: String, left: bool, home: V3) -> Rotate {
        Rotate {
            object: object.clone(),
            left,
            pick: Some(Pick::new(object)),
            twist: None,
            put: None,
            home,
        }
    }

    /// The phase's name, for reports.
    pub fn phase_name(&self) -> &'static str {
        match (&self.pick, &self.twist) {
            (Some(p), _) => p.phase_name(),
            (None, Some(_)) => "rotate:twist",
            _ => self
                .put
                .as_ref()
                .map(Place::phase_name)
                .unwrap_or("rotate:put"),
        }
    }

    pub fn step(&mut self, scene: &Scene, m: &Model, tr: &mut Trace) -> Out {
        if let Some(p) = &mut self.pick {
            match p.step(m, tr) {
                Out::Done { .. } => {
                    self.pick = None;
                    self.twist = Some((0, geometry::yaw_of(&m.tcp.rotation)));
                }
                other => return other,
            }
        }
        if let Some((t, start)) = &mut self.twist {
            *t += 1;
            let want = *start + if self.left { 1.0 } else { -1.0 } * std::f64::consts::FRAC_PI_2;
            let now = geometry::yaw_of(&m.tcp.rotation);
            let err = geometry::wrap(want - now);
            if err.abs() > TWIST_TOL && *t < TWIST_TIMEOUT {
                let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), err) * m.tcp.rotation;
                return Out::Act(servo(
                    m,
                    &m.tcp.translation.vector.clone(),
                    &q,
                    CLOSE,
                    TWIST_SPEED,
                ));
            }
            self.twist = None;
            self.put = Some(Place::at_point(self.object.clone(), self.home));
        }
        match &mut self.put {
            Some(p) => p.step(scene, m, tr),
            None => Out::GiveUp,
        }
    }
}
