//! The update (Eq. bar of the paper): H-GRPO on the pointer classifier, chunk-level AWR on
//! the solver, each anchored to the frozen behaviour-cloning policy by a closed-form KL.
//!
//! - **Pointer**: per task group of `G` rollouts, `z_i = (R^h_i − μ_G)/(σ_G + ε)`,
//!   `w^h_i = G·softmax(z)_i` (the paper's exponentiated, normalised weight, mean 1) and the
//!   advantage `A_i = w^h_i − 1`: the same expected gradient as `w^h_i` (the score function
//!   has mean zero) with less variance, and 0 for a group whose returns are all equal
//!   (no signal; such groups are counted and carry only the KL term). Loss per decision
//!   where the pointer had a choice: `−A_i log π^h(u_t) + β_KL KL(π^h ‖ π^h_BC)`, the KL of
//!   the two-way softmax in closed form, averaged over decisions.
//! - **Solver**: chunk advantage `Â_t = G^l_t − b(task, m_t)` (reward-to-go of `r^l` minus
//!   a running per-(task, step) baseline), standardised over the batch, `w^l_t =
//!   min(exp(Â_t/β_l), clip)` normalised to mean 1; loss `Σ w^l_t ‖μ(e_t) − A_t‖₁ / Σ w^l_t`
//!   (mean over the executed dimensions) plus `λ_KL^l · KL(π^l ‖ π^l_BC)` per dimension,
//!   closed form for Gaussians with the same (frozen, clamped) σ: `(μ − μ_BC)² / 2σ²`.
//!   The log-std is not updated: it is the exploration noise, clamped, and a learnable one
//!   drifts to its clamp.
//! - **Flat baseline** (`flat`): one trajectory-level advantage for both factors, the
//!   standardised task return `z_i` of the group (binary success; no segment reward, no
//!   shaping), on the pointer's log-probabilities and as the AWR weight `exp(z_i/β_l)` of
//!   every chunk of the rollout; groups with equal returns are dropped from both.

use crate::policy::nn::{clip_grad_norm, AdamW};
use crate::policy::Policy;
use candle_core::{Device, Tensor, D};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub type Result<T> = candle_core::Result<T>;

const EPS: f64 = 1e-6;

/// Update hyper-parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UpdateConfig {
    /// KL weight of the pointer to the BC classifier (the paper's β_KL).
    pub beta_kl: f64,
    /// AWR temperature β_l.
    pub beta_awr: f64,
    /// Upper bound of an AWR weight before normalisation.
    pub awr_clip: f64,
    /// KL weight of the solver to the BC solver (per action dimension).
    pub solver_kl: f64,
    /// λ_l: weight of the solver loss (the factors have disjoint parameters, so it scales
    /// the solver's step only through the optimiser's normalisation, i.e. barely; kept for
    /// the paper's form).
    pub lambda_l: f64,
    pub lr_pointer: f64,
    pub lr_solver: f64,
    pub weight_decay: f64,
    /// Full-batch gradient steps per iteration and factor.
    pub steps: usize,
    /// Global gradient-norm bound (0 disables).
    pub clip: f64,
    /// Weight of the running baseline's previous value (EMA).
    pub baseline_decay: f64,
}

impl Default for UpdateConfig {
    fn default() -> Self {
        UpdateConfig {
            beta_kl: 0.05,
            beta_awr: 1.0,
            awr_clip: 20.0,
            solver_kl: 0.05,
            lambda_l: 1.0,
            lr_pointer: 1e-4,
            lr_solver: 3e-5,
            weight_decay: 0.0,
            steps: 4,
            clip: 1.0,
            baseline_decay: 0.9,
        }
    }
}

/// The standardised returns `z_i` of a group; `None` when they are all equal.
pub fn standardise(returns: &[f64]) -> Option<Vec<f64>> {
    let n = returns.len().max(1) as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let var = returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n;
    let sd = var.sqrt();
    if sd < 1e-9 {
        return None;
    }
    Some(returns.iter().map(|r| (r - mean) / (sd + EPS)).collect())
}

