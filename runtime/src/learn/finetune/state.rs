//! The fine-tuner's checkpoint: everything a run needs to continue bit for bit, written
//! atomically after every iteration.
//!
//! `OUT/` holds
//! - `anchor/` (`config.json` + `model.safetensors`): the frozen BC policy, written once;
//! - `rl-NNNN.safetensors`: after iteration `NNNN`, the policy's weights (`w.*`), both
//!   optimisers' moments (`opt_h.*`, `opt_s.*`), the prototype buffers (`proto.K`, one
//!   `(n, FEATURE_DIM)` tensor per key), the solver baselines and the task sampler's
//!   success-rate estimates (F64);
//! - `finetune.json` ([`StateFile`]): the configuration, the task keys, the iteration
//!   count, the optimisers' step counts, the names of the prototype and baseline keys,
//!   and the file name and FNV-1a hash of the `rl-NNNN` file;
//! - `finetune_log.jsonl`, one [`LogLine`] per iteration (rewritten whole; lines past the
//!   committed iteration are dropped on resume);
//! - `config.json` + `model.safetensors`: the current policy as a normal checkpoint.
//!
//! The files of `OUT/` (and those of `OUT/anchor/`) are one set each, written as a unit
//! through the same code path as `train` ([`crate::files::begin_set`]): an iteration's files
//! are staged and committed together, the previous `rl-*` file leaves the set with that
//! commit, and a run killed at any moment resumes from the last committed iteration.
//! `--resume` verifies the set against its manifest first (E0959).
//!
//! The run's RNG state is its seed and iteration counter (`sampling`'s derived seeds).

use super::rewards::Prototypes;
use super::sampling::TaskStats;
use super::update::{Baselines, Optimisers};
use super::{FinetuneConfig, LogLine};
use crate::files;
use crate::policy::checkpoint::{self, load_tensors, stage_tensors};
use crate::policy::Policy;
use candle_core::{DType, Device, Tensor};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_support::unit::Mode;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

pub const STATE_FILE: &str = "finetune.json";
pub const LOG_FILE: &str = "finetune_log.jsonl";
pub const ANCHOR_DIR: &str = "anchor";
pub const FORMAT: &str = "nsvla.finetune-state/1";

/// A run in memory.
pub struct RunState {
    pub config: FinetuneConfig,
    pub tasks: Vec<String>,
    /// Iterations completed.
    pub iteration: usize,
    pub policy: Arc<Policy>,
    pub anchor: Arc<Policy>,
    pub opt: Optimisers,
    pub protos: Prototypes,
    pub baselines: Baselines,
    pub stats: TaskStats,
    pub log: Vec<LogLine>,
}

/// `finetune.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateFile {
    pub format: String,
    pub config: FinetuneConfig,
    pub tasks: Vec<String>,
    pub iteration: usize,
    pub state: String,
    pub state_fnv1a: String,
    pub pointer_steps: u64,
    pub solver_steps: u64,
    pub prototype_keys: Vec<(String, usize)>,
    pub baseline_keys: Vec<(String, usize)>,
    pub visits: Vec<u32>,
}

fn ce(e: candle_core::Error) -> Diagnostic {
    Diagnostic::new(
        Code::Internal,
        format!("cannot serialise the RL state: {e}"),
    )
}

/// Whether `out` holds a run (after finishing a commit that was interrupted there).
pub fn exists(out: &Path) -> Result<bool, Diagnostic> {
    if out.is_dir() {
        files::recover_set(out)?;
    }
    Ok(out.join(STATE_FILE).is_file())
}

fn mkdir(dir: &Path) -> Result<(), Diagnostic> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Diagnostic::new(
            Code::IoWrite,
            format!("cannot create `{}`: {e}", dir.display()),
        )
    })
}

/// The policy the run trains, from its start checkpoint: the same weights and config, less
/// the config's `execution`. The collector executes the paper's open-loop chunks whatever
/// the checkpoint names (RL mode), so the fine-tuned checkpoint's default execution is
/// open loop too: an ensembled or receding-horizon default chosen for the BC start would
/// otherwise carry over to weights that were never trained under it. The anchor keeps it.
pub fn trained(mut start: Policy) -> Policy {
    start.config.execution = None;
    start
}

