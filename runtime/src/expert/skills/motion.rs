//! Motion primitives shared by every skill: the servo toward a TCP pose, the gripper
//! command for a finger opening, distances to a goal, and the up-across-down travel over
//! the obstacles on the way.

use crate::expert::model::Model;
use crate::obs::Action;
use crate::sim::arm::FINGER_TRAVEL;
use crate::sim::geometry::{Quat, V3};
use crate::sim::{MAX_DPOS, MAX_DROT};
use nalgebra::Vector3;

use crate::expert::tuning::motion::*;
pub use crate::expert::tuning::motion::{CLOSE, OPEN, PUSH_PITCH, TIP};

/// Gripper command for a finger opening `s` (m per finger).
pub fn grip_for(s: f64) -> f64 {
    (1.0 - 2.0 * s / FINGER_TRAVEL).clamp(-1.0, 1.0)
}

/// Servo the TCP toward `p` with orientation `q`, at most `vmax` m/s.
pub fn servo(m: &Model, p: &V3, q: &Quat, grip: f64, vmax: f64) -> Action {
    let tcp = m.tcp.translation.vector;
    let e = p - tcp;
    let step = (vmax / crate::sim::CONTROL_HZ).min(MAX_DPOS);
    // Proportional near the goal, capped far from it.
    let mut d = e * SERVO_GAIN;
    if d.norm() > step {
        d *= step / d.norm();
    }
    let r = (q * m.tcp.rotation.inverse()).scaled_axis() * SERVO_TURN_GAIN;
    let rmax = MAX_DROT * SERVO_TURN_CAP;
    let r = if r.norm() > rmax {
        r * (rmax / r.norm())
    } else {
        r
    };
    [
        (d.x / MAX_DPOS) as f32,
        (d.y / MAX_DPOS) as f32,
        (d.z / MAX_DPOS) as f32,
        (r.x / MAX_DROT) as f32,
        (r.y / MAX_DROT) as f32,
        (r.z / MAX_DROT) as f32,
        grip as f32,
    ]
}

pub fn dist(m: &Model, p: &V3) -> f64 {
    (m.tcp.translation.vector - p).norm()
}

pub fn rot_err(m: &Model, q: &Quat) -> f64 {
    (q * m.tcp.rotation.inverse()).angle()
}

/// Highest obstacle along the straight path from `a` to `b` (xy), inflated by `pad`,
/// skipping `skip`.
pub fn path_top(m: &Model, a: &V3, b: &V3, pad: f64, skip: &[usize]) -> f64 {
    let lo = [a.x.min(b.x) - pad, a.y.min(b.y) - pad];
    let hi = [a.x.max(b.x) + pad, a.y.max(b.y) + pad];
    // Sample the segment in short pieces so a diagonal path is not inflated to its box.
    let n = (((b - a).xy().norm()) / PATH_PIECE).ceil().max(1.0) as usize;
    let mut z = m.surface_z;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let p = a + (b - a) * t;
        let l = [p.x - pad, p.y - pad];
        let h = [p.x + pad, p.y + pad];
        let l = [l[0].max(lo[0]), l[1].max(lo[1])];
        let h = [h[0].min(hi[0]), h[1].min(hi[1])];
        z = z.max(m.height_under(l, h, skip));
    }
    z
}

/// The next waypoint toward `goal` travelling at height `zt`: up, across, down.
pub fn travel(m: &Model, goal: &V3, zt: f64) -> V3 {
    let p = m.tcp.translation.vector;
    let dxy = (goal - p).xy().norm();
    if dxy > TRAVEL_NEAR {
        if p.z < zt - TRAVEL_RISE_TOL {
            // Rise first (a little lateral motion is fine once clear).
            return Vector3::new(p.x, p.y, zt);
        }
        return Vector3::new(goal.x, goal.y, zt.max(goal.z));
    }
    *goal
}

/// The fingers closing until they stop: the opening has held still (changed by less than
/// [`FINGERS_STILL`] a step) for [`FINGERS_STILL_STEPS`] steps, after at least
/// [`FINGERS_MIN_STEPS`] (at most [`FINGERS_TIMEOUT`]).
#[derive(Clone, Copy, Debug)]
pub struct FingersClosing {
    /// The opening at the previous step, and for how many steps it has held still.
    last: f64,
    stable: u32,
}

impl FingersClosing {
    /// Closing from opening `gripper`.
    pub fn new(gripper: f64) -> FingersClosing {
        FingersClosing {
            last: gripper,
            stable: 0,
        }
    }

    /// Whether the fingers, at opening `gripper` on step `t` of closing, have stopped (or
    /// closing has timed out).
    pub fn stopped(&mut self, gripper: f64, t: u32) -> bool {
        if (gripper - self.last).abs() < FINGERS_STILL {
            self.stable += 1;
        } else {
            self.stable = 0;
        }
        self.last = gripper;
        (t >= FINGERS_MIN_STEPS && self.stable >= FINGERS_STILL_STEPS) || t > FINGERS_TIMEOUT
    }
}
