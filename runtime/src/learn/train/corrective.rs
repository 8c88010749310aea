//! Corrective supervision synthesised from the one demonstration (CCIL-style): training rows
//! *off* the demonstrated path, labelled with the action chunk that returns to it.
//!
//! Behaviour cloning from one demonstration only ever sees the demonstration's own
//! hand-to-object offsets, so the network replays the demonstration's actions whatever the
//! scene (a recorded episode ends 4.4 cm off a bottle that stood 1.8 cm off the demonstrated
//! position; see LEARNING.md). A rigid motion of the whole layout ([`super::augment`]) keeps
//! every such offset. Here a row is seen again with **one offset changed** by a seeded
//! displacement δ, and its chunk target gets the correction that cancels it:
//!
//! - `displace = "object"`: the step's goal entity (the last plan-step argument that
//!   resolves to a scene entity: the object of `pick`, the destination of `place_*`, the
//!   fixture of `open`/`turn_on`) moves by a horizontal δ; its world position and its
//!   hand-frame `rel_pos` are recomputed, nothing else changes (the hand, its joints and
//!   every other entity stay as recorded, so every proprioception mode stays consistent).
//!   The label steers the hand by **+δ**: "reach where the object is". This is the state
//!   distribution of test time, which differs from the demonstration mostly in where the
//!   objects stand.
//! - `displace = "hand"`: the hand moves by δ (horizontal, plus a vertical part up to
//!   `lift`): `ee_pos` and every entity's `rel_pos` are recomputed, an entity the hand holds
//!   moves with it (the first argument of a step whose recorded gripper command is closed).
//!   The joint angles cannot follow without inverse kinematics, so this mode needs
//!   `arch.proprio = "hand"` (which does not read them; [`super::TrainConfig::validate`]
//!   refuses the combination). The label steers the hand by **-δ**.
//!
//! The correction `±δ / (steps · MAX_DPOS)` (world-frame, in action units) is added to the
//! position part of the first `steps` actions of the chunk (each clamped to [-1, 1]), so
//! that the chunk ends where the demonstration's does relative to the goal; rotation and
//! gripper commands stay the demonstration's.
//!
//! Only steps before the first gripper transition of their segment are displaced (before
//! the `pick` closes, before the `place_*` releases): after it the displaced entity would
//! be in the hand or touched by it, and moving it alone would be a state that cannot
//! occur. Synthetic rows train the solver only (the classifier's rows are the recorded
//! ones) and never enter the held-out set. Copy `c` (1..=copies) of control step `t` draws δ
//! from a ChaCha8 stream seeded by the run's seed, the episode's block key, `t` and `c`: the
//! same run gives the same rows.
//!
//! **The pointer classifier** (`pointer_corrective`, off by default; [`PointerCorrective`]):
//! its recorded `advance` rows for a finished step `m` (a stale pointer at `m`, the
//! demonstration already in the next segment) all show the step's goal entity where the
//! step left it: for a `pick`, in the closed hand. A test-time hand that closes a few cm
//! next to the object looks the same to a classifier that never saw the difference, and the
//! pointer advances over a `pick` whose `Holding` never held. Each such row of a step whose
//! primitive is in `ops` (default `pick`: its terminal condition is the object in the hand)
//! is copied `copies` times with the goal entity displaced horizontally by a seeded δ,
//! |δ| uniform in [`min_shift`, `max_shift`] and its direction uniform, and labelled
//! **stay**: the object is not where the finished step would have it. A `place_*` is not
//! in the default `ops`: its terminal condition (on / in the destination) can still hold
//! after a few cm on a wide destination, so the label would be wrong there. The rows are
//! classifier rows only, training rows only, seeded like the solver's (run seed, episode
//! block key, `t`, `m`, copy).

use super::augment::uniform_draws;
use crate::obs::{Action, Observation};
use crate::policy::encode::{TokenKind, Tokens};
use crate::policy::features::StepFeatures;
use crate::sim::MAX_DPOS;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// What a corrective row displaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Displace {
    /// The step's goal entity (the label steers the hand to it).
    #[default]
    Object,
    /// The hand (the label steers it back to the demonstrated path).
    Hand,
}

/// The corrective-row settings (`corrective` in the training config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CorrectiveConfig {
    /// Synthetic rows per eligible control step (0: none).
    pub copies: usize,
    pub displace: Displace,
    /// Half-width of the uniform horizontal displacement (x and y), metres.
    pub shift: f64,
    /// Half-width of the uniform vertical displacement, metres (`displace = "hand"` only).
    pub lift: f64,
    /// Chunk steps the correction is spread over (1 ..= `arch.horizon`).
    pub steps: usize,
}

