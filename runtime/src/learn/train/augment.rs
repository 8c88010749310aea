//! Consistent layout augmentation: a training row seen again with the whole scene moved
//! rigidly on the table.
//!
//! One draw per (episode, control step, copy) gives a horizontal offset (uniform in
//! `±shift` m on x and y) and a turn about the vertical axis through the hand (uniform in
//! `±yaw` rad). It moves every world-frame position the encoder sees (the hand, every
//! object and fixture, so also the regions, which are given by their owner's pose) and
//! turns every world-frame orientation (the hand's, each entity's). What is relative to the
//! hand (`rel_pos`, `rel_quat`) and articulation values do not change under a rigid motion
//! of the world, and neither does gravity. The actions are world-frame deltas: a translation
//! leaves them unchanged, a turn turns the position delta and the axis-angle rotation delta
//! with it (the gripper command stays). The arm's joint angles are **not** consistent under
//! this (the base does not move): train with `arch.proprio = "hand"`, which does not read
//! them ([`TrainConfig::validate`] refuses the combination otherwise).
//!
//! Copy 0 is the row itself; copies `1..copies` are drawn from a ChaCha8 stream seeded by the
//! run's seed, the episode's block key, the step and the copy: the same run gives the same
//! rows.

use crate::obs::{Action, Observation};
use crate::policy::encode::canonical_quat;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The augmentation settings (`augment` in the training config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AugmentConfig {
    /// Rows per selected control step, the original included (1: no augmentation).
    pub copies: usize,
    /// Half-width of the uniform horizontal offset, metres.
    pub shift: f64,
    /// Half-width of the uniform turn about the vertical axis, radians.
    pub yaw: f64,
}

impl Default for AugmentConfig {
    fn default() -> Self {
        AugmentConfig {
            copies: 1,
            shift: 0.0,
            yaw: 0.0,
        }
    }
}

impl AugmentConfig {
    /// Whether the settings change any row (the default does not).
    pub fn is_off(&self) -> bool {
        self.copies <= 1 || (self.shift == 0.0 && self.yaw == 0.0)
    }
}

/// Successive draws, uniform in `±half` (0 when `half` is 0), from a ChaCha8 stream seeded by
/// `mix`.
pub(super) fn uniform_draws(mix: u64) -> impl FnMut(f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(mix);
    move |half: f64| {
        if half > 0.0 {
            rng.random_range(-half..half)
        } else {
            0.0
        }
    }
}

/// One rigid motion of the scene about the vertical axis through `pivot`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayoutMotion {
    pub offset: [f64; 2],
    pub yaw: f64,
    pub pivot: [f64; 3],
}

impl LayoutMotion {
    /// The draw of `copy` for control step `t` of the episode with block key `key`
    /// (`None` for copy 0, the row itself).
    pub fn draw(
        cfg: &AugmentConfig,
        seed: u64,
        key: u64,
        t: usize,
        copy: usize,
        pivot: [f32; 3],
    ) -> Option<LayoutMotion> {
        if copy == 0 {
            return None;
        }
        let mix = seed
            ^ key.rotate_left(17)
            ^ (t as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (copy as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
            ^ 0xa06_0e47;
        let mut u = uniform_draws(mix);
        let offset = [u(cfg.shift), u(cfg.shift)];
        let yaw = u(cfg.yaw);
        Some(LayoutMotion {
            offset,
            yaw,
            pivot: pivot.map(|v| v as f64),
        })
    }

    fn turn(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw)
    }

    fn point(&self, p: [f32; 3]) -> [f32; 3] {
        let c = Vector3::from(self.pivot);
        let v = Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64) - c;
        let w = self.turn() * v + c;
        [
            (w.x + self.offset[0]) as f32,
            (w.y + self.offset[1]) as f32,
            w.z as f32,
        ]
    }

    fn orientation(&self, q: [f32; 4]) -> [f32; 4] {
        let q = Quaternion::new(q[3] as f64, q[0] as f64, q[1] as f64, q[2] as f64);
        if q.norm() < 1e-9 {
            return [0.0, 0.0, 0.0, 0.0];
        }
        let r = (self.turn() * UnitQuaternion::from_quaternion(q)).into_inner();
        canonical_quat([r.i as f32, r.j as f32, r.k as f32, r.w as f32])
    }

