//! From (observation, plan, pointer) to the fixed-width input rows of the pointer
//! classifier and the solver, including the primitive-conditioned Top-K token selection.
//!
//! Row layouts (all widths derive from [`ArchConfig`], the vocabulary and the encoder):
//!
//! - classifier: `[ψ̄ (2d) | S (15) | onehot(op_m) (V) | onehot(op_{m+1}) (V) |
//!   arg symbols of step m (A·2E) | arg tokens of step m (A·d)]`
//! - solver: four groups, projected separately (the bridge of Eq. 6):
//!   `sym = [onehot(op) (V) | arg symbols (A·2E)]` (Embed(u, arg), NS-VLA only),
//!   `ctx = [c_t (K·d) | ψ̄ (2d)]`, `S (15)`, `ptr = [onehot(min(m, M_max-1)) | m/M]`
//!   (pointer position, no-primitive-conditioning ablation only).
//!
//! `V` counts the primitive vocabulary plus `<unk>` (index 0).

use super::encode::{canonical_quat, Encoder, TokenKind, Tokens};
use crate::obs::{Observation, Proprio};
use nsvla_compiler::ir::{Plan, Step};
use serde::{Deserialize, Serialize};

/// Width of the proprioceptive vector S_t: ee_pos 3, ee_quat 4, gripper 1, joints 7.
pub const PROPRIO_DIM: usize = 3 + 4 + 1 + crate::obs::ARM_DOF;
/// Width of the hand-only proprioceptive vector: ee height 1, ee_quat 4, gripper 1.
pub const HAND_PROPRIO_DIM: usize = 1 + 4 + 1;

/// Which proprioception S_t the networks see.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ProprioMode {
    /// The hand's world position and orientation, the gripper opening and the 7 joint
    /// angles (the first policies', and what older checkpoints read as).
    #[default]
    Full,
    /// What does not change when the layout moves on the table: the hand's height and
    /// orientation and the gripper opening.
    Hand,
}

impl ProprioMode {
    pub fn width(self) -> usize {
        match self {
            ProprioMode::Full => PROPRIO_DIM,
            ProprioMode::Hand => HAND_PROPRIO_DIM,
        }
    }
}

/// S_t in `mode`.
pub fn proprio_for(p: &Proprio, mode: ProprioMode) -> Vec<f32> {
    let full = proprio_vec(p);
    match mode {
        ProprioMode::Full => full.to_vec(),
        ProprioMode::Hand => {
            let mut v = Vec::with_capacity(HAND_PROPRIO_DIM);
            v.push(full[2]);
            v.extend_from_slice(&full[3..8]);
            v
        }
    }
}

/// Which policy is trained (the paper's model and the two ablations).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Plan pointer classifier + primitive-conditioned solver.
    #[default]
    NsVla,
    /// No symbolic encoder: no plan, no pointer; the solver sees the instruction (through
    /// ψ̄'s word tokens), the tokens nearest the gripper and S_t.
    Flat,
    /// The pointer runs, but the solver gets no Embed(u, arg) and no primitive-conditioned
    /// token selection: only the pointer's position in the plan, the tokens nearest the
    /// gripper, ψ̄ and S_t.
    NoPrimCond,
}

impl Variant {
    pub fn as_str(self) -> &'static str {
        match self {
            Variant::NsVla => "nsvla",
            Variant::Flat => "flat",
            Variant::NoPrimCond => "no_prim_cond",
        }
    }
    pub fn parse(s: &str) -> Option<Variant> {
        match s {
            "nsvla" | "ns_vla" | "ns-vla" => Some(Variant::NsVla),
            "flat" => Some(Variant::Flat),
            "no_prim_cond" | "no-prim-cond" => Some(Variant::NoPrimCond),
            _ => None,
        }
    }
    /// Whether the variant uses the plan pointer (and therefore trains the classifier).
    pub fn uses_pointer(self) -> bool {
        self != Variant::Flat
    }
}

