//! The layout-invariant privileged-state encoder: every entity token describes the entity
//! **relative to the hand** (the centre of its bounding box minus the hand position, in
//! world axes and in the hand's frame; its orientation in the hand's frame; its extent),
//! never where the layout is on the table. (A region argument is still given by its
//! owner's token: region tokens of their own are not implemented.)
//!
//! Token (width [`REL_TOKEN_DIM`] = 39):
//! `[is_object, is_fixture, is_word, is_region (0), present, symbol (16), centre - hand (3,
//!   world axes), centre - hand (3, hand frame), orientation in the hand frame (4),
//!   half extents (3), joints (3, zero-padded), n_joints / 3, |centre - hand|]`.
//! Word tokens: `[0, 0, 1, 0, 1, symbol(word) (16), zeros]`. Symbols are the same fixed
//! hashed vectors as [`super::encode::ObjectCentricEncoder`]'s. Nothing is learned.

use super::encode::{
    canonical_quat, hashed_symbol, words, Encoder, TokenKind, Tokens, MAX_JOINTS, SYMBOL_DIM,
};
use crate::obs::{ObjectObs, Observation};
use crate::sim::catalog::Catalog;
use crate::sim::geometry::Iso;
use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};

/// Width of a [`RelativeEncoder`] token.
pub const REL_TOKEN_DIM: usize = 5 + SYMBOL_DIM + 3 + 3 + 4 + 3 + MAX_JOINTS + 1 + 1;

/// The layout-invariant encoder (see the module documentation).
#[derive(Clone, Debug)]
pub struct RelativeEncoder {
    pub seed: u64,
}

/// The hand's pose as the encoder uses it.
struct Hand {
    pos: Vector3<f64>,
    rot: UnitQuaternion<f64>,
}

fn quat(q: [f32; 4]) -> UnitQuaternion<f64> {
    let q = Quaternion::new(q[3] as f64, q[0] as f64, q[1] as f64, q[2] as f64);
    if q.norm() > 1e-9 {
        UnitQuaternion::from_quaternion(q)
    } else {
        UnitQuaternion::identity()
    }
}

