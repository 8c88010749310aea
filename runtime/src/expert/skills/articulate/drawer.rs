//! Drawers (slide joints): pull by pinching the handle's bar with a horizontal hand (of
//! its two rolls, the one the arm reaches), push shut by pressing the bar's front with the
//! closed fingers of a hand pitched forward (the wrist clear of the handle above).

use super::{ArtPhase, Articulate};
use crate::expert::model::{self, horizontal_up, Model};
use crate::expert::skills::motion::{
    dist, grip_for, path_top, rot_err, servo, travel, CLOSE, OPEN, PUSH_PITCH, TIP,
};
use crate::expert::skills::Out;
use crate::sim::arm::FINGER_HALF;
use crate::sim::geometry::{self, V3};
use nalgebra::Vector3;

impl Articulate {
    pub(super) fn drawer(&mut self, m: &Model, i: usize, k: usize, goal: f64, done: bool) -> Out {
        let cat = m.entities[i].cat.expect("checked");
        let spec = &cat.joints[k];
        let axis_w =
            m.poses[i].rotation * V3::new(spec.axis[0], spec.axis[1], spec.axis[2]).normalize();
        let a = Vector3::new(axis_w.x, axis_w.y, 0.0).normalize(); // into the cabinet
        let q = m.joints[i][k];
        // The handle: the part's box farthest out (against the axis).
        let handle = m
            .boxes
            .iter()
            .filter(|b| b.entity == i && b.part == k + 1)
            .min_by(|x, y| x.obb.center().dot(&a).total_cmp(&y.obb.center().dot(&a)));
        let Some(h) = handle else { return Out::GiveUp };
        let hc = h.obb.center();
        let depth = h.obb.half_along(&a);
        // Of the two horizontal hands (closing axis up or down), the one the arm reaches.
        if self.phase == ArtPhase::Approach && self.t <= 1 {
            let p = hc - a * 0.09;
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
        // Pull: pinch the bar's middle with a horizontal hand. Push: press the bar's front
        // with the side of the closed fingers, the hand pointing down (a horizontal hand is
        // ~19 cm tall across its fingers and cannot get down to a bottom drawer).
        let (rot, engage, pre) = if self.open {
            let rot = horizontal_up([a.x, a.y], self.up);
            (rot, hc, hc - a * 0.09)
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
            let mut e = hc - a * (depth + lead + 0.004);
            // Finger tips clear of the table and of the cabinet's other parts.
            let part = k + 1;
            let floor = m.gripper_floor_where(
                [e.x, e.y],
                [phi.cos(), phi.sin()],
                0.0,
                |b| !(b.entity == i && b.part == part),
                0.004,
            );
            e.z = e.z.max(floor);
            (rot, e, e - a * 0.04)
        };
        self.rot = rot;
        if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
            eprintln!(
                "drawer {:?} t {} q {q:.3} goal {goal:.3} hc {:.3?} engage {:.3?} tcp {:.3?}",
                self.phase,
                self.t,
                hc.as_slice(),
                engage.as_slice(),
                m.tcp.translation.vector.as_slice()
            );
        }
        match self.phase {
            ArtPhase::Approach => {
                if done && self.t == 1 {
                    return Out::Done { held: None };
                }
                if self.t == 1 {
                    let tcp = m.tcp.translation.vector;
                    self.zt = (path_top(m, &tcp, &pre, 0.05, &[]) + 0.06)
                        .max(pre.z)
                        .max(tcp.z);
                }
                // Turn the hand while high, then come in level with the handle.
                let w = if rot_err(m, &rot) > 0.2 {
                    Vector3::new(
                        m.tcp.translation.vector.x,
                        m.tcp.translation.vector.y,
                        self.zt,
                    )
                } else {
                    travel(m, &pre, self.zt)
                };
                if dist(m, &pre) < 0.01 && rot_err(m, &rot) < 0.05 {
                    self.go(ArtPhase::Engage);
                    return self.step_again(m, i, k, goal, done);
                }
                if self.t > 160 {
                    return Out::GiveUp;
                }
                let g = if self.open { grip_for(0.02) } else { CLOSE };
                Out::Act(servo(m, &w, &rot, g, 0.6))
            }
            ArtPhase::Engage => {
                let g = if self.open { grip_for(0.02) } else { CLOSE };
                if dist(m, &engage) < 0.004 || self.t > 40 {
                    if self.open {
                        self.last_open = m.gripper;
                        self.stable = 0;
                        self.go(ArtPhase::Close);
                    } else {
                        self.go(ArtPhase::Move);
                    }
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(m, &engage, &rot, g, 0.12))
            }
            ArtPhase::Close => {
                if (m.gripper - self.last_open).abs() < 0.0008 {
                    self.stable += 1;
                } else {
                    self.stable = 0;
                }
                self.last_open = m.gripper;
                if (self.t >= 4 && self.stable >= 2) || self.t > 16 {
                    self.go(ArtPhase::Move);
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(m, &engage, &rot, CLOSE, 0.05))
            }
            ArtPhase::Move => {
                if done || self.t > 120 {
                    self.go(ArtPhase::Release);
                    return self.step_again(m, i, k, goal, done);
                }
                // The engage point moves with the drawer: aim at where it will be at the goal,
                // pressing a little further when pushing.
                let dq = goal - q;
                let press = if self.open { 0.0 } else { 0.01 };
                let target = engage + axis_w * dq + a * press;
                Out::Act(servo(m, &target, &rot, CLOSE, 0.1))
            }
            ArtPhase::Release => {
                if self.t > 4 {
                    self.back_to = m.tcp.translation.vector - a * 0.07;
                    self.go(ArtPhase::Back);
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(
                    m,
                    &m.tcp.translation.vector.clone(),
                    &rot,
                    OPEN,
                    0.05,
                ))
            }
            ArtPhase::Back => {
                if dist(m, &self.back_to) < 0.01 || self.t > 25 {
                    self.back_to.z += 0.08;
                    self.go(ArtPhase::Up);
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(m, &self.back_to, &rot, OPEN, 0.2))
            }
            ArtPhase::Up => {
                if dist(m, &self.back_to) < 0.015 || self.t > 25 {
                    return Out::Done { held: None };
                }
                Out::Act(servo(m, &self.back_to, &rot, OPEN, 0.3))
            }
        }
    }
}