impl Default for CorrectiveConfig {
    fn default() -> Self {
        CorrectiveConfig {
            copies: 0,
            displace: Displace::Object,
            shift: 0.03,
            lift: 0.0,
            steps: 4,
        }
    }
}

impl CorrectiveConfig {
    /// Whether the settings add no row (the default adds none).
    pub fn is_off(&self) -> bool {
        self.copies == 0 || (self.shift == 0.0 && self.lift == 0.0)
    }
}

/// The pointer classifier's corrective rows (`pointer_corrective` in the training config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PointerCorrective {
    /// Displaced `stay` copies per recorded `advance` row of a step in `ops` (0: none).
    pub copies: usize,
    /// Smallest horizontal displacement, metres (the object clearly out of the hand).
    pub min_shift: f64,
    /// Largest horizontal displacement, metres.
    pub max_shift: f64,
    /// The primitives whose finished-step rows are copied.
    pub ops: Vec<String>,
}

impl Default for PointerCorrective {
    fn default() -> Self {
        PointerCorrective {
            copies: 0,
            min_shift: 0.03,
            max_shift: 0.06,
            ops: vec!["pick".to_string()],
        }
    }
}

impl PointerCorrective {
    /// Whether the settings add no row (the default adds none).
    pub fn is_off(&self) -> bool {
        self.copies == 0 || self.max_shift <= 0.0 || self.ops.is_empty()
    }

    /// The displacement of `copy` (1-based) of the `advance` row of step `m` at control step
    /// `t` of the episode with block key `key`: horizontal, |δ| in [`min_shift`, `max_shift`].
    pub fn draw(&self, seed: u64, key: u64, t: usize, m: usize, copy: usize) -> Correction {
        let mix = seed
            ^ key.rotate_left(31)
            ^ (t as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (m as u64).wrapping_mul(0xbf58_476d_1ce4_e5b9)
            ^ (copy as u64).wrapping_mul(0xd6e8_feb8_6659_fd93)
            ^ 0x901e_7e55;
        let mut u = uniform_draws(mix);
        let angle = u(std::f64::consts::PI);
        let r = self.min_shift + (self.max_shift - self.min_shift) * (u(0.5) + 0.5);
        Correction {
            displace: Displace::Object,
            delta: [r * angle.cos(), r * angle.sin(), 0.0],
            steps: 1,
        }
    }
}

/// Per control step of an episode, whether it comes before the first gripper transition of
/// its segment (closed = command above `close`).
pub fn before_grip_change(primitive: &[usize], grip: &[f32], close: f32) -> Vec<bool> {
    let mut out = Vec::with_capacity(grip.len());
    let mut start: Option<(usize, bool)> = None;
    let mut changed = false;
    for (p, g) in primitive.iter().zip(grip) {
        let closed = *g > close;
        match start {
            Some((sp, sc)) if sp == *p => changed |= closed != sc,
            _ => {
                start = Some((*p, closed));
                changed = false;
            }
        }
        out.push(!changed);
    }
    out
}

/// The entity a corrective row displaces for `step`: the goal entity (last argument that
/// resolves to an entity) for objects, and, for the hand, the entity it holds (the first
/// argument, when the recorded command is closed and the step has two entity arguments).
pub fn goal_entity(step: &StepFeatures, tokens: &Tokens) -> Option<usize> {
    entities(step, tokens).last().copied()
}

fn entities(step: &StepFeatures, tokens: &Tokens) -> Vec<usize> {
    step.arg_tokens
        .iter()
        .filter_map(|&t| match tokens.kinds.get(t) {
            Some(TokenKind::Entity(i)) => Some(*i),
            _ => None,
        })
        .collect()
}

/// One displacement of a recorded row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correction {
    pub displace: Displace,
    /// World-frame displacement, metres.
    pub delta: [f64; 3],
    /// Chunk steps the correction is spread over.
    pub steps: usize,
}