/// The pointer advantages of a group: `G·softmax(z) − 1` (hierarchical) or `z` (flat);
/// zeros for a group without signal. Returns the advantages and whether the group had
/// signal.
pub fn group_advantages(returns: &[f64], flat: bool) -> (Vec<f64>, bool) {
    let Some(z) = standardise(returns) else {
        return (vec![0.0; returns.len()], false);
    };
    if flat {
        return (z, true);
    }
    let max = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = z.iter().map(|v| (v - max).exp()).collect();
    let s: f64 = e.iter().sum();
    let g = returns.len() as f64;
    (e.iter().map(|v| g * v / s - 1.0).collect(), true)
}

/// AWR weights: `min(exp(a/β), clip)`, normalised to mean 1 (zeros stay zero).
pub fn awr_weights(adv: &[f64], beta: f64, clip: f64) -> Vec<f64> {
    let w: Vec<f64> = adv
        .iter()
        .map(|a| (a / beta.max(EPS)).exp().min(clip))
        .collect();
    let mean = w.iter().sum::<f64>() / w.len().max(1) as f64;
    w.iter().map(|v| v / mean.max(1e-12)).collect()
}

/// Standardises values over the batch (mean 0, std 1; all zeros when constant).
pub fn standardise_batch(v: &[f64]) -> Vec<f64> {
    standardise(v).unwrap_or_else(|| vec![0.0; v.len()])
}

/// The running per-(task, step) baselines of the solver's advantage.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Baselines {
    pub values: BTreeMap<(String, usize), f64>,
}

impl Baselines {
    pub fn get(&self, task: &str, m: usize) -> Option<f64> {
        self.values.get(&(task.to_string(), m)).copied()
    }
    /// Moves the baseline of each key towards the mean of this iteration's returns.
    pub fn update(&mut self, samples: &[(String, usize, f64)], decay: f64) {
        let mut sums: BTreeMap<(String, usize), (f64, usize)> = BTreeMap::new();
        for (t, m, g) in samples {
            let e = sums.entry((t.clone(), *m)).or_insert((0.0, 0));
            e.0 += g;
            e.1 += 1;
        }
        for (k, (s, n)) in sums {
            let mean = s / n as f64;
            let v = self.values.entry(k).or_insert(mean);
            *v = decay * *v + (1.0 - decay) * mean;
        }
    }
}

/// Everything the update consumes, in rows.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// Pointer decisions with a choice: standardised classifier rows, the decision taken
    /// (1 = advance) and its advantage.
    pub cls_rows: Vec<f32>,
    pub cls_width: usize,
    pub cls_taken: Vec<u8>,
    pub cls_adv: Vec<f32>,
    /// Solver decisions: standardised rows, executed chunks (normalised), the mask of the
    /// executed dimensions, the AWR weight, and `1 / 2σ²` per output dimension.
    pub sol_rows: Vec<f32>,
    pub sol_width: usize,
    pub targets: Vec<f32>,
    pub mask: Vec<f32>,
    pub sol_w: Vec<f32>,
    pub inv_2var: Vec<f32>,
}

impl Batch {
    pub fn pointer_decisions(&self) -> usize {
        self.cls_taken.len()
    }
    pub fn solver_decisions(&self) -> usize {
        self.sol_w.len()
    }
}

/// Losses and KLs of one update (KLs measured after the last step).
#[derive(Clone, Debug, Default, Serialize)]
pub struct UpdateStats {
    pub pointer_loss: f64,
    pub solver_loss: f64,
    /// Mean KL(π^h ‖ π^h_BC) over the batch's pointer decisions.
    pub kl_pointer: f64,
    /// Mean KL(π^l ‖ π^l_BC) per action dimension over the batch's chunks.
    pub kl_solver: f64,
    /// Mean entropy of the pointer's {stay, advance} distribution (nats).
    pub pointer_entropy: f64,
    pub pointer_grad_norm: f64,
    pub solver_grad_norm: f64,
}