/// Architecture hyper-parameters (stored in the checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArchConfig {
    pub variant: Variant,
    /// Chunk horizon H.
    pub horizon: usize,
    /// Tokens selected for the active primitive (K).
    pub top_k: usize,
    /// Tokens (nearest the gripper) given to the ablations instead.
    pub flat_k: usize,
    /// Argument slots encoded per primitive.
    pub max_args: usize,
    /// M_max for the pointer-position features.
    pub max_plan: usize,
    /// Controller width d_e.
    pub d_embed: usize,
    /// Hidden width of the solver's residual MLP blocks.
    pub solver_hidden: usize,
    pub solver_blocks: usize,
    /// Hidden width of the classifier's 2-layer MLP.
    pub cls_hidden: usize,
    /// Whether the solver's context includes ψ̄ (the pooled scene and instruction) next to
    /// the selected tokens c_t.
    pub solver_pooled: bool,
    /// Whether the solver decides the gripper with a binary head (see [`super::solver`]);
    /// absent in older checkpoints, which read as `false`.
    pub gripper_head: bool,
    /// The proprioception S_t of both networks (absent in older checkpoints: `full`).
    pub proprio: ProprioMode,
}

impl Default for ArchConfig {
    fn default() -> Self {
        ArchConfig {
            variant: Variant::NsVla,
            horizon: 8,
            top_k: 4,
            flat_k: 12,
            max_args: 3,
            max_plan: 8,
            d_embed: 256,
            solver_hidden: 512,
            solver_blocks: 2,
            cls_hidden: 256,
            solver_pooled: true,
            gripper_head: false,
            proprio: ProprioMode::Full,
        }
    }
}

/// The primitive vocabulary seen in training (index 0 is `<unk>`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpVocab {
    pub ops: Vec<String>,
}

pub const UNK: &str = "<unk>";

impl OpVocab {
    pub fn new<'a>(ops: impl IntoIterator<Item = &'a str>) -> Self {
        let mut v: Vec<String> = ops.into_iter().map(str::to_string).collect();
        v.sort();
        v.dedup();
        v.retain(|o| o != UNK);
        v.insert(0, UNK.to_string());
        OpVocab { ops: v }
    }
    pub fn len(&self) -> usize {
        self.ops.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }
    /// Index of `op`, `0` (`<unk>`) if unseen.
    pub fn index(&self, op: &str) -> usize {
        self.ops.iter().position(|o| o == op).unwrap_or(0)
    }
}

/// Column-wise standardisation with training-split statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

/// Normalised values are clamped to this magnitude (a guard for out-of-distribution
/// states at test time).
pub const NORM_CLAMP: f32 = 10.0;

impl Stats {
    pub fn identity(n: usize) -> Self {
        Stats {
            mean: vec![0.0; n],
            std: vec![1.0; n],
        }
    }
    /// Statistics of `rows` (row-major, `width` columns) for the columns where
    /// `standardise[c]` holds; other columns are left as they are. Columns with a standard
    /// deviation below 1e-4 are only centred.
    pub fn fit(rows: &[f32], width: usize, standardise: &[bool]) -> Self {
        let n = rows.len().checked_div(width).unwrap_or(0);
        let mut mean = vec![0f64; width];
        let mut sq = vec![0f64; width];
        for r in rows.chunks_exact(width) {
            for c in 0..width {
                mean[c] += r[c] as f64;
            }
        }
        for m in &mut mean {
            *m /= n.max(1) as f64;
        }
        for r in rows.chunks_exact(width) {
            for c in 0..width {
                let d = r[c] as f64 - mean[c];
                sq[c] += d * d;
            }
        }
        let mut out = Stats::identity(width);
        for c in 0..width {
            if standardise[c] && n > 0 {
                out.mean[c] = mean[c] as f32;
                let s = (sq[c] / n as f64).sqrt() as f32;
                out.std[c] = if s < 1e-4 { 1.0 } else { s };
            }
        }
        out
    }
    pub fn apply(&self, row: &mut [f32]) {
        for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
            *v = ((*v - m) / s).clamp(-NORM_CLAMP, NORM_CLAMP);
        }
    }
    pub fn apply_rows(&self, rows: &mut [f32]) {
        let w = self.mean.len();
        if w == 0 {
            return;
        }
        for r in rows.chunks_exact_mut(w) {
            self.apply(r);
        }
    }
    pub fn invert(&self, row: &mut [f32]) {
        for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
            *v = *v * s + m;
        }
    }
}