/// Writes the frozen anchor to `OUT/anchor/`.
pub fn save_anchor(out: &Path, anchor: &Policy) -> Result<(), Diagnostic> {
    mkdir(out)?;
    checkpoint::save(anchor, &out.join(ANCHOR_DIR), "model.safetensors")
}

fn state_name(iteration: usize) -> String {
    format!("rl-{iteration:04}.safetensors")
}

/// Saves the run after its last completed iteration (see the module docs for the order).
pub fn save(out: &Path, st: &RunState) -> Result<(), Diagnostic> {
    mkdir(out)?;
    let mut t: HashMap<String, Tensor> = HashMap::new();
    for (k, v) in &st.policy.vars {
        t.insert(format!("w.{k}"), v.as_tensor().clone());
    }
    if let Some(p) = &st.opt.pointer {
        t.extend(p.state_tensors("opt_h."));
    }
    t.extend(st.opt.solver.state_tensors("opt_s."));
    let mut prototype_keys = Vec::new();
    for (i, (key, buf)) in st.protos.buffers.iter().enumerate() {
        let dim = buf.front().map_or(0, |v| v.len());
        let flat: Vec<f32> = buf.iter().flat_map(|v| v.iter().copied()).collect();
        t.insert(
            format!("proto.{i}"),
            Tensor::from_vec(flat, (buf.len(), dim), &Device::Cpu).map_err(ce)?,
        );
        prototype_keys.push(key.clone());
    }
    let baseline_keys: Vec<(String, usize)> = st.baselines.values.keys().cloned().collect();
    if !baseline_keys.is_empty() {
        let v: Vec<f64> = st.baselines.values.values().copied().collect();
        let n = v.len();
        t.insert(
            "baselines".into(),
            Tensor::from_vec(v, n, &Device::Cpu).map_err(ce)?,
        );
    }
    let n = st.stats.sr.len();
    t.insert(
        "sampler.sr".into(),
        Tensor::from_vec(st.stats.sr.clone(), n, &Device::Cpu).map_err(ce)?,
    );
    let name = state_name(st.iteration);
    // The set is exactly this iteration's files: the previous `rl-*` leaves it.
    let w = files::begin_set(out, Mode::Replace)?;
    let hash = stage_tensors(&w, &name, &t)?;
    checkpoint::stage(&st.policy, &w, "model.safetensors")?;
    let mut log = String::new();
    for l in &st.log {
        log.push_str(&serde_json::to_string(l).unwrap_or_default());
        log.push('\n');
    }
    files::stage(&w, LOG_FILE, log.as_bytes())?;
    let file = StateFile {
        format: FORMAT.into(),
        config: st.config.clone(),
        tasks: st.tasks.clone(),
        iteration: st.iteration,
        state: name.clone(),
        state_fnv1a: hash,
        pointer_steps: st.opt.pointer.as_ref().map_or(0, |p| p.step_t),
        solver_steps: st.opt.solver.step_t,
        prototype_keys,
        baseline_keys,
        visits: st.stats.visits.clone(),
    };
    let text = serde_json::to_string_pretty(&file)
        .map_err(|e| Diagnostic::new(Code::Internal, e.to_string()))?;
    files::stage(&w, STATE_FILE, text.as_bytes())?;
    files::commit(w).map(drop)
}

fn corrupt(out: &Path, what: impl std::fmt::Display) -> Diagnostic {
    Diagnostic::new(
        Code::CheckpointCorrupt,
        format!(
            "the fine-tuning state in `{}` is damaged: {what}",
            out.display()
        ),
    )
    .with_help("start again in a new --out directory")
}

fn vec_of<T: candle_core::WithDType>(
    t: &HashMap<String, Tensor>,
    key: &str,
    out: &Path,
) -> Result<Vec<T>, Diagnostic> {
    t.get(key)
        .ok_or_else(|| corrupt(out, format!("`{key}` is missing")))?
        .to_vec1::<T>()
        .map_err(|e| corrupt(out, e))
}

