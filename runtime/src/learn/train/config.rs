//! The training configuration (`nsvlac train --config FILE` reads it as JSON) and its
//! validation. Every field has a default; unknown fields are refused.

use super::augment::AugmentConfig;
use super::corrective::{CorrectiveConfig, Displace, PointerCorrective};
use crate::policy::controller::Execution;
use crate::policy::features::{ArchConfig, ProprioMode};
use crate::policy::EncoderConfig;
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_support::hash::fnv1a;
use serde::{Deserialize, Serialize};

/// Which stay-frames supervise the classifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Negatives {
    /// Every step of the active segment.
    All,
    /// Only the last `w·H` steps of the active segment (the paper's end window).
    Window,
}

/// Which weights of the run become `model.safetensors`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Keep {
    /// The period with the lowest held-out solver L2 (the training L2 without held-out data).
    #[default]
    BestHeldout,
    /// The weights after the last epoch (`last.safetensors` too).
    Last,
}

impl Keep {
    fn is_default(&self) -> bool {
        *self == Keep::default()
    }
}

/// Training hyper-parameters (`--config FILE` takes this as JSON; absent fields default).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    pub arch: ArchConfig,
    pub encoder: EncoderConfig,
    pub epochs: usize,
    pub batch_size: usize,
    pub lr: f64,
    /// Final learning rate as a fraction of `lr` (cosine decay).
    pub lr_final: f64,
    pub weight_decay: f64,
    /// Global gradient-norm bound (0 disables clipping).
    pub clip: f64,
    pub seed: u64,
    /// Demonstrations per task used for training.
    pub shots: usize,
    /// Segment-end window w, in decisions (w·H control steps).
    pub window: usize,
    pub negatives: Negatives,
    /// Held-out evaluation and checkpoint period, in epochs.
    pub eval_every: usize,
    /// Fallback held-out fraction when no extra demonstration exists (0 disables).
    pub heldout_fraction: f64,
    /// Weight of the log-std NLL term.
    pub std_loss: f64,
    /// Standard deviation of Gaussian noise added to the standardised solver and
    /// classifier inputs during training (0 disables).
    pub input_noise: f64,
    /// Weight of the gripper head's binary cross-entropy (with `arch.gripper_head`).
    pub gripper_loss: f64,
    /// The execution written into the checkpoint as its default (`eval`/`run` without
    /// execution flags); absent: the paper's open-loop chunks. Not used by training.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub execution: Option<Execution>,
    /// Consistent layout augmentation of the training rows (absent: none).
    #[serde(skip_serializing_if = "AugmentConfig::is_off")]
    pub augment: AugmentConfig,
    /// Corrective rows off the demonstrated path (absent: none).
    #[serde(skip_serializing_if = "CorrectiveConfig::is_off")]
    pub corrective: CorrectiveConfig,
    /// Displaced `stay` rows for the pointer classifier (absent: none).
    #[serde(skip_serializing_if = "PointerCorrective::is_off")]
    pub pointer_corrective: PointerCorrective,
    /// Which weights become `model.safetensors` (absent: the best held-out L2).
    #[serde(skip_serializing_if = "Keep::is_default")]
    pub keep: Keep,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            arch: ArchConfig::default(),
            encoder: EncoderConfig::default(),
            epochs: 200,
            batch_size: 256,
            lr: 1e-3,
            lr_final: 0.05,
            weight_decay: 1e-4,
            clip: 1.0,
            seed: 0,
            shots: 1,
            window: 3,
            negatives: Negatives::All,
            eval_every: 10,
            heldout_fraction: 0.1,
            std_loss: 0.1,
            input_noise: 0.0,
            gripper_loss: 0.5,
            execution: None,
            augment: AugmentConfig::default(),
            corrective: CorrectiveConfig::default(),
            pointer_corrective: PointerCorrective::default(),
            keep: Keep::default(),
        }
    }
}

