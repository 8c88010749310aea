//! Perception: the frozen encoder `(o_t, x) -> ψ_t ∈ R^{N×d}` and its pooled summary ψ̄_t.
//!
//! The default [`ObjectCentricEncoder`] is **privileged-state perception**: it reads the
//! simulator's object-centric [`Observation`] (true poses, joint values, category names),
//! not pixels. Nothing here is learned: category and word embeddings are fixed pseudo-random
//! vectors derived from a hash of the symbol and a seed (so an unseen category still gets a
//! stable, distinct vector, but no learned meaning). An image or VLM encoder can replace it
//! by implementing [`Encoder`]; the classifier and the solver only see [`Tokens`].

use crate::obs::{ObjectObs, Observation};
use nsvla_support::hash::fnv1a;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a token stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum TokenKind {
    /// A scene entity (index into `Observation::objects`).
    Entity(usize),
    /// A word of the instruction.
    Word,
}

/// The token features of one observation: `n` rows of `dim` floats, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Tokens {
    pub dim: usize,
    pub data: Vec<f32>,
    pub kinds: Vec<TokenKind>,
    /// Entity name of each token (`None` for words).
    pub names: Vec<Option<String>>,
    /// World position of each token (`None` where perception has none, e.g. words).
    pub positions: Vec<Option<[f32; 3]>>,
}

impl Tokens {
    /// Tokens from their rows, with every non-finite value zeroed: non-finite simulator
    /// state must not reach the networks silently. Every encoder builds its tokens here.
    pub fn new(
        dim: usize,
        mut data: Vec<f32>,
        kinds: Vec<TokenKind>,
        names: Vec<Option<String>>,
        positions: Vec<Option<[f32; 3]>>,
    ) -> Tokens {
        for v in &mut data {
            if !v.is_finite() {
                *v = 0.0;
            }
        }
        Tokens {
            dim,
            data,
            kinds,
            names,
            positions,
        }
    }
    pub fn len(&self) -> usize {
        self.kinds.len()
    }
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// ψ̄_t: the mean of the entity tokens, concatenated with the mean of the word tokens
    /// (per-modality mean pooling, so that a long instruction does not wash out the scene).
    /// Length `2 * dim`; an absent modality pools to zeros.
    pub fn pooled(&self) -> Vec<f32> {
        let mut out = vec![0.0f32; 2 * self.dim];
        let mut counts = [0usize; 2];
        for (i, k) in self.kinds.iter().enumerate() {
            let half = match k {
                TokenKind::Entity(_) => 0,
                TokenKind::Word => 1,
            };
            counts[half] += 1;
            for (o, v) in out[half * self.dim..(half + 1) * self.dim]
                .iter_mut()
                .zip(self.row(i))
            {
                *o += v;
            }
        }
        for half in 0..2 {
            if counts[half] > 0 {
                for o in &mut out[half * self.dim..(half + 1) * self.dim] {
                    *o /= counts[half] as f32;
                }
            }
        }
        out
    }

    /// The token of a plan argument: the entity named `arg`, or, for a region name such as
    /// `wooden_cabinet_1_top_region`, the entity whose name is the longest `_`-delimited
    /// prefix of it. Returns the token index and the region suffix (`top_region`), if any.
    pub fn resolve(&self, arg: &str) -> Option<(usize, Option<String>)> {
        let mut best: Option<(usize, usize)> = None;
        for (i, name) in self.names.iter().enumerate() {
            let Some(name) = name else { continue };
            if name == arg {
                return Some((i, None));
            }
            if arg.len() > name.len() + 1
                && arg.starts_with(name.as_str())
                && arg.as_bytes()[name.len()] == b'_'
                && best.is_none_or(|(_, l)| name.len() > l)
            {
                best = Some((i, name.len()));
            }
        }
        best.map(|(i, l)| (i, Some(arg[l + 1..].to_string())))
    }
}

