//! Checkpoints: a directory with `config.json` ([`PolicyConfig`]) and the weights it names
//! (safetensors), written as one unit ([`crate::files::begin_set`]: staged, then a
//! `MANIFEST` renamed into place as the commit point), so an interrupted save leaves the
//! previous checkpoint or the new one, never a mix. The config records a hash of the
//! weights' bytes, so a config never points at weights it was not written with. Every
//! failure to load is a diagnostic: E0950 (missing), E0951 (corrupt), E0952 (mismatched),
//! never a panic.

use super::nn::Builder;
use super::{Policy, PolicyConfig, FORMAT};
use crate::files::{self, write_atomic, write_error};
use candle_core::{Device, Tensor};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_support::hash::fnv1a;
use nsvla_support::unit::{Mode, Writer};
use std::collections::HashMap;
use std::path::Path;

pub const CONFIG_FILE: &str = "config.json";

/// Stages tensors as the safetensors file `name` of the set `w`; returns the FNV-1a hash of
/// its bytes.
pub fn stage_tensors(
    w: &Writer,
    name: &str,
    tensors: &HashMap<String, Tensor>,
) -> Result<String, Diagnostic> {
    let bytes =
        safetensors::serialize(tensors, None).map_err(|e| write_error(&w.dir().join(name), e))?;
    files::stage(w, name, &bytes)?;
    Ok(format!("{:016x}", fnv1a(&bytes)))
}

/// Reads safetensors, mapping failures to E0950 / E0951. Returns the tensors and the hash.
pub fn load_tensors(path: &Path) -> Result<(HashMap<String, Tensor>, String), Diagnostic> {
    let bytes = std::fs::read(path).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointRead,
            format!("cannot read `{}`: {e}", path.display()),
        )
        .with_help("train a policy with `nsvlac train --demos DIR --out DIR`")
    })?;
    let hash = format!("{:016x}", fnv1a(&bytes));
    let tensors = candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointCorrupt,
            format!("`{}` is not a valid safetensors file", path.display()),
        )
        .with_note(e.to_string())
        .with_help("the file may be truncated; retrain, or resume from another checkpoint")
    })?;
    Ok((tensors, hash))
}

/// Saves `policy` into `dir` (created if needed) as one unit: weights and `config.json`.
pub fn save(policy: &Policy, dir: &Path, weights_name: &str) -> Result<(), Diagnostic> {
    let w = files::begin_set(dir, Mode::Update)?;
    stage(policy, &w, weights_name)?;
    files::commit(w).map(drop)
}

/// Stages `policy` into the set `w` (a checkpoint inside a larger set: a training run's
/// directory): its weights as `weights_name`, and `config.json` naming them with their hash.
pub fn stage(policy: &Policy, w: &Writer, weights_name: &str) -> Result<(), Diagnostic> {
    let tensors: HashMap<String, Tensor> = policy
        .vars
        .iter()
        .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
        .collect();
    let hash = stage_tensors(w, weights_name, &tensors)?;
    let mut config = policy.config.clone();
    config.weights = weights_name.to_string();
    config.weights_fnv1a = hash;
    let text = serde_json::to_string_pretty(&config)
        .map_err(|e| Diagnostic::new(Code::Internal, e.to_string()))?;
    files::stage(w, CONFIG_FILE, text.as_bytes()).map(drop)
}

/// Writes a lone `config.json` (outside a set: tests that stage a damaged checkpoint).
pub fn write_config(dir: &Path, name: &str, config: &PolicyConfig) -> Result<(), Diagnostic> {
    let text = serde_json::to_string_pretty(config)
        .map_err(|e| Diagnostic::new(Code::Internal, e.to_string()))?;
    write_atomic(&dir.join(name), text.as_bytes())
}

/// Reads and checks a `config.json`.
pub fn read_config(path: &Path) -> Result<PolicyConfig, Diagnostic> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointRead,
            format!("cannot read the policy config `{}`: {e}", path.display()),
        )
        .with_help("`--policy` takes the directory written by `nsvlac train --out DIR`")
    })?;
    let config: PolicyConfig = serde_json::from_str(&text).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointCorrupt,
            format!("`{}` is not a valid policy config", path.display()),
        )
        .with_note(e.to_string())
    })?;
    if config.format != FORMAT {
        return Err(Diagnostic::new(
            Code::CheckpointMismatch,
            format!("checkpoint format `{}` is not `{FORMAT}`", config.format),
        )
        .with_help("retrain the policy with this version of nsvlac"));
    }
    Ok(config)
}

/// Loads a policy from `dir` (its `config.json` and the weights it names).
pub fn load(dir: &Path) -> Result<Policy, Diagnostic> {
    if dir.is_dir() {
        files::recover_set(dir)?;
    }
    let config = read_config(&dir.join(CONFIG_FILE))?;
    if config.weights.contains('/') || config.weights.contains('\\') || config.weights.is_empty() {
        return Err(Diagnostic::new(
            Code::CheckpointCorrupt,
            format!(
                "weights file name `{}` is not a plain file name",
                config.weights
            ),
        ));
    }
    let (tensors, hash) = load_tensors(&dir.join(&config.weights))?;
    if hash != config.weights_fnv1a {
        return Err(Diagnostic::new(
            Code::CheckpointMismatch,
            format!("`{}` does not belong to `{}` (hash {hash}, config expects {})", config.weights, dir.join(CONFIG_FILE).display(), config.weights_fnv1a),
        )
        .with_note("the config and the weights come from different training runs, or the weights were modified")
        .with_help("retrain, or restore both files from the same run"));
    }
    from_parts(config, tensors, dir)
}

/// Builds a policy from a config and tensors, reporting every mismatch (E0952).
pub fn from_parts(
    config: PolicyConfig,
    tensors: HashMap<String, Tensor>,
    dir: &Path,
) -> Result<Policy, Diagnostic> {
    let (policy, errors) = Policy::build(config, Builder::from_tensors(tensors)).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointMismatch,
            format!("checkpoint `{}`: {e}", dir.display()),
        )
    })?;
    if !errors.is_empty() {
        let mut d = Diagnostic::new(
            Code::CheckpointMismatch,
            format!(
                "the weights in `{}` do not fit the architecture in its config",
                dir.display()
            ),
        );
        for e in errors.iter().take(8) {
            d = d.with_note(e.clone());
        }
        if errors.len() > 8 {
            d = d.with_note(format!("... and {} more", errors.len() - 8));
        }
        return Err(
            d.with_help("retrain the policy; the config and weights must come from the same run")
        );
    }
    Ok(policy)
}