/// Reads the log of a run directory.
pub fn read_log(out: &Path) -> Result<Vec<LogLine>, Diagnostic> {
    let path = out.join(LOG_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointRead,
            format!("cannot read `{}`: {e}", path.display()),
        )
    })?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).map_err(|e| corrupt(out, e)))
        .collect()
}

/// Loads a run from `out` (written by [`save`]) for `--resume`.
pub fn load(out: &Path, tasks: &[String]) -> Result<RunState, Diagnostic> {
    files::verify_set(out, "fine-tuning run")?;
    let path = out.join(STATE_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Diagnostic::new(
            Code::CheckpointRead,
            format!("cannot read `{}`: {e}", path.display()),
        )
    })?;
    let file: StateFile = serde_json::from_str(&text).map_err(|e| corrupt(out, e))?;
    if file.format != FORMAT {
        return Err(corrupt(
            out,
            format!("format `{}` is not `{FORMAT}`", file.format),
        ));
    }
    if file.tasks != tasks {
        return Err(Diagnostic::new(
            Code::CheckpointMismatch,
            format!("`{}` was fine-tuned on another suite", out.display()),
        )
        .with_help("resume with the same --suite"));
    }
    let (t, hash) = load_tensors(&out.join(&file.state))?;
    if hash != file.state_fnv1a {
        return Err(corrupt(
            out,
            format!("`{}` does not match its hash", file.state),
        ));
    }
    let anchor = checkpoint::load(&out.join(ANCHOR_DIR))?;
    let weights: HashMap<String, Tensor> = t
        .iter()
        .filter_map(|(k, v)| k.strip_prefix("w.").map(|k| (k.to_string(), v.clone())))
        .collect();
    let policy = trained(checkpoint::from_parts(anchor.config.clone(), weights, out)?);
    let mut opt = Optimisers::new(&policy, &file.config.update).map_err(ce)?;
    let mut errors = Vec::new();
    if let Some(p) = opt.pointer.as_mut() {
        errors.extend(p.load_state("opt_h.", &t, file.pointer_steps));
    }
    errors.extend(opt.solver.load_state("opt_s.", &t, file.solver_steps));
    if let Some(e) = errors.first() {
        return Err(corrupt(out, e));
    }
    let mut protos = Prototypes::new(file.config.prototype_cap);
    for (i, key) in file.prototype_keys.iter().enumerate() {
        let rows = t
            .get(&format!("proto.{i}"))
            .ok_or_else(|| corrupt(out, format!("prototypes {i} are missing")))?
            .to_dtype(DType::F32)
            .and_then(|x| x.to_vec2::<f32>())
            .map_err(|e| corrupt(out, e))?;
        for r in rows {
            protos.push(&key.0, key.1, r);
        }
    }
    let mut baselines = Baselines::default();
    if !file.baseline_keys.is_empty() {
        let v = vec_of::<f64>(&t, "baselines", out)?;
        if v.len() != file.baseline_keys.len() {
            return Err(corrupt(out, "baselines and their keys differ in number"));
        }
        baselines.values = file.baseline_keys.iter().cloned().zip(v).collect();
    }
    let sr = vec_of::<f64>(&t, "sampler.sr", out)?;
    if sr.len() != tasks.len() || file.visits.len() != tasks.len() {
        return Err(corrupt(
            out,
            "the task sampler's state has the wrong length",
        ));
    }
    let mut stats = TaskStats::new(tasks.len(), file.config.sample_floor);
    stats.sr = sr;
    stats.visits = file.visits.clone();
    let mut log = read_log(out).unwrap_or_default();
    log.retain(|l| l.iteration < file.iteration);
    Ok(RunState {
        config: file.config,
        tasks: file.tasks,
        iteration: file.iteration,
        policy: Arc::new(policy),
        anchor: Arc::new(anchor),
        opt,
        protos,
        baselines,
        stats,
        log,
    })
}
