//! The learned neuro-symbolic policy: frozen perception ([`encode`]), the plan pointer and
//! its classifier g_φ ([`pointer`]), the chunked solver π_l ([`solver`]), the input rows
//! that connect them ([`features`]), checkpoints ([`checkpoint`]) and the
//! [`crate::control::Controller`] that interprets a plan IR with them ([`controller`]).
//!
//! Invariants:
//! - the encoder is frozen: nothing in training touches it; its identity is in the checkpoint;
//! - the pointer only moves by [`pointer::PlanPointer::update`] (Eq. 5): never back, at most
//!   one slot per decision;
//! - every network input is standardised with the training split's statistics, stored in
//!   the checkpoint next to the weights;
//! - decisions are deterministic given the observation (sampling takes an explicit seed).

pub mod checkpoint;
pub mod controller;
pub mod encode;
pub mod features;
pub mod nn;
pub mod pointer;
pub mod relative;
pub mod solver;
/// Test fixture only (a synthetic kinematic world), not part of the public API.
#[cfg(test)]
pub(crate) mod toy;

use crate::obs::{Action, Observation, ACTION_DIM};
use candle_core::{Device, Tensor, Var};
use encode::{Encoder, ObjectCentricEncoder, Tokens};
use features::{ArchConfig, Featurizer, OpVocab, Stats, StepFeatures, Variant};
use nn::Builder;
use pointer::Classifier;
use serde::{Deserialize, Serialize};
use solver::{MlpChunkSolver, Solver};
use std::collections::BTreeMap;

/// Version of the checkpoint format.
pub const FORMAT: &str = "nsvla.policy/1";

/// Everything a checkpoint's `config.json` holds besides the weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyConfig {
    pub format: String,
    pub arch: ArchConfig,
    pub encoder: EncoderConfig,
    /// The primitive vocabulary (index 0 `<unk>`).
    pub vocab: OpVocab,
    /// Object categories seen in training (for reports; unseen ones still encode).
    pub categories: Vec<String>,
    pub classifier_stats: Stats,
    pub solver_stats: Stats,
    /// Per action dimension (7), shared over the chunk.
    pub action_stats: Stats,
    /// File name of the weights next to the config, and an FNV-1a hash of its bytes.
    pub weights: String,
    pub weights_fnv1a: String,
    /// Free-form training record (seed, shots, epochs, losses, demo fingerprint).
    #[serde(default)]
    pub training: serde_json::Value,
    /// How the checkpoint executes by default (`eval` and `run` without execution flags):
    /// the settings it was validated with. Absent: the paper's open-loop chunks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution: Option<controller::Execution>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    pub kind: String,
    pub seed: u64,
}

pub const OBJECT_CENTRIC: &str = "object-centric-state/v1";
/// The layout-invariant encoder ([`relative::RelativeEncoder`]): entities relative to the
/// hand, no world positions.
pub const RELATIVE: &str = "object-centric-relative/v1";

impl EncoderConfig {
    pub fn build(&self) -> Option<Box<dyn Encoder>> {
        match self.kind.as_str() {
            OBJECT_CENTRIC => Some(Box::new(ObjectCentricEncoder { seed: self.seed })),
            RELATIVE => Some(Box::new(relative::RelativeEncoder { seed: self.seed })),
            _ => None,
        }
    }
}

impl Default for EncoderConfig {
    fn default() -> Self {
        EncoderConfig {
            kind: OBJECT_CENTRIC.into(),
            seed: ObjectCentricEncoder::default().seed,
        }
    }
}

/// The networks of a policy, built from a config (fresh or from loaded tensors).
pub struct Policy {
    pub config: PolicyConfig,
    pub encoder: Box<dyn Encoder>,
    pub classifier: Option<Classifier>,
    pub solver: Box<dyn Solver>,
    pub vars: BTreeMap<String, Var>,
}

/// Times of one decision, in µs, for benchmarks.
#[derive(Clone, Copy, Debug, Default)]
pub struct DecisionTiming {
    pub encode_us: f64,
    pub classifier_us: f64,
    pub solver_us: f64,
}