impl TrainConfig {
    pub fn validate(&self) -> Result<(), Diagnostic> {
        let bad = |m: &str| Err(Diagnostic::new(Code::TrainConfig, m.to_string()));
        let a = &self.arch;
        if a.horizon == 0 || a.horizon > 64 {
            return bad("`arch.horizon` must be between 1 and 64");
        }
        if a.top_k == 0 || a.flat_k == 0 || a.max_args == 0 || a.max_plan == 0 {
            return bad(
                "`arch.top_k`, `arch.flat_k`, `arch.max_args` and `arch.max_plan` must be positive",
            );
        }
        if a.d_embed == 0 || a.solver_hidden == 0 || a.cls_hidden == 0 {
            return bad("network widths must be positive");
        }
        if self.batch_size == 0 || self.shots == 0 || self.eval_every == 0 {
            return bad("`batch_size`, `shots` and `eval_every` must be positive");
        }
        if self.lr <= 0.0 || !self.lr.is_finite() || !(0.0..=1.0).contains(&self.lr_final) {
            return bad("`lr` must be positive and `lr_final` in [0, 1]");
        }
        if !(self.input_noise >= 0.0 && self.input_noise.is_finite())
            || !(self.std_loss >= 0.0 && self.std_loss.is_finite())
            || !(self.gripper_loss >= 0.0 && self.gripper_loss.is_finite())
        {
            return bad(
                "`input_noise`, `std_loss` and `gripper_loss` must be finite and non-negative",
            );
        }
        let g = &self.augment;
        if g.copies == 0
            || g.copies > 64
            || !(g.shift >= 0.0 && g.shift.is_finite())
            || !(g.yaw >= 0.0 && g.yaw.is_finite())
        {
            return bad("`augment.copies` must be between 1 and 64, `augment.shift` and `augment.yaw` finite and non-negative");
        }
        if !g.is_off() && a.proprio != ProprioMode::Hand {
            return bad("`augment` moves the layout but not the arm's joint angles: it needs `arch.proprio = \"hand\"`");
        }
        let c = &self.corrective;
        if c.copies > 64
            || !(c.shift >= 0.0 && c.shift.is_finite())
            || !(c.lift >= 0.0 && c.lift.is_finite())
            || c.steps == 0
            || c.steps > a.horizon
        {
            return bad("`corrective.copies` must be at most 64, `corrective.shift` and `corrective.lift` finite and non-negative, `corrective.steps` between 1 and `arch.horizon`");
        }
        if !c.is_off() && c.displace == Displace::Hand && a.proprio != ProprioMode::Hand {
            return bad("`corrective.displace = \"hand\"` moves the hand but not the arm's joint angles: it needs `arch.proprio = \"hand\"`");
        }
        if !c.is_off() && c.displace == Displace::Object && c.lift != 0.0 {
            return bad("`corrective.lift` only applies to `corrective.displace = \"hand\"` (an object stays on its support)");
        }
        if !c.is_off() && a.variant == crate::policy::features::Variant::Flat {
            return bad("`corrective` needs the plan's steps to find each step's goal entity: not with `arch.variant = \"flat\"`");
        }
        let pc = &self.pointer_corrective;
        if pc.copies > 64
            || !(pc.min_shift >= 0.0 && pc.min_shift.is_finite())
            || !(pc.max_shift >= pc.min_shift && pc.max_shift.is_finite())
        {
            return bad("`pointer_corrective.copies` must be at most 64 and `0 <= pointer_corrective.min_shift <= pointer_corrective.max_shift`, finite");
        }
        if !pc.is_off() && !a.variant.uses_pointer() {
            return bad("`pointer_corrective` trains the pointer classifier: the variant has none");
        }
        if !(0.0..0.5).contains(&self.heldout_fraction) {
            return bad("`heldout_fraction` must be in [0, 0.5)");
        }
        if let Some(e) = &self.execution {
            if e.replan_every == 0 || e.replan_every > a.horizon {
                return bad("`execution.replan_every` must be between 1 and `arch.horizon`");
            }
            if e.ensemble.is_some_and(|k| !(k >= 0.0 && k.is_finite())) {
                return bad("`execution.ensemble` must be finite and non-negative");
            }
            if e.grip_close_above
                .is_some_and(|g| !(-1.0..=1.0).contains(&g))
            {
                return bad("`execution.grip_close_above` must be in [-1, 1]");
            }
        }
        Ok(())
    }

    /// Hash of everything but `epochs` (a resumed run may extend the epoch count).
    pub fn fingerprint(&self) -> String {
        let mut c = self.clone();
        c.epochs = 0;
        format!(
            "{:016x}",
            fnv1a(serde_json::to_string(&c).unwrap_or_default().as_bytes())
        )
    }

    /// The learning rate after `step` of `total` optimiser steps (cosine decay from `lr`
    /// to `lr · lr_final`).
    pub fn lr_at(&self, step: u64, total: u64) -> f64 {
        let p = if total == 0 {
            1.0
        } else {
            (step as f64 / total as f64).min(1.0)
        };
        self.lr
            * (self.lr_final
                + (1.0 - self.lr_final) * 0.5 * (1.0 + (std::f64::consts::PI * p).cos()))
    }
}
