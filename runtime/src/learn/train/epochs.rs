//! The epoch loop shared by the solver and the classifier: a seeded permutation per epoch,
//! mini-batches with Gaussian input noise from a seeded stream, the cosine learning rate,
//! global-norm gradient clipping and an AdamW step. What differs between the two networks
//! is their [`Objective`].

use super::config::TrainConfig;
use super::examples::Examples;
use crate::policy::nn::{clip_grad_norm, weighted_cross_entropy, AdamW};
use crate::policy::pointer::Classifier;
use crate::policy::solver::Solver;
use candle_core::{Device, Tensor};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::ops::Range;

/// The loss of one network on a batch.
pub trait Objective {
    /// Names the network in error messages.
    fn name(&self) -> &'static str;
    /// Salts of the batch permutation and input-noise streams (distinct per network).
    fn salts(&self) -> Salts;
    /// The loss to minimise and the figure reported as the training loss.
    fn loss(
        &self,
        inputs: &Tensor,
        targets: &Tensor,
        weights: &Tensor,
    ) -> candle_core::Result<(Tensor, Tensor)>;
}

#[derive(Clone, Copy)]
pub struct Salts {
    pub permutation: u64,
    pub noise: u64,
}

/// Behaviour cloning of the chunk: masked L2 between the mean chunk and the target, plus
/// `std_loss` times a Gaussian NLL that trains the log-std only (the mean detached).
/// Reports the L2.
pub struct SolverObjective<'a> {
    pub solver: &'a dyn Solver,
    pub std_loss: f64,
    /// Weight of the gripper head's masked binary cross-entropy (with a gripper head:
    /// the targets then carry `H` close labels after the chunk).
    pub gripper_loss: f64,
}

/// Mean binary cross-entropy of `logits` against 0/1 `targets` over the entries where
/// `mask` is 1 (softplus form, stable for any logit).
pub fn masked_bce(logits: &Tensor, targets: &Tensor, mask: &Tensor) -> candle_core::Result<Tensor> {
    let softplus = (logits.relu()? + (logits.abs()?.neg()?.exp()? + 1.0)?.log()?)?;
    let per = (softplus - (targets * logits)?)?;
    let denom = mask.sum_all()?.to_scalar::<f32>()?.max(1.0) as f64;
    (per * mask)?.sum_all()? / denom
}

impl Objective for SolverObjective<'_> {
    fn name(&self) -> &'static str {
        "solver"
    }
    fn salts(&self) -> Salts {
        Salts {
            permutation: 0x501,
            noise: 0x7015e,
        }
    }
    fn loss(&self, x: &Tensor, y: &Tensor, mask: &Tensor) -> candle_core::Result<(Tensor, Tensor)> {
        let dist = self.solver.forward(x)?;
        let chunk = dist.mean.dim(1)?;
        let bce = match &dist.close_logits {
            Some(l) => {
                let h = l.dim(1)?;
                Some(masked_bce(
                    l,
                    &y.narrow(1, chunk, h)?,
                    &mask.narrow(1, chunk, h)?,
                )?)
            }
            None => None,
        };
        let (y, mask) = (&y.narrow(1, 0, chunk)?, &mask.narrow(1, 0, chunk)?);
        let denom = mask.sum_all()?.to_scalar::<f32>()?.max(1.0) as f64;
        let err = (&dist.mean - y)?;
        let l2 = ((err.sqr()? * mask)?.sum_all()? / denom)?;
        let z2 = (dist.mean.detach() - y)?
            .sqr()?
            .broadcast_mul(&(&dist.log_std * -2.0)?.exp()?)?;
        let nll = (((z2 * 0.5)?.broadcast_add(&dist.log_std)? * mask)?.sum_all()? / denom)?;
        let mut loss = (&l2 + (nll * self.std_loss)?)?;
        if let Some(bce) = bce {
            loss = (loss + (bce * self.gripper_loss)?)?;
        }
        Ok((loss, l2))
    }
}

/// Weighted cross-entropy of the pointer classifier's `{stay, advance}` logits.
pub struct ClassifierObjective<'a> {
    pub classifier: &'a Classifier,
}

impl Objective for ClassifierObjective<'_> {
    fn name(&self) -> &'static str {
        "classifier"
    }
    fn salts(&self) -> Salts {
        Salts {
            permutation: 0xc1a,
            noise: 0xc7015e,
        }
    }
    fn loss(&self, x: &Tensor, y: &Tensor, w: &Tensor) -> candle_core::Result<(Tensor, Tensor)> {
        let loss = weighted_cross_entropy(&self.classifier.forward(x)?, y, w)?;
        Ok((loss.clone(), loss))
    }
}

/// Trains `objective` with `opt` over `epochs` of `data`; `total_steps` is the length of the
/// whole run's learning-rate schedule. Returns the mean reported loss of the last epoch.
pub fn run_epochs(
    objective: &dyn Objective,
    opt: &mut AdamW,
    data: &Examples,
    cfg: &TrainConfig,
    epochs: Range<usize>,
    total_steps: u64,
) -> candle_core::Result<f64> {
    let salts = objective.salts();
    let mut last = 0.0;
    for epoch in epochs {
        let perm = epoch_permutation(cfg.seed, salts.permutation, epoch, data.len);
        let mut noise_rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ salts.noise ^ epoch as u64);
        let (mut sum, mut count) = (0.0, 0usize);
        for batch in perm.chunks(cfg.batch_size) {
            opt.lr = cfg.lr_at(opt.step_t, total_steps);
            let idx = Tensor::from_slice(batch, batch.len(), &Device::Cpu)?;
            let x = with_noise(data.inputs.index_select(&idx, 0)?, cfg, &mut noise_rng)?;
            let (loss, reported) = objective.loss(
                &x,
                &data.targets.index_select(&idx, 0)?,
                &data.weights.index_select(&idx, 0)?,
            )?;
            let mut grads = loss.backward()?;
            clip_grad_norm(&mut grads, opt.vars(), cfg.clip)?;
            opt.step(&grads)?;
            let v = reported.to_scalar::<f32>()? as f64;
            if !v.is_finite() {
                candle_core::bail!("non-finite {} loss at epoch {epoch}", objective.name());
            }
            sum += v * batch.len() as f64;
            count += batch.len();
        }
        last = sum / count.max(1) as f64;
    }
    Ok(last)
}

fn epoch_permutation(seed: u64, salt: u64, epoch: usize, n: usize) -> Vec<u32> {
    let mut idx: Vec<u32> = (0..n as u32).collect();
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed ^ salt ^ (epoch as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    idx.shuffle(&mut rng);
    idx
}

/// Adds N(0, input_noise²) to a batch (Box-Muller on a seeded stream).
fn with_noise(x: Tensor, cfg: &TrainConfig, rng: &mut ChaCha8Rng) -> candle_core::Result<Tensor> {
    if cfg.input_noise <= 0.0 {
        return Ok(x);
    }
    use rand::Rng;
    let n = x.elem_count();
    let s = cfg.input_noise as f32;
    let noise: Vec<f32> = (0..n)
        .map(|_| {
            let u1: f32 = rng.random_range(f32::EPSILON..1.0);
            let u2: f32 = rng.random_range(0.0..1.0);
            s * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f32::consts::PI * u2).cos()
        })
        .collect();
    let noise = Tensor::from_vec(noise, x.shape(), x.device())?;
    x + noise
}