pub fn proprio_vec(p: &Proprio) -> [f32; PROPRIO_DIM] {
    let mut out = [0f32; PROPRIO_DIM];
    out[..3].copy_from_slice(&p.ee_pos);
    out[3..7].copy_from_slice(&canonical_quat(p.ee_quat));
    out[7] = p.gripper;
    out[8..].copy_from_slice(&p.joints);
    for v in &mut out {
        if !v.is_finite() {
            *v = 0.0;
        }
    }
    out
}

/// A plan step as the networks see it.
#[derive(Clone, Debug, PartialEq)]
pub struct StepFeatures {
    pub op: usize,
    /// Per argument slot: `[symbol(category or keyword) | symbol(region)]`, `A·2E` floats.
    pub arg_symbols: Vec<f32>,
    /// Token indices of the arguments that perception resolves, in slot order, deduplicated.
    pub arg_tokens: Vec<usize>,
}

/// Builds the classifier and solver rows.
pub struct Featurizer<'a> {
    pub encoder: &'a dyn Encoder,
    pub arch: &'a ArchConfig,
    pub vocab: &'a OpVocab,
}

/// Column ranges of the solver row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SolverLayout {
    pub sym: (usize, usize),
    pub ctx: (usize, usize),
    pub proprio: (usize, usize),
    pub ptr: (usize, usize),
}

impl SolverLayout {
    pub fn width(&self) -> usize {
        self.ptr.1
    }
}

impl<'a> Featurizer<'a> {
    fn d(&self) -> usize {
        self.encoder.token_dim()
    }
    fn e(&self) -> usize {
        self.encoder.symbol_dim()
    }
    fn k(&self) -> usize {
        match self.arch.variant {
            Variant::NsVla => self.arch.top_k,
            Variant::Flat | Variant::NoPrimCond => self.arch.flat_k,
        }
    }

    pub fn classifier_width(&self) -> usize {
        let (d, e, a, v) = (self.d(), self.e(), self.arch.max_args, self.vocab.len());
        2 * d + self.arch.proprio.width() + 2 * v + a * 2 * e + a * d
    }

    /// Which classifier columns are standardised (continuous features).
    pub fn classifier_standardise(&self) -> Vec<bool> {
        let (d, e, a, v) = (self.d(), self.e(), self.arch.max_args, self.vocab.len());
        let mut m = vec![true; 2 * d + self.arch.proprio.width()];
        m.extend(std::iter::repeat_n(false, 2 * v + a * 2 * e));
        m.extend(std::iter::repeat_n(true, a * d));
        m
    }

    pub fn solver_layout(&self) -> SolverLayout {
        let (d, e, a, v) = (self.d(), self.e(), self.arch.max_args, self.vocab.len());
        let sym_w = if self.arch.variant == Variant::NsVla {
            v + a * 2 * e
        } else {
            0
        };
        let ctx_w = self.k() * d + if self.arch.solver_pooled { 2 * d } else { 0 };
        let ptr_w = if self.arch.variant == Variant::NoPrimCond {
            self.arch.max_plan + 1
        } else {
            0
        };
        let sym = (0, sym_w);
        let ctx = (sym.1, sym.1 + ctx_w);
        let proprio = (ctx.1, ctx.1 + self.arch.proprio.width());
        let ptr = (proprio.1, proprio.1 + ptr_w);
        SolverLayout {
            sym,
            ctx,
            proprio,
            ptr,
        }
    }

