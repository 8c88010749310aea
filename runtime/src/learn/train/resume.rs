//! Checkpoint and resume state: after every training period the current weights
//! (`last.safetensors`), both optimisers' moments (`optim.safetensors`) and [`TrainState`]
//! (`state.json`) are written atomically, so that `--resume` continues to exactly the bytes
//! an uninterrupted run would have written. A resumption is refused (E0952) when the
//! configuration (all but `epochs`) or the demonstrations differ from the first run's.

use super::config::TrainConfig;
use super::examples::tensor_error;
use crate::files::write_atomic;
use crate::policy::checkpoint::{load_tensors, save_tensors};
use crate::policy::nn::AdamW;
use crate::policy::{Policy, FORMAT};
use candle_core::Tensor;
use nsvla_compiler::diag::{Code, Diagnostic};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// What `--resume` needs besides the tensors.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrainState {
    pub format: String,
    pub epochs_done: usize,
    pub solver_steps: u64,
    pub classifier_steps: u64,
    pub best_heldout: Option<f64>,
    pub best_epoch: usize,
    pub config_fingerprint: String,
    pub data_fingerprint: String,
    pub config: TrainConfig,
}

pub const STATE_FILE: &str = "state.json";

/// The two optimisers of a run.
pub struct Optimisers {
    pub solver: AdamW,
    pub classifier: AdamW,
}

impl TrainState {
    /// The state of a run that has done nothing yet.
    pub fn fresh(cfg: &TrainConfig, data_fingerprint: &str) -> TrainState {
        TrainState {
            format: FORMAT.into(),
            epochs_done: 0,
            solver_steps: 0,
            classifier_steps: 0,
            best_heldout: None,
            best_epoch: 0,
            config_fingerprint: cfg.fingerprint(),
            data_fingerprint: data_fingerprint.to_string(),
            config: cfg.clone(),
        }
    }
}

fn mismatch(msg: String) -> Diagnostic {
    Diagnostic::new(Code::CheckpointMismatch, msg)
}

/// Writes the resume files of `dir`.
pub fn save_resume(
    dir: &Path,
    policy: &Policy,
    opt: &Optimisers,
    state: &TrainState,
) -> Result<(), Diagnostic> {
    let tensors: HashMap<String, Tensor> = policy
        .vars
        .iter()
        .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
        .collect();
    save_tensors(&dir.join("last.safetensors"), &tensors)?;
    let mut ot = opt.solver.state_tensors("solver_opt.");
    ot.extend(opt.classifier.state_tensors("classifier_opt."));
    save_tensors(&dir.join("optim.safetensors"), &ot)?;
    let text = serde_json::to_string_pretty(state)
        .map_err(|e| Diagnostic::new(Code::Internal, e.to_string()))?;
    write_atomic(&dir.join(STATE_FILE), text.as_bytes())
}

/// Reads the state of the run in `dir` and checks that it may continue with `cfg` on the
/// data of fingerprint `data_fp`.
fn read_state(dir: &Path, cfg: &TrainConfig, data_fp: &str) -> Result<TrainState, Diagnostic> {
    let path = dir.join(STATE_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointRead,
            format!("cannot resume: `{}` cannot be read: {e}", path.display()),
        )
        .with_help("start a fresh run without --resume")
    })?;
    let state: TrainState = serde_json::from_str(&text).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointCorrupt,
            format!("cannot resume: `{}` is corrupt", path.display()),
        )
        .with_note(e.to_string())
    })?;
    if state.format != FORMAT {
        return Err(mismatch(format!(
            "cannot resume: `{}` has format `{}`, not `{FORMAT}`",
            path.display(),
            state.format
        )));
    }
    if state.config_fingerprint != cfg.fingerprint() {
        return Err(mismatch(format!(
            "cannot resume: the training configuration differs from the one in `{}`",
            path.display()
        ))
        .with_note("only `epochs` may change between a run and its resumption")
        .with_help("pass the same --seed, --shots, --variant and --config as the first run"));
    }
    if state.data_fingerprint != data_fp {
        return Err(mismatch(format!(
            "cannot resume: the demonstrations differ from those the run in `{}` started with",
            dir.display()
        )));
    }
    if state.epochs_done > cfg.epochs {
        return Err(Diagnostic::new(
            Code::TrainConfig,
            format!(
                "cannot resume: the run already did {} epochs, more than --epochs {}",
                state.epochs_done, cfg.epochs
            ),
        ));
    }
    Ok(state)
}

/// Restores the weights and optimiser moments of the run in `dir` into `policy` and `opt`;
/// returns its state.
pub fn resume_into(
    dir: &Path,
    policy: &Policy,
    opt: &mut Optimisers,
    cfg: &TrainConfig,
    data_fp: &str,
) -> Result<TrainState, Diagnostic> {
    let state = read_state(dir, cfg, data_fp)?;
    let (tensors, _) = load_tensors(&dir.join("last.safetensors"))?;
    let mut errors = Vec::new();
    for (k, v) in &policy.vars {
        match tensors.get(k) {
            Some(t) if t.dims() == v.dims() => v.set(t).map_err(tensor_error)?,
            Some(t) => errors.push(format!(
                "`{k}` has shape {:?}, expected {:?}",
                t.dims(),
                v.dims()
            )),
            None => errors.push(format!("`{k}` is missing")),
        }
    }
    let (ot, _) = load_tensors(&dir.join("optim.safetensors"))?;
    errors.extend(
        opt.solver
            .load_state("solver_opt.", &ot, state.solver_steps),
    );
    errors.extend(
        opt.classifier
            .load_state("classifier_opt.", &ot, state.classifier_steps),
    );
    if !errors.is_empty() {
        let mut d = mismatch(format!(
            "cannot resume from `{}`: the saved tensors do not fit the model",
            dir.display()
        ));
        for e in errors.iter().take(8) {
            d = d.with_note(e.clone());
        }
        return Err(d);
    }
    Ok(state)
}