    fn vector(&self, v: [f32; 3]) -> [f32; 3] {
        let w = self.turn() * Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64);
        [w.x as f32, w.y as f32, w.z as f32]
    }

    /// The observation of the moved scene (joint angles unchanged, see the module notes).
    pub fn observation(&self, obs: &Observation) -> Observation {
        let mut o = obs.clone();
        o.proprio.ee_pos = self.point(obs.proprio.ee_pos);
        o.proprio.ee_quat = self.orientation(obs.proprio.ee_quat);
        for e in &mut o.objects {
            e.pos = self.point(e.pos);
            e.quat = self.orientation(e.quat);
        }
        o
    }

    /// The action that does in the moved scene what `a` does in the original one.
    pub fn action(&self, a: &Action) -> Action {
        let mut out = *a;
        out[..3].copy_from_slice(&self.vector([a[0], a[1], a[2]]));
        out[3..6].copy_from_slice(&self.vector([a[3], a[4], a[5]]));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obs::{ObjectObs, Proprio};

    fn obs() -> Observation {
        Observation {
            proprio: Proprio {
                ee_pos: [0.1, 0.0, 1.1],
                ee_quat: [1.0, 0.0, 0.0, 0.0],
                joints: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7],
                ..Default::default()
            },
            objects: vec![ObjectObs {
                name: "akita_black_bowl_1".into(),
                pos: [0.3, 0.2, 0.9],
                quat: [0.0, 0.0, 0.0, 1.0],
                rel_pos: [0.2, 0.2, -0.2],
                ..Default::default()
            }],
            ..Default::default()
        }
    }

    #[test]
    fn copy_zero_is_the_row_itself_and_draws_are_seeded() {
        let cfg = AugmentConfig {
            copies: 3,
            shift: 0.1,
            yaw: 0.5,
        };
        assert_eq!(LayoutMotion::draw(&cfg, 0, 7, 3, 0, [0.0; 3]), None);
        let a = LayoutMotion::draw(&cfg, 0, 7, 3, 1, [0.0; 3]).unwrap();
        assert_eq!(Some(a), LayoutMotion::draw(&cfg, 0, 7, 3, 1, [0.0; 3]));
        assert_ne!(Some(a), LayoutMotion::draw(&cfg, 0, 7, 3, 2, [0.0; 3]));
        assert_ne!(Some(a), LayoutMotion::draw(&cfg, 1, 7, 3, 1, [0.0; 3]));
        assert!(a.offset.iter().all(|v| v.abs() < 0.1) && a.yaw.abs() < 0.5);
    }

    #[test]
    fn a_translation_moves_positions_and_leaves_relative_state_and_actions_alone() {
        let m = LayoutMotion {
            offset: [0.05, -0.02],
            yaw: 0.0,
            pivot: [0.1, 0.0, 1.1],
        };
        let o = m.observation(&obs());
        assert!((o.proprio.ee_pos[0] - 0.15).abs() < 1e-6);
        assert!((o.objects[0].pos[1] - 0.18).abs() < 1e-6);
        assert_eq!(o.objects[0].pos[2], 0.9);
        assert_eq!(o.objects[0].rel_pos, obs().objects[0].rel_pos);
        assert_eq!(o.proprio.joints, obs().proprio.joints);
        let a = [0.1, 0.2, 0.3, 0.01, 0.02, 0.03, 1.0];
        assert_eq!(m.action(&a), a);
    }

    #[test]
    fn a_turn_keeps_the_hand_to_object_offset_in_the_hand_frame() {
        let m = LayoutMotion {
            offset: [0.0, 0.0],
            yaw: std::f64::consts::FRAC_PI_2,
            pivot: [0.1, 0.0, 1.1],
        };
        let (o0, o1) = (obs(), m.observation(&obs()));
        let q = |q: [f32; 4]| {
            UnitQuaternion::from_quaternion(Quaternion::new(
                q[3] as f64,
                q[0] as f64,
                q[1] as f64,
                q[2] as f64,
            ))
        };
        let local = |o: &Observation| {
            let d = Vector3::from(o.objects[0].pos.map(|v| v as f64))
                - Vector3::from(o.proprio.ee_pos.map(|v| v as f64));
            q(o.proprio.ee_quat).inverse() * d
        };
        assert!((local(&o0) - local(&o1)).norm() < 1e-6);
        // A step along +x in the original scene is a step along +y in the turned one.
        let a = m.action(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.5, -1.0]);
        assert!((a[0]).abs() < 1e-6 && (a[1] - 1.0).abs() < 1e-6 && a[6] == -1.0);
        assert!((a[5] - 0.5).abs() < 1e-6, "a turn about z stays about z");
    }
}