    pub fn solver_standardise(&self) -> Vec<bool> {
        let l = self.solver_layout();
        let mut m = vec![false; l.width()];
        for v in &mut m[l.ctx.0..l.proprio.1] {
            *v = true;
        }
        m
    }

    /// The features of one plan step in the scene seen through `tokens`.
    pub fn step(&self, step: &Step, tokens: &Tokens, obs: &Observation) -> StepFeatures {
        let e = self.e();
        let mut arg_symbols = vec![0f32; self.arch.max_args * 2 * e];
        let mut arg_tokens = Vec::new();
        for (slot, (_param, value)) in step.args.iter().enumerate() {
            let Some(value) = value.as_str() else {
                continue;
            };
            let resolved = tokens.resolve(value);
            if let Some((ti, _)) = resolved {
                if !arg_tokens.contains(&ti) {
                    arg_tokens.push(ti);
                }
            }
            if slot >= self.arch.max_args {
                continue;
            }
            let base = slot * 2 * e;
            match resolved {
                Some((ti, region)) => {
                    let category = match tokens.kinds[ti] {
                        TokenKind::Entity(i) => obs
                            .objects
                            .get(i)
                            .map(|o| o.category.as_str())
                            .unwrap_or(""),
                        TokenKind::Word => "",
                    };
                    arg_symbols[base..base + e].copy_from_slice(&self.encoder.symbol(category));
                    if let Some(r) = region {
                        arg_symbols[base + e..base + 2 * e]
                            .copy_from_slice(&self.encoder.symbol(&r));
                    }
                }
                // A keyword (`right`, `left`) or a name perception cannot locate.
                None => arg_symbols[base..base + e].copy_from_slice(&self.encoder.symbol(value)),
            }
        }
        StepFeatures {
            op: self.vocab.index(&step.op),
            arg_symbols,
            arg_tokens,
        }
    }

    /// The primitive-conditioned Top-K selection: the argument tokens in slot order, then
    /// the entity tokens nearest the first argument (its neighbourhood: obstacles, the
    /// support), then zero padding. Without a resolvable argument, the nearest to the hand.
    pub fn select_for_primitive(
        &self,
        step: Option<&StepFeatures>,
        tokens: &Tokens,
        obs: &Observation,
        k: usize,
    ) -> Vec<usize> {
        let mut chosen: Vec<usize> = step
            .map(|s| s.arg_tokens.iter().copied().take(k).collect())
            .unwrap_or_default();
        let anchor = chosen
            .first()
            .and_then(|&i| tokens.positions[i])
            .unwrap_or(obs.proprio.ee_pos);
        for i in nearest(tokens, anchor, &chosen) {
            if chosen.len() >= k {
                break;
            }
            chosen.push(i);
        }
        chosen
    }

    /// The ablations' selection: the entity tokens nearest the hand.
    pub fn select_by_proximity(&self, tokens: &Tokens, obs: &Observation, k: usize) -> Vec<usize> {
        nearest(tokens, obs.proprio.ee_pos, &[])
            .into_iter()
            .take(k)
            .collect()
    }

    fn push_tokens(&self, out: &mut Vec<f32>, tokens: &Tokens, idx: &[usize], slots: usize) {
        let d = self.d();
        for s in 0..slots {
            match idx.get(s) {
                Some(&i) => out.extend_from_slice(tokens.row(i)),
                None => out.extend(std::iter::repeat_n(0.0, d)),
            }
        }
    }

    fn onehot(&self, out: &mut Vec<f32>, i: Option<usize>) {
        let start = out.len();
        out.extend(std::iter::repeat_n(0.0, self.vocab.len()));
        if let Some(i) = i {
            out[start + i] = 1.0;
        }
    }