/// The frozen perception interface.
pub trait Encoder: Send + Sync {
    /// Identifies the encoder (and its settings) in checkpoints.
    fn name(&self) -> String;
    /// Width `d` of every token.
    fn token_dim(&self) -> usize;
    /// Width of [`Encoder::symbol`] vectors.
    fn symbol_dim(&self) -> usize;
    /// ψ_t for one observation and instruction.
    fn encode(&self, obs: &Observation, instruction: &str) -> Tokens;
    /// A fixed embedding of a symbol (a category, a region's local name, a keyword).
    fn symbol(&self, symbol: &str) -> Vec<f32>;
}

/// The fixed embedding of `symbol`: uniform in `[-1, 1]`, drawn from a ChaCha8 stream seeded
/// by `seed ^ fnv1a(symbol)`.
pub fn hashed_symbol(seed: u64, symbol: &str) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ fnv1a(symbol.as_bytes()));
    (0..SYMBOL_DIM)
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect()
}

/// Width of the fixed symbol embeddings.
pub const SYMBOL_DIM: usize = 16;
/// Layout of an [`ObjectCentricEncoder`] token (see [`ObjectCentricEncoder`]).
pub const TOKEN_DIM: usize = 4 + SYMBOL_DIM + 3 + 4 + 3 + 4 + 3 + 2;
/// Articulation joints encoded per entity (LIBERO's cabinets have three drawers).
pub const MAX_JOINTS: usize = 3;

/// Object-centric privileged-state encoder.
///
/// Entity token (width [`TOKEN_DIM`] = 39):
/// `[is_object, is_fixture, is_word, present, symbol(category) (16), pos (3), quat (4),
///   rel_pos (3), rel_quat (4), joints (3, zero-padded), n_joints / 3, |rel_pos|]`.
/// Word token: `[0, 0, 1, 1, symbol(word) (16), zeros]`. Quaternions are sign-canonical
/// (`w >= 0`). Symbol vectors are uniform in `[-1, 1]`, drawn from a ChaCha8 stream seeded
/// by `seed ^ fnv1a(symbol)`: fixed, never trained.
#[derive(Clone, Debug)]
pub struct ObjectCentricEncoder {
    pub seed: u64,
}

impl Default for ObjectCentricEncoder {
    fn default() -> Self {
        ObjectCentricEncoder {
            seed: 0x6e73_766c_6121,
        }
    }
}

/// Splits an instruction into lowercase alphanumeric words.
pub fn words(instruction: &str) -> Vec<String> {
    instruction
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(|w| w.to_lowercase())
        .collect()
}

pub(crate) fn canonical_quat(q: [f32; 4]) -> [f32; 4] {
    if q[3] < 0.0 {
        [-q[0], -q[1], -q[2], -q[3]]
    } else {
        q
    }
}