/// The two optimisers of the RL stage (the encoder is frozen; the solver's log-std too).
pub struct Optimisers {
    pub pointer: Option<AdamW>,
    pub solver: AdamW,
}

impl Optimisers {
    pub fn new(policy: &Policy, cfg: &UpdateConfig) -> Result<Self> {
        let pointer = if policy.classifier.is_some() {
            Some(AdamW::new(
                policy.vars_with_prefix("classifier."),
                cfg.lr_pointer,
                cfg.weight_decay,
            )?)
        } else {
            None
        };
        let mut sv = policy.vars_with_prefix("solver.");
        sv.retain(|k, _| !k.ends_with("log_std"));
        Ok(Optimisers {
            pointer,
            solver: AdamW::new(sv, cfg.lr_solver, cfg.weight_decay)?,
        })
    }
}

fn tensor(v: &[f32], rows: usize, cols: usize) -> Result<Tensor> {
    Tensor::from_vec(v.to_vec(), (rows, cols), &Device::Cpu)
}

/// Pointer log-probabilities and KL terms over the batch rows.
fn pointer_terms(
    policy: &Policy,
    rows: &Tensor,
    anchor_lp: &Tensor,
    taken: &Tensor,
    temperature: f64,
) -> Result<(Tensor, Tensor, Tensor)> {
    let lp = policy.pointer_log_probs(rows, temperature)?;
    let p = lp.exp()?;
    let kl = (&p * (&lp - anchor_lp)?)?.sum(D::Minus1)?;
    let ent = (&p * &lp)?.sum(D::Minus1)?.neg()?;
    let lp_taken = (&lp * taken)?.sum(D::Minus1)?;
    Ok((lp_taken, kl, ent))
}