    /// The classifier row for pointer context `m` (the step being executed) and the next
    /// step, if any.
    pub fn classifier_row(
        &self,
        tokens: &Tokens,
        obs: &Observation,
        cur: &StepFeatures,
        next: Option<&StepFeatures>,
    ) -> Vec<f32> {
        let mut row = Vec::with_capacity(self.classifier_width());
        row.extend(tokens.pooled());
        row.extend(proprio_for(&obs.proprio, self.arch.proprio));
        self.onehot(&mut row, Some(cur.op));
        self.onehot(&mut row, next.map(|n| n.op));
        row.extend_from_slice(&cur.arg_symbols);
        self.push_tokens(&mut row, tokens, &cur.arg_tokens, self.arch.max_args);
        debug_assert_eq!(row.len(), self.classifier_width());
        row
    }

    /// The solver row with the pointer at `m` of a plan of `plan_len` steps (`step` is the
    /// active step's features; `None` for an empty plan or the flat policy).
    pub fn solver_row(
        &self,
        tokens: &Tokens,
        obs: &Observation,
        step: Option<&StepFeatures>,
        m: usize,
        plan_len: usize,
    ) -> Vec<f32> {
        let l = self.solver_layout();
        let mut row = Vec::with_capacity(l.width());
        if self.arch.variant == Variant::NsVla {
            self.onehot(&mut row, Some(step.map(|s| s.op).unwrap_or(0)));
            match step {
                Some(s) => row.extend_from_slice(&s.arg_symbols),
                None => row.extend(std::iter::repeat_n(0.0, self.arch.max_args * 2 * self.e())),
            }
        }
        let k = self.k();
        let sel = match self.arch.variant {
            Variant::NsVla => self.select_for_primitive(step, tokens, obs, k),
            _ => self.select_by_proximity(tokens, obs, k),
        };
        self.push_tokens(&mut row, tokens, &sel, k);
        if self.arch.solver_pooled {
            row.extend(tokens.pooled());
        }
        row.extend(proprio_for(&obs.proprio, self.arch.proprio));
        if self.arch.variant == Variant::NoPrimCond {
            let slots = self.arch.max_plan;
            let start = row.len();
            row.extend(std::iter::repeat_n(0.0, slots + 1));
            row[start + m.min(slots - 1)] = 1.0;
            row[start + slots] = if plan_len > 0 {
                m as f32 / plan_len as f32
            } else {
                0.0
            };
        }
        debug_assert_eq!(row.len(), l.width());
        row
    }

    /// Step features of every step of `plan` in the scene of `obs`.
    pub fn plan_steps(&self, plan: &Plan, tokens: &Tokens, obs: &Observation) -> Vec<StepFeatures> {
        plan.steps
            .iter()
            .map(|s| self.step(s, tokens, obs))
            .collect()
    }
}