impl ObjectCentricEncoder {
    fn entity_token(&self, o: &ObjectObs, out: &mut Vec<f32>) {
        let start = out.len();
        out.extend_from_slice(&[
            if o.fixture { 0.0 } else { 1.0 },
            if o.fixture { 1.0 } else { 0.0 },
            0.0,
            1.0,
        ]);
        out.extend(self.symbol(&o.category));
        out.extend_from_slice(&o.pos);
        out.extend_from_slice(&canonical_quat(o.quat));
        out.extend_from_slice(&o.rel_pos);
        out.extend_from_slice(&canonical_quat(o.rel_quat));
        for j in 0..MAX_JOINTS {
            out.push(o.joints.get(j).copied().unwrap_or(0.0));
        }
        out.push(o.joints.len().min(MAX_JOINTS) as f32 / MAX_JOINTS as f32);
        let r = o.rel_pos;
        out.push((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt());
        debug_assert_eq!(out.len() - start, TOKEN_DIM);
    }
}

impl Encoder for ObjectCentricEncoder {
    fn name(&self) -> String {
        format!("object-centric-state/v1 seed={}", self.seed)
    }
    fn token_dim(&self) -> usize {
        TOKEN_DIM
    }
    fn symbol_dim(&self) -> usize {
        SYMBOL_DIM
    }
    fn encode(&self, obs: &Observation, instruction: &str) -> Tokens {
        let ws = words(instruction);
        let n = obs.objects.len() + ws.len();
        let mut data = Vec::with_capacity(n * TOKEN_DIM);
        let mut kinds = Vec::with_capacity(n);
        let mut names = Vec::with_capacity(n);
        let mut positions = Vec::with_capacity(n);
        for (i, o) in obs.objects.iter().enumerate() {
            self.entity_token(o, &mut data);
            kinds.push(TokenKind::Entity(i));
            names.push(Some(o.name.clone()));
            positions.push(Some(o.pos));
        }
        for w in &ws {
            data.extend_from_slice(&[0.0, 0.0, 1.0, 1.0]);
            data.extend(self.symbol(w));
            data.extend(std::iter::repeat_n(0.0, TOKEN_DIM - 4 - SYMBOL_DIM));
            kinds.push(TokenKind::Word);
            names.push(None);
            positions.push(None);
        }
        Tokens::new(TOKEN_DIM, data, kinds, names, positions)
    }
    fn symbol(&self, symbol: &str) -> Vec<f32> {
        hashed_symbol(self.seed, symbol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obs::{ObjectObs, Observation};

    fn obs() -> Observation {
        Observation {
            objects: vec![
                ObjectObs {
                    name: "wooden_cabinet_1".into(),
                    category: "wooden_cabinet".into(),
                    fixture: true,
                    joints: vec![0.0, -0.1, 0.0],
                    ..Default::default()
                },
                ObjectObs {
                    name: "akita_black_bowl_1".into(),
                    category: "akita_black_bowl".into(),
                    pos: [0.1, 0.2, 0.9],
                    rel_pos: [0.3, 0.0, -0.4],
                    quat: [0.0, 0.0, 0.0, -1.0],
                    ..Default::default()
                },
            ],
            ..Default::default()
        }
    }

    #[test]
    fn tokens_have_the_documented_layout() {
        let e = ObjectCentricEncoder::default();
        let t = e.encode(&obs(), "Put the bowl");
        assert_eq!(t.len(), 2 + 3);
        assert_eq!(t.data.len(), 5 * TOKEN_DIM);
        let bowl = t.row(1);
        assert_eq!(&bowl[..4], &[1.0, 0.0, 0.0, 1.0]);
        assert_eq!(&bowl[4..20], e.symbol("akita_black_bowl").as_slice());
        assert_eq!(&bowl[20..23], &[0.1, 0.2, 0.9]);
        assert_eq!(
            &bowl[23..27],
            &[0.0, 0.0, 0.0, 1.0],
            "quaternion made w >= 0"
        );
        assert!(
            (bowl[TOKEN_DIM - 1] - 0.5).abs() < 1e-6,
            "distance to the hand"
        );
        let cab = t.row(0);
        assert_eq!(&cab[34..38], &[0.0, -0.1, 0.0, 1.0]);
        assert_eq!(&t.row(2)[..4], &[0.0, 0.0, 1.0, 1.0]);
        assert_eq!(&t.row(2)[4..20], e.symbol("put").as_slice());
    }

    #[test]
    fn symbols_are_fixed_and_distinct() {
        let e = ObjectCentricEncoder::default();
        assert_eq!(e.symbol("plate"), e.symbol("plate"));
        assert_ne!(e.symbol("plate"), e.symbol("plates"));
        assert_ne!(
            ObjectCentricEncoder { seed: 1 }.symbol("plate"),
            e.symbol("plate")
        );
    }

    #[test]
    fn pooling_is_per_modality() {
        let e = ObjectCentricEncoder::default();
        let t = e.encode(&obs(), "bowl");
        let p = t.pooled();
        assert_eq!(p.len(), 2 * TOKEN_DIM);
        assert!((p[20] - 0.05).abs() < 1e-6, "mean x of the two entities");
        assert_eq!(
            &p[TOKEN_DIM + 4..TOKEN_DIM + 20],
            e.symbol("bowl").as_slice()
        );
    }

    #[test]
    fn regions_resolve_to_their_entity() {
        let t = ObjectCentricEncoder::default().encode(&obs(), "");
        assert_eq!(t.resolve("akita_black_bowl_1"), Some((1, None)));
        assert_eq!(
            t.resolve("wooden_cabinet_1_top_region"),
            Some((0, Some("top_region".into())))
        );
        assert_eq!(t.resolve("wooden_cabinet_10"), None);
        assert_eq!(t.resolve("plate_1"), None);
    }
}