impl Policy {
    /// Builds the networks; returns them with any load problems found by the builder.
    pub fn build(config: PolicyConfig, mut b: Builder) -> Result<(Policy, Vec<String>), String> {
        let encoder = config
            .encoder
            .build()
            .ok_or_else(|| format!("unknown encoder `{}`", config.encoder.kind))?;
        let (cls_w, layout) = {
            let f = Featurizer {
                encoder: encoder.as_ref(),
                arch: &config.arch,
                vocab: &config.vocab,
            };
            (f.classifier_width(), f.solver_layout())
        };
        let a = &config.arch;
        let err = |e: candle_core::Error| e.to_string();
        let classifier = if a.variant.uses_pointer() {
            Some(Classifier::new(&mut b, cls_w, a.cls_hidden).map_err(err)?)
        } else {
            None
        };
        let solver = MlpChunkSolver::new(
            &mut b,
            layout,
            a.horizon,
            a.d_embed,
            a.solver_hidden,
            a.solver_blocks,
            a.gripper_head,
        )
        .map_err(err)?;
        let (vars, mut errors) = b.finish();
        if config.solver_stats.mean.len() != layout.width() {
            errors.push(format!(
                "solver statistics have {} columns, the solver reads {}",
                config.solver_stats.mean.len(),
                layout.width()
            ));
        }
        if a.variant.uses_pointer() && config.classifier_stats.mean.len() != cls_w {
            errors.push(format!(
                "classifier statistics have {} columns, the classifier reads {}",
                config.classifier_stats.mean.len(),
                cls_w
            ));
        }
        if config.action_stats.mean.len() != ACTION_DIM {
            errors.push(format!(
                "action statistics have {} columns, actions have {ACTION_DIM}",
                config.action_stats.mean.len()
            ));
        }
        Ok((
            Policy {
                config,
                encoder,
                classifier,
                solver: Box::new(solver),
                vars,
            },
            errors,
        ))
    }

    pub fn featurizer(&self) -> Featurizer<'_> {
        Featurizer {
            encoder: self.encoder.as_ref(),
            arch: &self.config.arch,
            vocab: &self.config.vocab,
        }
    }

    pub fn variant(&self) -> Variant {
        self.config.arch.variant
    }

    /// The checkpoint's default execution (its config's `execution`, the paper's open-loop
    /// chunks where it names none), with `replan_every` clamped to `1..=H`.
    pub fn execution(&self) -> controller::Execution {
        let h = self.config.arch.horizon.max(1);
        let mut e = self
            .config
            .execution
            .clone()
            .unwrap_or_else(|| controller::Execution::open_loop(h));
        e.replan_every = e.replan_every.clamp(1, h);
        e
    }

    /// The classifier's input row, standardised, for the pointer at the step `cur` (next
    /// step `next`): what [`Policy::pointer_logits`] feeds g_φ (the RL stage records it).
    pub fn classifier_input(
        &self,
        tokens: &Tokens,
        obs: &Observation,
        cur: &StepFeatures,
        next: Option<&StepFeatures>,
    ) -> Vec<f32> {
        let mut row = self.featurizer().classifier_row(tokens, obs, cur, next);
        self.config.classifier_stats.apply(&mut row);
        row
    }

    /// `[stay, advance]` logits for the pointer at the step `cur` (next step `next`).
    pub fn pointer_logits(
        &self,
        tokens: &Tokens,
        obs: &Observation,
        cur: &StepFeatures,
        next: Option<&StepFeatures>,
    ) -> candle_core::Result<[f32; 2]> {
        if self.classifier.is_none() {
            return Ok([1.0, 0.0]);
        }
        self.logits_of_row(&self.classifier_input(tokens, obs, cur, next))
    }

    /// `[stay, advance]` logits of one standardised classifier row (`[1, 0]` without a
    /// classifier: the flat variant never advances).
    pub fn logits_of_row(&self, row: &[f32]) -> candle_core::Result<[f32; 2]> {
        let Some(cls) = &self.classifier else {
            return Ok([1.0, 0.0]);
        };
        let x = Tensor::from_vec(row.to_vec(), (1, row.len()), &Device::Cpu)?;
        let l = cls.forward(&x)?.flatten_all()?.to_vec1::<f32>()?;
        Ok([l[0], l[1]])
    }

    /// Log-probabilities `(B, 2)` of the pointer's masked {stay, advance} distribution,
    /// `log softmax(logits / temperature)`, for standardised classifier rows `(B, width)`,
    /// differentiable in the classifier's parameters. Only meaningful where both slots are
    /// admissible (elsewhere the pointer has no choice and no probability to learn).
    pub fn pointer_log_probs(
        &self,
        rows: &Tensor,
        temperature: f64,
    ) -> candle_core::Result<Tensor> {
        let Some(cls) = &self.classifier else {
            candle_core::bail!(
                "the {} policy has no pointer classifier",
                self.variant().as_str()
            );
        };
        let logits = (cls.forward(rows)? / temperature.max(1e-6))?;
        candle_nn::ops::log_softmax(&logits, candle_core::D::Minus1)
    }

    /// The solver's input row, standardised, with the pointer at `m` of a plan of
    /// `plan_len` steps: what [`Policy::chunk_normalised`] feeds π_l.
    pub fn solver_input(
        &self,
        tokens: &Tokens,
        obs: &Observation,
        step: Option<&StepFeatures>,
        m: usize,
        plan_len: usize,
    ) -> Vec<f32> {
        let mut row = self.featurizer().solver_row(tokens, obs, step, m, plan_len);
        self.config.solver_stats.apply(&mut row);
        row
    }

    /// The mean chunk (and the log-std), in normalised action space, for one solver row.
    pub fn chunk_normalised(
        &self,
        tokens: &Tokens,
        obs: &Observation,
        step: Option<&StepFeatures>,
        m: usize,
        plan_len: usize,
    ) -> candle_core::Result<(Vec<f32>, Vec<f32>)> {
        self.chunk_of_row(&self.solver_input(tokens, obs, step, m, plan_len))
    }

    /// The mean chunk and the log-std of one standardised solver row. With a gripper
    /// head its decision is written into the mean's gripper dimensions: closed (+1) where
    /// its logit is positive, otherwise the regressed opening, at most
    /// [`GRIPPER_OPEN_MAX`].
    pub fn chunk_of_row(&self, row: &[f32]) -> candle_core::Result<(Vec<f32>, Vec<f32>)> {
        let x = Tensor::from_vec(row.to_vec(), (1, row.len()), &Device::Cpu)?;
        let d = self.solver.forward(&x)?;
        let mut mean = d.mean.flatten_all()?.to_vec1::<f32>()?;
        if let Some(l) = &d.close_logits {
            self.apply_gripper_decision(&mut mean, &l.flatten_all()?.to_vec1::<f32>()?);
        }
        Ok((mean, d.log_std.to_vec1::<f32>()?))
    }

    /// Sets the gripper dimension of each step of a normalised chunk from the head's
    /// close logits (see [`Policy::chunk_of_row`]).
    fn apply_gripper_decision(&self, mean: &mut [f32], close_logits: &[f32]) {
        let g = ACTION_DIM - 1;
        let stats = &self.config.action_stats;
        let (m, s) = (stats.mean[g], stats.std[g]);
        let closed = (1.0 - m) / s;
        let open_max = (GRIPPER_OPEN_MAX - m) / s;
        for (a, l) in mean.chunks_exact_mut(ACTION_DIM).zip(close_logits) {
            a[g] = if *l > 0.0 { closed } else { a[g].min(open_max) };
        }
    }

    /// The parameters whose names start with `prefix` (`classifier.`, `solver.`).
    pub fn vars_with_prefix(&self, prefix: &str) -> BTreeMap<String, Var> {
        self.vars
            .iter()
            .filter(|(k, _)| k.starts_with(prefix))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect()
    }

    /// Normalises executed (clipped) actions back into the solver's output space: the
    /// inverse of [`Policy::actions_from_normalised`] on the action box.
    pub fn normalised_from_actions(&self, actions: &[Action]) -> Vec<f32> {
        let mut out = Vec::with_capacity(actions.len() * ACTION_DIM);
        for a in actions {
            let mut v = *a;
            self.config.action_stats.apply(&mut v);
            out.extend_from_slice(&v);
        }
        out
    }

    /// Denormalises a chunk and clips it to the action box.
    pub fn actions_from_normalised(&self, chunk: &[f32]) -> Vec<Action> {
        chunk
            .chunks_exact(ACTION_DIM)
            .map(|a| {
                let mut v = [0f32; ACTION_DIM];
                v.copy_from_slice(a);
                self.config.action_stats.invert(&mut v);
                for x in &mut v {
                    *x = if x.is_finite() {
                        x.clamp(-1.0, 1.0)
                    } else {
                        0.0
                    };
                }
                v
            })
            .collect()
    }
}

