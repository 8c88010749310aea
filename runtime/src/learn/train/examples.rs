//! From raw rows to the standardised tensors the networks train on: the statistics are fit
//! on the training split only and stored in the checkpoint; actions are standardised per
//! dimension over the unmasked chunk targets.

use super::config::TrainConfig;
use super::rows::{build_rows, class_weights, Rows};
use super::split::Split;
use crate::learn::demo::Episode;
use crate::obs::ACTION_DIM;
use crate::policy::features::{Featurizer, Stats};
use candle_core::{Device, Tensor};
use nsvla_compiler::diag::{Code, Diagnostic};

/// Standardised tensors of one network's examples.
pub struct Examples {
    pub inputs: Tensor,
    pub targets: Tensor,
    /// Solver: loss mask `(N, H·7)`; classifier: sample weights `(N)`.
    pub weights: Tensor,
    pub len: usize,
}

/// The standardisation of every network input and of the actions.
pub struct Normalisation {
    pub solver: Stats,
    pub classifier: Stats,
    pub actions: Stats,
}

/// Everything the epochs train and measure on.
pub struct TrainingSet {
    pub solver: Examples,
    pub classifier: Option<Examples>,
    pub heldout_solver: Option<Examples>,
    pub heldout_classifier: Option<Examples>,
    pub solver_rows: usize,
    pub classifier_rows: usize,
}

pub fn tensor_error(e: candle_core::Error) -> Diagnostic {
    Diagnostic::new(Code::Internal, format!("tensor operation failed: {e}"))
}

fn tensor2(v: Vec<f32>, cols: usize) -> candle_core::Result<Tensor> {
    let n = v.len().checked_div(cols).unwrap_or(0);
    Tensor::from_vec(v, (n, cols), &Device::Cpu)
}

fn onehot2(labels: &[u8]) -> Vec<f32> {
    labels
        .iter()
        .flat_map(|&l| if l == 1 { [0.0, 1.0] } else { [1.0, 0.0] })
        .collect()
}

impl Normalisation {
    /// Statistics of the training rows.
    pub fn fit(f: &Featurizer, rows: &Rows) -> Normalisation {
        let sw = f.solver_layout().width();
        let cw = f.classifier_width();
        let solver = Stats::fit(&rows.solver_x, sw, &f.solver_standardise());
        let classifier = if rows.cls_y.is_empty() {
            Stats::identity(cw)
        } else {
            Stats::fit(&rows.cls_x, cw, &f.classifier_standardise())
        };
        let action_rows: Vec<f32> = rows
            .solver_y
            .chunks_exact(ACTION_DIM)
            .zip(rows.solver_mask.chunks_exact(ACTION_DIM))
            .filter(|(_, m)| m[0] > 0.0)
            .flat_map(|(a, _)| a.iter().copied())
            .collect();
        let actions = Stats::fit(&action_rows, ACTION_DIM, &[true; ACTION_DIM]);
        Normalisation {
            solver,
            classifier,
            actions,
        }
    }

    /// Takes the solver rows out of `rows`, standardised. Targets are `(N, H·7)` chunks,
    /// followed by `H` gripper-close labels when the rows have them; the weights are the
    /// matching masks.
    pub fn solver_examples(&self, rows: &mut Rows, h: usize) -> candle_core::Result<Examples> {
        let sw = self.solver.mean.len();
        self.solver.apply_rows(&mut rows.solver_x);
        for a in rows.solver_y.chunks_exact_mut(ACTION_DIM) {
            for (c, v) in a.iter_mut().enumerate() {
                *v = (*v - self.actions.mean[c]) / self.actions.std[c];
            }
        }
        let len = rows.solver_x.len() / sw;
        let chunk = h * ACTION_DIM;
        let (targets, weights, width) = if rows.solver_close.is_empty() {
            (
                std::mem::take(&mut rows.solver_y),
                std::mem::take(&mut rows.solver_mask),
                chunk,
            )
        } else {
            let join = |a: &[f32], b: &[f32]| -> Vec<f32> {
                a.chunks_exact(chunk)
                    .zip(b.chunks_exact(h))
                    .flat_map(|(x, y)| x.iter().chain(y).copied())
                    .collect()
            };
            let t = join(&rows.solver_y, &rows.solver_close);
            let w = join(&rows.solver_mask, &rows.solver_close_mask);
            (t, w, chunk + h)
        };
        Ok(Examples {
            inputs: tensor2(std::mem::take(&mut rows.solver_x), sw)?,
            targets: tensor2(targets, width)?,
            weights: tensor2(weights, width)?,
            len,
        })
    }

    /// Takes the classifier rows out of `rows`, standardised and class-weighted (`None`
    /// without any).
    pub fn classifier_examples(&self, rows: &mut Rows) -> candle_core::Result<Option<Examples>> {
        if rows.cls_y.is_empty() {
            return Ok(None);
        }
        let cw = self.classifier.mean.len();
        self.classifier.apply_rows(&mut rows.cls_x);
        let len = rows.cls_y.len();
        let w = class_weights(&rows.cls_op, &rows.cls_y);
        Ok(Some(Examples {
            inputs: tensor2(std::mem::take(&mut rows.cls_x), cw)?,
            targets: tensor2(onehot2(&rows.cls_y), 2)?,
            weights: Tensor::from_vec(w, len, &Device::Cpu)?,
            len,
        }))
    }
}

impl TrainingSet {
    /// Builds, standardises and splits the rows of `split` (on `threads` threads); returns
    /// them with the standardisation fit on the training rows.
    pub fn build(
        f: &Featurizer,
        cfg: &TrainConfig,
        split: &Split,
        heldout_source: &[&Episode],
        threads: usize,
    ) -> Result<(TrainingSet, Normalisation), Diagnostic> {
        let (train_sel, held_sel) = split.selections(cfg.heldout_fraction);
        let mut rows = build_rows(f, cfg, &split.train, train_sel, threads, true);
        let mut held = held_sel.map(|s| build_rows(f, cfg, heldout_source, s, threads, false));
        let solver_rows = rows.solver_x.len() / f.solver_layout().width().max(1);
        if solver_rows == 0 {
            return Err(Diagnostic::new(
                Code::DemosMissing,
                "the training demonstrations have no control steps",
            ));
        }
        let norm = Normalisation::fit(f, &rows);
        let h = cfg.arch.horizon;
        let classifier_rows = rows.cls_y.len();
        let solver = norm.solver_examples(&mut rows, h).map_err(tensor_error)?;
        let classifier = norm.classifier_examples(&mut rows).map_err(tensor_error)?;
        let heldout_solver = match held.as_mut() {
            Some(r) if !r.solver_x.is_empty() => {
                Some(norm.solver_examples(r, h).map_err(tensor_error)?)
            }
            _ => None,
        };
        let heldout_classifier = match held.as_mut() {
            Some(r) => norm.classifier_examples(r).map_err(tensor_error)?,
            None => None,
        };
        let set = TrainingSet {
            solver,
            classifier,
            heldout_solver,
            heldout_classifier,
            solver_rows,
            classifier_rows,
        };
        Ok((set, norm))
    }
}
