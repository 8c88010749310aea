//! What is measured after each training period: the held-out solver L2, the held-out
//! classifier cross-entropy and weighted accuracy, and the pointer's accuracy when the
//! classifier runs it along whole episodes.

use super::examples::Examples;
use crate::learn::demo::Episode;
use crate::policy::nn::weighted_cross_entropy;
use crate::policy::pointer::PlanPointer;
use crate::policy::Policy;
use candle_core::D;

/// Masked mean L2 of the solver's mean chunk on `data` (in batches of 1024).
pub fn solver_loss(policy: &Policy, data: &Examples) -> candle_core::Result<f64> {
    let mut sum = 0.0;
    let mut denom = 0.0;
    let mut s = 0;
    while s < data.len {
        let len = 1024.min(data.len - s);
        let d = policy.solver.forward(&data.inputs.narrow(0, s, len)?)?;
        let chunk = d.mean.dim(1)?;
        let mask = data.weights.narrow(0, s, len)?.narrow(1, 0, chunk)?;
        let y = data.targets.narrow(0, s, len)?.narrow(1, 0, chunk)?;
        sum += ((&d.mean - y)?.sqr()? * &mask)?
            .sum_all()?
            .to_scalar::<f32>()? as f64;
        denom += mask.sum_all()?.to_scalar::<f32>()? as f64;
        s += len;
    }
    Ok(sum / denom.max(1.0))
}

/// Weighted cross-entropy and weighted accuracy of the classifier on `data`.
pub fn classifier_metrics(policy: &Policy, data: &Examples) -> candle_core::Result<(f64, f64)> {
    let cls = policy.classifier.as_ref().expect("classifier exists");
    let logits = cls.forward(&data.inputs)?;
    let loss =
        weighted_cross_entropy(&logits, &data.targets, &data.weights)?.to_scalar::<f32>()? as f64;
    let pred = logits.argmax(D::Minus1)?.to_vec1::<u32>()?;
    let truth = data.targets.argmax(D::Minus1)?.to_vec1::<u32>()?;
    let w = data.weights.to_vec1::<f32>()?;
    let (mut ok, mut tot) = (0.0, 0.0);
    for i in 0..pred.len() {
        tot += w[i] as f64;
        if pred[i] == truth[i] {
            ok += w[i] as f64;
        }
    }
    Ok((loss, if tot > 0.0 { ok / tot } else { 0.0 }))
}

/// Runs the pointer with the classifier every H steps along held-out episodes; returns the
/// fraction of decisions where it equals the demonstration's primitive index.
pub fn pointer_rollout_accuracy(
    policy: &Policy,
    eps: &[&Episode],
) -> candle_core::Result<Option<f64>> {
    if policy.classifier.is_none() {
        return Ok(None);
    }
    let f = policy.featurizer();
    let h = policy.config.arch.horizon.max(1);
    let (mut ok, mut tot) = (0usize, 0usize);
    for ep in eps.iter().filter(|e| e.plan.steps.len() >= 2) {
        let mut ptr = PlanPointer::new(ep.plan.steps.len());
        for s in ep.steps.iter().step_by(h) {
            if ptr.can_advance() {
                let tokens = f.encoder.encode(&s.obs, &ep.plan.instruction);
                let steps = f.plan_steps(&ep.plan, &tokens, &s.obs);
                let m = ptr.get();
                ptr.update(policy.pointer_logits(&tokens, &s.obs, &steps[m], steps.get(m + 1))?);
            }
            tot += 1;
            if ptr.get() == s.primitive {
                ok += 1;
            }
        }
    }
    Ok(if tot == 0 {
        None
    } else {
        Some(ok as f64 / tot as f64)
    })
}