fn v3(p: [f32; 3]) -> Vector3<f64> {
    Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

impl Hand {
    fn of(obs: &Observation) -> Hand {
        Hand {
            pos: v3(obs.proprio.ee_pos),
            rot: quat(obs.proprio.ee_quat),
        }
    }

    /// Appends the geometric part of a token: the box centre relative to the hand (world
    /// axes, hand frame), its orientation in the hand frame, its half extents.
    fn push_box(
        &self,
        out: &mut Vec<f32>,
        centre: Vector3<f64>,
        rot: UnitQuaternion<f64>,
        half: [f64; 3],
    ) {
        let d = centre - self.pos;
        let local = self.rot.inverse() * d;
        let r = (self.rot.inverse() * rot).into_inner();
        out.extend(d.iter().map(|v| *v as f32));
        out.extend(local.iter().map(|v| *v as f32));
        out.extend_from_slice(&canonical_quat([
            r.i as f32, r.j as f32, r.k as f32, r.w as f32,
        ]));
        out.extend(half.iter().map(|v| *v as f32));
    }
}

fn push_joints(out: &mut Vec<f32>, joints: &[f32]) {
    for j in 0..MAX_JOINTS {
        out.push(joints.get(j).copied().unwrap_or(0.0));
    }
    out.push(joints.len().min(MAX_JOINTS) as f32 / MAX_JOINTS as f32);
}

/// The entity's pose as an isometry.
fn pose(o: &ObjectObs) -> Iso {
    Iso::from_parts(Translation3::from(v3(o.pos)), quat(o.quat))
}

/// The centre and half extents of an entity's bounding box (the catalog's; its origin and
/// no extent for an unknown category).
fn entity_box(o: &ObjectObs) -> (Vector3<f64>, [f64; 3]) {
    let p = pose(o);
    match Catalog::get().category(&o.category) {
        Some(c) => {
            let mid = Vector3::new(
                (c.bbox_min[0] + c.bbox_max[0]) / 2.0,
                (c.bbox_min[1] + c.bbox_max[1]) / 2.0,
                (c.bbox_min[2] + c.bbox_max[2]) / 2.0,
            );
            let half = [
                (c.bbox_max[0] - c.bbox_min[0]).abs() / 2.0,
                (c.bbox_max[1] - c.bbox_min[1]).abs() / 2.0,
                (c.bbox_max[2] - c.bbox_min[2]).abs() / 2.0,
            ];
            (p.translation.vector + p.rotation * mid, half)
        }
        None => (p.translation.vector, [0.0; 3]),
    }
}

impl RelativeEncoder {
    fn entity_token(&self, hand: &Hand, o: &ObjectObs, out: &mut Vec<f32>) {
        let start = out.len();
        let (fixture, object) = if o.fixture { (1.0, 0.0) } else { (0.0, 1.0) };
        out.extend_from_slice(&[object, fixture, 0.0, 0.0, 1.0]);
        out.extend(self.symbol(&o.category));
        let (centre, half) = entity_box(o);
        hand.push_box(out, centre, quat(o.quat), half);
        push_joints(out, &o.joints);
        out.push((centre - hand.pos).norm() as f32);
        debug_assert_eq!(out.len() - start, REL_TOKEN_DIM);
    }
}

impl Encoder for RelativeEncoder {
    fn name(&self) -> String {
        format!("{} seed={}", super::RELATIVE, self.seed)
    }
    fn token_dim(&self) -> usize {
        REL_TOKEN_DIM
    }
    fn symbol_dim(&self) -> usize {
        SYMBOL_DIM
    }
    fn encode(&self, obs: &Observation, instruction: &str) -> Tokens {
        let hand = Hand::of(obs);
        let ws = words(instruction);
        let n = obs.objects.len() + ws.len();
        let mut data = Vec::with_capacity(n * REL_TOKEN_DIM);
        let mut kinds = Vec::with_capacity(n);
        let mut names = Vec::with_capacity(n);
        let mut positions = Vec::with_capacity(n);
        for (i, o) in obs.objects.iter().enumerate() {
            self.entity_token(&hand, o, &mut data);
            kinds.push(TokenKind::Entity(i));
            names.push(Some(o.name.clone()));
            positions.push(Some(o.pos));
        }
        for w in &ws {
            data.extend_from_slice(&[0.0, 0.0, 1.0, 0.0, 1.0]);
            data.extend(self.symbol(w));
            data.extend(std::iter::repeat_n(0.0, REL_TOKEN_DIM - 5 - SYMBOL_DIM));
            kinds.push(TokenKind::Word);
            names.push(None);
            positions.push(None);
        }
        Tokens::new(REL_TOKEN_DIM, data, kinds, names, positions)
    }
    fn symbol(&self, symbol: &str) -> Vec<f32> {
        hashed_symbol(self.seed, symbol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obs::Proprio;

    fn scene(shift: [f32; 3]) -> Observation {
        let s = |p: [f32; 3]| [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]];
        Observation {
            proprio: Proprio {
                ee_pos: s([0.1, 0.0, 1.1]),
                ee_quat: [1.0, 0.0, 0.0, 0.0],
                ..Default::default()
            },
            objects: vec![
                ObjectObs {
                    name: "wooden_cabinet_1".into(),
                    category: "wooden_cabinet".into(),
                    fixture: true,
                    pos: s([0.0, 0.3, 0.9]),
                    quat: [0.0, 0.0, 0.0, 1.0],
                    joints: vec![-0.1, 0.0, 0.0],
                    ..Default::default()
                },
                ObjectObs {
                    name: "akita_black_bowl_1".into(),
                    category: "akita_black_bowl".into(),
                    pos: s([0.1, 0.2, 0.9]),
                    quat: [0.0, 0.0, 0.0, 1.0],
                    ..Default::default()
                },
            ],
            ..Default::default()
        }
    }

    #[test]
    fn relative_tokens_do_not_change_when_the_whole_layout_shifts() {
        let e = RelativeEncoder { seed: 1 };
        let a = e.encode(&scene([0.0; 3]), "put the bowl in the drawer");
        let b = e.encode(&scene([0.2, -0.1, 0.0]), "put the bowl in the drawer");
        assert_eq!(a.data.len(), b.data.len());
        for (x, y) in a.data.iter().zip(&b.data) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
    }
}