/// Entity tokens by distance to `anchor` (ties by index), excluding `skip`.
fn nearest(tokens: &Tokens, anchor: [f32; 3], skip: &[usize]) -> Vec<usize> {
    let mut c: Vec<(f32, usize)> = (0..tokens.len())
        .filter(|i| !skip.contains(i))
        .filter_map(|i| {
            tokens.positions[i].map(|p| {
                let d = (0..3).map(|j| (p[j] - anchor[j]).powi(2)).sum::<f32>();
                (if d.is_finite() { d } else { f32::MAX }, i)
            })
        })
        .collect();
    c.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    c.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obs::ObjectObs;
    use crate::policy::encode::{ObjectCentricEncoder, TOKEN_DIM};

    fn scene() -> Observation {
        let o = |name: &str, cat: &str, x: f32| ObjectObs {
            name: name.into(),
            category: cat.into(),
            pos: [x, 0.0, 0.0],
            ..Default::default()
        };
        Observation {
            objects: vec![
                o("basket_1", "basket", 0.5),
                o("milk_1", "milk", 0.0),
                o("butter_1", "butter", 0.45),
                o("ketchup_1", "ketchup", 0.9),
            ],
            ..Default::default()
        }
    }
    fn step(op: &str, args: &[(&str, &str)]) -> Step {
        let mut m = serde_json::Map::new();
        for (k, v) in args {
            m.insert(k.to_string(), serde_json::Value::String(v.to_string()));
        }
        Step {
            op: op.into(),
            args: m,
            span: None,
            pre: vec![],
            effects: vec![],
            inserted: None,
        }
    }

    #[test]
    fn selection_puts_arguments_first_then_their_neighbours() {
        let enc = ObjectCentricEncoder::default();
        let arch = ArchConfig {
            top_k: 3,
            ..Default::default()
        };
        let vocab = OpVocab::new(["pick", "place_in"]);
        let f = Featurizer {
            encoder: &enc,
            arch: &arch,
            vocab: &vocab,
        };
        let obs = scene();
        let t = enc.encode(&obs, "put the milk in the basket");
        let s = f.step(
            &step(
                "place_in",
                &[
                    ("object", "milk_1"),
                    ("container", "basket_1_contain_region"),
                ],
            ),
            &t,
            &obs,
        );
        assert_eq!(s.op, 2);
        assert_eq!(s.arg_tokens, vec![1, 0]);
        // milk at x=0 is the anchor; butter (0.45) is nearer to it than ketchup (0.9).
        assert_eq!(f.select_for_primitive(Some(&s), &t, &obs, 3), vec![1, 0, 2]);
        assert_eq!(&s.arg_symbols[..16], enc.symbol("milk").as_slice());
        assert_eq!(&s.arg_symbols[16..32], &[0.0; 16]);
        assert_eq!(&s.arg_symbols[32..48], enc.symbol("basket").as_slice());
        assert_eq!(
            &s.arg_symbols[48..64],
            enc.symbol("contain_region").as_slice()
        );
        // Proximity to the hand (at the origin) for the ablations.
        assert_eq!(f.select_by_proximity(&t, &obs, 2), vec![1, 2]);
    }

    #[test]
    fn rows_have_the_declared_widths_for_every_variant() {
        let enc = ObjectCentricEncoder::default();
        let vocab = OpVocab::new(["pick", "place_in", "open"]);
        let obs = scene();
        let t = enc.encode(&obs, "put the milk in the basket");
        for variant in [Variant::NsVla, Variant::Flat, Variant::NoPrimCond] {
            let arch = ArchConfig {
                variant,
                ..Default::default()
            };
            let f = Featurizer {
                encoder: &enc,
                arch: &arch,
                vocab: &vocab,
            };
            let s = f.step(&step("pick", &[("object", "milk_1")]), &t, &obs);
            assert_eq!(
                f.solver_row(&t, &obs, Some(&s), 1, 2).len(),
                f.solver_layout().width()
            );
            assert_eq!(f.solver_standardise().len(), f.solver_layout().width());
            assert_eq!(
                f.classifier_row(&t, &obs, &s, None).len(),
                f.classifier_width()
            );
            assert_eq!(f.classifier_standardise().len(), f.classifier_width());
        }
        let arch = ArchConfig::default();
        let f = Featurizer {
            encoder: &enc,
            arch: &arch,
            vocab: &vocab,
        };
        assert_eq!(
            f.solver_layout().ctx.1 - f.solver_layout().ctx.0,
            (4 + 2) * TOKEN_DIM
        );
    }

    #[test]
    fn unknown_ops_map_to_unk() {
        let v = OpVocab::new(["pick", "pick", "close"]);
        assert_eq!(v.ops, vec!["<unk>", "close", "pick"]);
        assert_eq!(v.index("teleport"), 0);
    }

    #[test]
    fn stats_standardise_only_marked_columns() {
        let rows = vec![1.0, 5.0, 3.0, 5.0];
        let s = Stats::fit(&rows, 2, &[true, true]);
        assert_eq!(s.mean, vec![2.0, 5.0]);
        assert_eq!(s.std, vec![1.0, 1.0], "constant column only centred");
        let s = Stats::fit(&rows, 2, &[false, true]);
        let mut r = vec![1.0, 5.0];
        s.apply(&mut r);
        assert_eq!(r, vec![1.0, 0.0]);
        let mut big = vec![1e9, 5.0];
        s.apply(&mut big);
        assert_eq!(big[0], 1e9f32.min(NORM_CLAMP));
    }
}