impl Correction {
    /// The draw of `copy` (1-based) for control step `t` of the episode with block key `key`.
    pub fn draw(cfg: &CorrectiveConfig, seed: u64, key: u64, t: usize, copy: usize) -> Self {
        let mix = seed
            ^ key.rotate_left(29)
            ^ (t as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (copy as u64).wrapping_mul(0xd6e8_feb8_6659_fd93)
            ^ 0xcc11_0c0e;
        let mut u = uniform_draws(mix);
        let (x, y) = (u(cfg.shift), u(cfg.shift));
        let z = match cfg.displace {
            Displace::Hand => u(cfg.lift),
            Displace::Object => 0.0,
        };
        Correction {
            displace: cfg.displace,
            delta: [x, y, z],
            steps: cfg.steps.max(1),
        }
    }

    /// The displaced observation: `goal` is the step's goal entity (object mode), `held` the
    /// entity in the hand (hand mode); `None` when the step has none. Returns `None` when
    /// there is nothing to displace (object mode without a goal entity).
    pub fn observation(
        &self,
        obs: &Observation,
        goal: Option<usize>,
        held: Option<usize>,
    ) -> Option<Observation> {
        let d = Vector3::from(self.delta);
        let q = obs.proprio.ee_quat;
        let q = Quaternion::new(q[3] as f64, q[0] as f64, q[1] as f64, q[2] as f64);
        let hand = if q.norm() < 1e-9 {
            UnitQuaternion::identity()
        } else {
            UnitQuaternion::from_quaternion(q)
        };
        // δ in the hand frame: what a world displacement does to a hand-frame offset.
        let local = hand.inverse() * d;
        let add = |v: &mut [f32; 3], w: &Vector3<f64>, sign: f64| {
            for j in 0..3 {
                v[j] = (v[j] as f64 + sign * w[j]) as f32;
            }
        };
        let mut o = obs.clone();
        match self.displace {
            Displace::Object => {
                let e = o.objects.get_mut(goal?)?;
                add(&mut e.pos, &d, 1.0);
                add(&mut e.rel_pos, &local, 1.0);
            }
            Displace::Hand => {
                add(&mut o.proprio.ee_pos, &d, 1.0);
                for (i, e) in o.objects.iter_mut().enumerate() {
                    if Some(i) == held {
                        add(&mut e.pos, &d, 1.0);
                    } else {
                        add(&mut e.rel_pos, &local, -1.0);
                    }
                }
            }
        }
        Some(o)
    }

    /// Chunk step `j`'s target: the recorded action plus the correction while `j < steps`.
    pub fn action(&self, j: usize, a: &Action) -> Action {
        let mut out = *a;
        if j < self.steps {
            let sign = match self.displace {
                Displace::Object => 1.0,
                Displace::Hand => -1.0,
            };
            for k in 0..3 {
                let c = sign * self.delta[k] / (self.steps as f64 * MAX_DPOS);
                out[k] = (out[k] as f64 + c).clamp(-1.0, 1.0) as f32;
            }
        }
        out
    }
}

/// The entity the hand holds at a step (hand mode): the first entity argument when the
/// recorded gripper command is closed and the step names a second entity (a `place_*`).
pub fn held_entity(step: &StepFeatures, tokens: &Tokens, closed: bool) -> Option<usize> {
    let e = entities(step, tokens);
    (closed && e.len() >= 2).then(|| e[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obs::{ObjectObs, Proprio};

    fn obs(quat: [f32; 4]) -> Observation {
        let o = |name: &str, pos: [f32; 3], rel_pos: [f32; 3]| ObjectObs {
            name: name.into(),
            pos,
            rel_pos,
            quat: [0.0, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        Observation {
            proprio: Proprio {
                ee_pos: [0.1, 0.0, 1.0],
                ee_quat: quat,
                joints: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7],
                ..Default::default()
            },
            objects: vec![
                o("table_1", [0.0, 0.0, 0.9], [0.0; 3]),
                o("bowl_1", [0.3, 0.2, 0.9], [0.2, 0.2, -0.1]),
            ],
            ..Default::default()
        }
    }

    const IDENTITY: [f32; 4] = [0.0, 0.0, 0.0, 1.0];

    #[test]
    fn draws_are_seeded_bounded_and_horizontal_for_objects() {
        let cfg = CorrectiveConfig {
            copies: 2,
            shift: 0.03,
            lift: 0.02,
            ..Default::default()
        };
        let a = Correction::draw(&cfg, 0, 7, 3, 1);
        assert_eq!(a, Correction::draw(&cfg, 0, 7, 3, 1));
        assert_ne!(a, Correction::draw(&cfg, 0, 7, 3, 2));
        assert_ne!(a, Correction::draw(&cfg, 1, 7, 3, 1));
        assert!(a.delta[..2].iter().all(|v| v.abs() < 0.03));
        assert_eq!(a.delta[2], 0.0, "an object stays on its support");
        let hand = CorrectiveConfig {
            displace: Displace::Hand,
            ..cfg
        };
        let h = Correction::draw(&hand, 0, 7, 3, 1);
        assert!(h.delta[2] != 0.0 && h.delta[2].abs() < 0.02);
    }

    #[test]
    fn a_displaced_object_moves_alone_and_the_label_steers_the_hand_to_it() {
        let c = Correction {
            displace: Displace::Object,
            delta: [0.02, -0.01, 0.0],
            steps: 4,
        };
        let o0 = obs(IDENTITY);
        let o = c.observation(&o0, Some(1), None).unwrap();
        assert_eq!(
            o.proprio, o0.proprio,
            "the hand and its joints are as recorded"
        );
        assert_eq!(o.objects[0], o0.objects[0]);
        assert!((o.objects[1].pos[0] - 0.32).abs() < 1e-6);
        assert!((o.objects[1].rel_pos[1] - 0.19).abs() < 1e-6);
        assert!(c.observation(&o0, None, None).is_none());
        // The first `steps` actions add δ / (steps · MAX_DPOS); the sum over them is δ.
        let a = [0.1, 0.0, -0.2, 0.01, 0.0, 0.0, -1.0];
        let sum: f64 = (0..8).map(|j| (c.action(j, &a)[0] - a[0]) as f64).sum();
        assert!((sum * MAX_DPOS - 0.02).abs() < 1e-6, "{sum}");
        assert_eq!(c.action(4, &a), a);
        assert_eq!(
            c.action(0, &a)[3..],
            a[3..],
            "rotation and gripper unchanged"
        );
        assert_eq!(
            c.action(0, &[1.0; 7])[0],
            1.0,
            "clamped to the action range"
        );
    }

    #[test]
    fn a_displaced_hand_changes_every_offset_but_the_held_ones_and_steers_back() {
        // The hand turned a quarter about z: a world +x step is a hand-frame -y step.
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let c = Correction {
            displace: Displace::Hand,
            delta: [0.02, 0.0, 0.01],
            steps: 2,
        };
        let o0 = obs([0.0, 0.0, s, s]);
        let o = c.observation(&o0, None, Some(0)).unwrap();
        assert!((o.proprio.ee_pos[0] - 0.12).abs() < 1e-6);
        assert!((o.proprio.ee_pos[2] - 1.01).abs() < 1e-6);
        assert_eq!(o.proprio.joints, o0.proprio.joints);
        assert_eq!(
            o.objects[0].rel_pos, o0.objects[0].rel_pos,
            "held: moves along"
        );
        assert!((o.objects[0].pos[0] - 0.02).abs() < 1e-6);
        let r = o.objects[1].rel_pos;
        assert!((r[0] - 0.2).abs() < 1e-6 && (r[1] - 0.22).abs() < 1e-6);
        assert!((r[2] + 0.11).abs() < 1e-6);
        assert_eq!(o.objects[1].pos, o0.objects[1].pos);
        let a = c.action(1, &[0.0; 7]);
        assert!((a[0] as f64 + 0.01 / MAX_DPOS).abs() < 1e-6);
    }

    #[test]
    fn pointer_displacements_are_seeded_horizontal_and_within_their_ring() {
        let cfg = PointerCorrective {
            copies: 2,
            ..Default::default()
        };
        assert!(PointerCorrective::default().is_off());
        assert!(!cfg.is_off());
        let a = cfg.draw(0, 7, 3, 0, 1);
        assert_eq!(a, cfg.draw(0, 7, 3, 0, 1));
        assert_ne!(a, cfg.draw(0, 7, 3, 0, 2));
        assert_ne!(a, cfg.draw(0, 7, 3, 1, 1));
        assert_ne!(a, cfg.draw(1, 7, 3, 0, 1));
        for copy in 1..50 {
            let d = cfg.draw(0, 7, 3, 0, copy).delta;
            let r = d[0].hypot(d[1]);
            assert!((0.03..=0.06).contains(&r), "{r}");
            assert_eq!(d[2], 0.0);
        }
    }

    #[test]
    fn only_steps_before_the_first_grip_change_of_their_segment_are_eligible() {
        let primitive = [0, 0, 0, 0, 1, 1, 1, 1];
        let grip = [-1.0, -1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0];
        assert_eq!(
            before_grip_change(&primitive, &grip, 0.75),
            vec![true, true, false, false, true, true, false, false]
        );
    }
}