/// The largest gripper command taken from the regression when the gripper head says
/// "open" (a regressed value near +1 would otherwise close it part of the way).
pub const GRIPPER_OPEN_MAX: f32 = 0.5;

impl Policy {
    /// A policy with freshly initialised weights and identity normalisation (for tests and
    /// benchmarks of the decision path; it has learned nothing).
    pub fn untrained(arch: ArchConfig, vocab: OpVocab, seed: u64) -> Policy {
        let encoder = EncoderConfig::default();
        let enc = encoder.build().expect("default encoder");
        let (cw, sw) = {
            let f = Featurizer {
                encoder: enc.as_ref(),
                arch: &arch,
                vocab: &vocab,
            };
            (f.classifier_width(), f.solver_layout().width())
        };
        let config = PolicyConfig {
            format: FORMAT.into(),
            arch,
            encoder,
            vocab,
            categories: Vec::new(),
            classifier_stats: Stats::identity(cw),
            solver_stats: Stats::identity(sw),
            action_stats: Stats::identity(ACTION_DIM),
            weights: String::new(),
            weights_fnv1a: String::new(),
            training: serde_json::Value::Null,
            execution: None,
        };
        let (p, errors) =
            Policy::build(config, Builder::init(seed)).expect("default encoder exists");
        debug_assert!(errors.is_empty(), "{errors:?}");
        p
    }
}