/// Runs the pointer and solver updates on `batch`; `anchor` is the frozen BC policy.
pub fn update(
    policy: &Policy,
    anchor: &Policy,
    opts: &mut Optimisers,
    batch: &Batch,
    cfg: &UpdateConfig,
    temperature: f64,
) -> Result<UpdateStats> {
    let mut stats = UpdateStats::default();
    // Pointer (H-GRPO).
    let np = batch.pointer_decisions();
    if let (Some(opt), true) = (opts.pointer.as_mut(), np > 0) {
        let rows = tensor(&batch.cls_rows, np, batch.cls_width)?;
        let anchor_lp = anchor.pointer_log_probs(&rows, temperature)?.detach();
        let onehot: Vec<f32> = batch
            .cls_taken
            .iter()
            .flat_map(|&a| if a == 1 { [0.0, 1.0] } else { [1.0, 0.0] })
            .collect();
        let taken = tensor(&onehot, np, 2)?;
        let adv = Tensor::from_vec(batch.cls_adv.clone(), np, &Device::Cpu)?;
        for _ in 0..cfg.steps {
            let (lp_taken, kl, _) = pointer_terms(policy, &rows, &anchor_lp, &taken, temperature)?;
            let pg = (lp_taken * &adv)?.mean_all()?.neg()?;
            let loss = (pg + (kl.mean_all()? * cfg.beta_kl)?)?;
            stats.pointer_loss = loss.to_scalar::<f32>()? as f64;
            let mut grads = loss.backward()?;
            stats.pointer_grad_norm = clip_grad_norm(&mut grads, opt.vars(), cfg.clip)?;
            opt.step(&grads)?;
        }
        let (_, kl, ent) = pointer_terms(policy, &rows, &anchor_lp, &taken, temperature)?;
        stats.kl_pointer = kl.mean_all()?.to_scalar::<f32>()? as f64;
        stats.pointer_entropy = ent.mean_all()?.to_scalar::<f32>()? as f64;
    }
    // Solver (AWR with a KL trust region).
    let ns = batch.solver_decisions();
    if ns > 0 {
        let out = batch.targets.len() / ns;
        let rows = tensor(&batch.sol_rows, ns, batch.sol_width)?;
        let targets = tensor(&batch.targets, ns, out)?;
        let mask = tensor(&batch.mask, ns, out)?;
        let w = Tensor::from_vec(batch.sol_w.clone(), (ns, 1), &Device::Cpu)?;
        let inv_2var = Tensor::from_vec(batch.inv_2var.clone(), out, &Device::Cpu)?;
        let anchor_mean = anchor.solver.forward(&rows)?.mean.detach();
        let denom_w = (batch.sol_w.iter().map(|&v| v as f64).sum::<f64>()).max(1e-12);
        let executed = batch.mask.iter().map(|&v| v as f64).sum::<f64>().max(1.0);
        let kl_of = |mean: &Tensor| -> Result<Tensor> {
            (mean - &anchor_mean)?
                .sqr()?
                .broadcast_mul(&inv_2var)?
                .sum_all()?
                / (ns * out) as f64
        };
        for _ in 0..cfg.steps {
            let mean = policy.solver.forward(&rows)?.mean;
            let l1 = ((&mean - &targets)?.abs()? * &mask)?;
            // Σ_t w_t · mean over executed dims of |μ − A|.
            let per_row_dims = executed / ns as f64;
            let awr = ((l1.broadcast_mul(&w)?.sum_all()? / denom_w)? / per_row_dims)?;
            let loss = ((awr * cfg.lambda_l)? + (kl_of(&mean)? * cfg.solver_kl)?)?;
            stats.solver_loss = loss.to_scalar::<f32>()? as f64;
            let mut grads = loss.backward()?;
            stats.solver_grad_norm = clip_grad_norm(&mut grads, opts.solver.vars(), cfg.clip)?;
            opts.solver.step(&grads)?;
        }
        let mean = policy.solver.forward(&rows)?.mean;
        stats.kl_solver = kl_of(&mean)?.to_scalar::<f32>()? as f64;
    }
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_group_with_equal_returns_has_no_advantage() {
        let (a, signal) = group_advantages(&[1.0; 8], false);
        assert!(!signal && a.iter().all(|&v| v == 0.0));
        let (a, signal) = group_advantages(&[0.0; 4], true);
        assert!(!signal && a.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn hierarchical_weights_are_exponentiated_and_centred() {
        let (a, signal) = group_advantages(&[0.0, 0.0, 1.0, 2.0], false);
        assert!(signal);
        assert!(a.iter().sum::<f64>().abs() < 1e-9, "mean of w^h is 1");
        assert!(a[3] > a[2] && a[2] > a[1] && a[0] == a[1]);
        let (z, _) = group_advantages(&[0.0, 0.0, 1.0, 2.0], true);
        assert!(z.iter().sum::<f64>().abs() < 1e-9);
        assert!((z.iter().map(|v| v * v).sum::<f64>() / 4.0 - 1.0).abs() < 1e-4);
    }

    #[test]
    fn awr_weights_are_clipped_and_normalised() {
        let w = awr_weights(&[0.0, 10.0, -1.0], 1.0, 20.0);
        assert!((w.iter().sum::<f64>() / 3.0 - 1.0).abs() < 1e-12);
        assert!((w[1] / w[0] - 20.0).abs() < 1e-9, "clipped at 20: {w:?}");
        assert!(w[2] < w[0]);
    }

    #[test]
    fn baselines_follow_the_returns() {
        let mut b = Baselines::default();
        b.update(&[("t".into(), 0, 1.0), ("t".into(), 0, 3.0)], 0.5);
        assert_eq!(b.get("t", 0), Some(2.0));
        b.update(&[("t".into(), 0, 4.0)], 0.5);
        assert_eq!(b.get("t", 0), Some(3.0));
        assert_eq!(b.get("t", 1), None);
    }
}
