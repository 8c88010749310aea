//! Stage I of the paper (appendix F): supervised training of the pointer classifier and
//! behaviour cloning of the chunked solver from recorded demonstrations.
//!
//! - **Data**: every control step of every training demonstration gives one solver row
//!   (teacher-forced pointer: the demonstration's own primitive index) with the next `H`
//!   clean expert actions as target (steps past the end are masked out of the loss), and
//!   classifier rows by *segment-end window supervision*: with the pointer at step `m`,
//!   the first `w·H` control steps after segment `m` ends are `advance`, the steps of
//!   segment `m` are `stay` (all of them by default, or only its last `w·H` with
//!   `negatives = "window"`). Class weights are inversely proportional to the frequency
//!   of each (primitive, label) pair.
//! - **Splits**: `shots` demonstrations per task train; the next recorded demonstration of
//!   each task (if any) is held out. Without one, every tenth one-chunk (H-step) block of each
//!   training episode is held out instead (`heldout_fraction`).
//! - **Optimisation**: AdamW, global-norm gradient clipping through the `GradStore`, cosine
//!   learning-rate decay; L2 on normalised chunks for the solver (plus a Gaussian NLL that
//!   only trains the log-std, the mean detached); weighted cross-entropy for the classifier.
//!   The two networks are independent and train on two threads (candle itself stays
//!   single-threaded).
//! - **Outputs** (in `--out`): `config.json` + `model.safetensors` (best held-out solver
//!   loss), `last.safetensors` + `optim.safetensors` + `state.json` (for `--resume`),
//!   `train_log.jsonl`. Deterministic per seed: same demos, config and seed give the same
//!   bytes, whether or not the run was interrupted and resumed.

use crate::files::write_atomic;
use crate::learn::demo::Episode;
use crate::obs::ACTION_DIM;
use crate::policy::checkpoint::{self, load_tensors, save_tensors};
use crate::policy::encode::Encoder;
use crate::policy::features::{ArchConfig, Featurizer, OpVocab, Stats, StepFeatures, Variant};
use crate::policy::nn::{clip_grad_norm, weighted_cross_entropy, AdamW, Builder};
use crate::policy::pointer::PlanPointer;
use crate::policy::{EncoderConfig, Policy, PolicyConfig, FORMAT};
use candle_core::{Device, Tensor, Var, D};
use nsvla_compiler::diag::{Code, Diagnostic, Severity};
use nsvla_support::hash::fnv1a;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which stay-frames supervise the classifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Negatives {
    /// Every step of the active segment.
    All,
    /// Only the last `w·H` steps of the active segment (the paper's end window).
    Window,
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
        {
            return bad("`input_noise` and `std_loss` must be finite and non-negative");
        }
        if !(0.0..0.5).contains(&self.heldout_fraction) {
            return bad("`heldout_fraction` must be in [0, 0.5)");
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
}

/// Reads every demonstration under `dir` (recursively, in path order): `*.nsvdemo` files
/// (the binary format `nsvlac demos` writes, [`crate::learn::demo`]), and for hand-made data also
/// `*.json` (one [`Episode`]) and `*.jsonl` (one per line); other JSON files (such as the
/// manifest `index.json`) are skipped. Malformed files are errors (E0906 for `.nsvdemo`,
/// E0953 for JSON); unsuccessful episodes are dropped.
pub fn load_demos(dir: &Path) -> Result<(Vec<Episode>, Vec<Diagnostic>), Diagnostic> {
    let mut files = Vec::new();
    collect_files(dir, &mut files).map_err(|e| {
        Diagnostic::new(
            Code::DemosMissing,
            format!(
                "cannot read the demonstration directory `{}`: {e}",
                dir.display()
            ),
        )
    })?;
    files.sort();
    let mut episodes = Vec::new();
    let mut warnings = Vec::new();
    let mut failed = 0usize;
    for f in &files {
        if f.extension()
            .is_some_and(|e| e == crate::learn::demo::EXTENSION)
        {
            let ep = crate::learn::demo::read(f)?;
            accept(ep, f, &mut episodes, &mut warnings, &mut failed);
            continue;
        }
        let text = std::fs::read_to_string(f).map_err(|e| {
            Diagnostic::new(Code::IoRead, format!("cannot read `{}`: {e}", f.display()))
        })?;
        let is_jsonl = f.extension().is_some_and(|e| e == "jsonl");
        let parse = |s: &str, line: usize| -> Result<Episode, Diagnostic> {
            serde_json::from_str::<Episode>(s).map_err(|e| {
                Diagnostic::new(
                    Code::DemosInvalid,
                    format!("`{}` is not a demonstration episode", f.display()),
                )
                .with_note(if is_jsonl {
                    format!("line {line}: {e}")
                } else {
                    e.to_string()
                })
                .with_help("demonstrations are written by `nsvlac demos`")
            })
        };
        let mut eps = Vec::new();
        if is_jsonl {
            for (i, line) in text
                .lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty())
            {
                eps.push(parse(line, i + 1)?);
            }
        } else {
            // A file that holds something else (a manifest, a plan) is not a demo.
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                Diagnostic::new(
                    Code::DemosInvalid,
                    format!("`{}` is not valid JSON", f.display()),
                )
                .with_note(e.to_string())
            })?;
            if v.get("steps").is_none() || v.get("plan").is_none() {
                continue;
            }
            eps.push(parse(&text, 1)?);
        }
        for ep in eps {
            accept(ep, f, &mut episodes, &mut warnings, &mut failed);
        }
    }
    if failed > 0 {
        warnings.push(
            Diagnostic::new(
                Code::DemosInvalid,
                format!("{failed} unsuccessful episode(s) skipped"),
            )
            .with_severity(Severity::Note),
        );
    }
    if episodes.is_empty() {
        return Err(Diagnostic::new(
            Code::DemosMissing,
            format!(
                "no successful demonstration episodes under `{}`",
                dir.display()
            ),
        )
        .with_help("record some with `nsvlac demos`"));
    }
    Ok((episodes, warnings))
}

/// Keeps a successful, well-formed episode; counts or warns about the others.
fn accept(
    ep: Episode,
    f: &Path,
    episodes: &mut Vec<Episode>,
    warnings: &mut Vec<Diagnostic>,
    failed: &mut usize,
) {
    if !ep.success {
        *failed += 1;
        return;
    }
    if let Err(why) = check_episode(&ep) {
        warnings.push(
            Diagnostic::new(
                Code::DemosInvalid,
                format!(
                    "skipping episode {} / {} (seed {}) of `{}`: {why}",
                    ep.suite,
                    ep.task,
                    ep.seed,
                    f.display()
                ),
            )
            .with_severity(Severity::Warning),
        );
        return;
    }
    episodes.push(ep);
}

fn collect_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        if p.is_dir() {
            collect_files(&p, out)?;
        } else if p
            .extension()
            .is_some_and(|e| e == "json" || e == "jsonl" || e == crate::learn::demo::EXTENSION)
        {
            out.push(p);
        }
    }
    Ok(())
}

fn check_episode(ep: &Episode) -> Result<(), String> {
    if ep.steps.is_empty() {
        return Err("no steps".into());
    }
    let m = ep.plan.steps.len();
    let mut prev = 0;
    for (i, s) in ep.steps.iter().enumerate() {
        if m > 0 && s.primitive >= m {
            return Err(format!(
                "step {i} has primitive {} but the plan has {m} steps",
                s.primitive
            ));
        }
        if s.primitive < prev {
            return Err(format!("the primitive index goes back at step {i}"));
        }
        prev = s.primitive;
        if s.action.iter().any(|a| !a.is_finite()) {
            return Err(format!("step {i} has a non-finite action"));
        }
    }
    Ok(())
}

/// Training and held-out episodes.
pub struct Split<'a> {
    pub train: Vec<&'a Episode>,
    pub heldout: Vec<&'a Episode>,
    /// With no held-out episode: every tenth H-step block of training episodes is held out.
    pub block_heldout: bool,
}

/// Length of a held-out block in control steps, in chunks of H (see [`block_is_heldout`]).
pub const HELDOUT_BLOCK_CHUNKS: usize = 1;

pub fn split(episodes: &[Episode], shots: usize, heldout_fraction: f64) -> Split<'_> {
    let mut by_task: BTreeMap<(&str, &str), Vec<&Episode>> = BTreeMap::new();
    for e in episodes {
        by_task
            .entry((e.suite.as_str(), e.task.as_str()))
            .or_default()
            .push(e);
    }
    let mut train = Vec::new();
    let mut heldout = Vec::new();
    for eps in by_task.values_mut() {
        eps.sort_by_key(|e| e.seed); // stable: file order breaks ties
        train.extend(eps.iter().take(shots));
        heldout.extend(eps.iter().skip(shots).take(1));
    }
    let block_heldout = heldout.is_empty() && heldout_fraction > 0.0;
    Split {
        train,
        heldout,
        block_heldout,
    }
}

/// Whether control step `t` of an episode lies in a held-out block: blocks are one chunk
/// (`h` steps) long, every `round(1 / fraction)`-th block is held out, and the phase is
/// shifted per episode (by `key`, a hash of its task and seed) so that short episodes
/// (LIBERO demonstrations are 40-120 steps here) still contribute held-out rows.
fn block_is_heldout(t: usize, h: usize, key: u64, fraction: f64) -> bool {
    let period = (1.0 / fraction).round().max(2.0) as usize;
    let block = t / (h.max(1) * HELDOUT_BLOCK_CHUNKS);
    (block + (key % period as u64) as usize) % period == period - 1
}

/// Raw (unnormalised) rows.
#[derive(Default)]
pub struct Rows {
    pub solver_x: Vec<f32>,
    pub solver_y: Vec<f32>,
    pub solver_mask: Vec<f32>,
    pub cls_x: Vec<f32>,
    /// 1 = advance, 0 = stay.
    pub cls_y: Vec<u8>,
    /// Primitive index of the pointer context (for class weights).
    pub cls_op: Vec<usize>,
}

impl Rows {
    fn extend(&mut self, o: Rows) {
        self.solver_x.extend(o.solver_x);
        self.solver_y.extend(o.solver_y);
        self.solver_mask.extend(o.solver_mask);
        self.cls_x.extend(o.cls_x);
        self.cls_y.extend(o.cls_y);
        self.cls_op.extend(o.cls_op);
    }
}

/// Which control steps of an episode a row set takes.
#[derive(Clone, Copy)]
pub enum Take {
    All,
    /// Steps outside / inside the held-out blocks.
    Blocks {
        heldout: bool,
        fraction: f64,
    },
}

/// First control step of each plan step's segment (`len + 1` entries, the last = T).
fn segment_starts(ep: &Episode, m: usize) -> Vec<usize> {
    let t_len = ep.steps.len();
    (0..=m)
        .map(|k| {
            if k == m {
                t_len
            } else {
                ep.steps
                    .iter()
                    .position(|s| s.primitive >= k)
                    .unwrap_or(t_len)
            }
        })
        .collect()
}

/// The rows of one episode.
pub fn episode_rows(f: &Featurizer, cfg: &TrainConfig, ep: &Episode, take: Take) -> Rows {
    let h = cfg.arch.horizon;
    let m_len = ep.plan.steps.len();
    let starts = segment_starts(ep, m_len);
    let win = cfg.window * h;
    let variant = cfg.arch.variant;
    let mut rows = Rows::default();
    let key = fnv1a(format!("{}|{}|{}", ep.suite, ep.task, ep.seed).as_bytes());
    for (t, s) in ep.steps.iter().enumerate() {
        let keep = match take {
            Take::All => true,
            Take::Blocks { heldout, fraction } => block_is_heldout(t, h, key, fraction) == heldout,
        };
        if !keep {
            continue;
        }
        let tokens = f.encoder.encode(&s.obs, &ep.plan.instruction);
        let steps: Vec<StepFeatures> = if variant == Variant::Flat {
            Vec::new()
        } else {
            f.plan_steps(&ep.plan, &tokens, &s.obs)
        };
        let p = s.primitive;
        rows.solver_x
            .extend(f.solver_row(&tokens, &s.obs, steps.get(p), p, m_len));
        for j in 0..h {
            match ep.steps.get(t + j) {
                Some(n) => {
                    rows.solver_y.extend_from_slice(&n.action);
                    rows.solver_mask
                        .extend(std::iter::repeat_n(1.0, ACTION_DIM));
                }
                None => {
                    rows.solver_y
                        .extend_from_slice(&ep.steps[ep.steps.len() - 1].action);
                    rows.solver_mask
                        .extend(std::iter::repeat_n(0.0, ACTION_DIM));
                }
            }
        }
        if !variant.uses_pointer() || m_len < 2 {
            continue;
        }
        // Stay: the pointer at the active step p (which can still advance).
        if p + 1 < m_len {
            let in_window = t + win >= starts[p + 1];
            if cfg.negatives == Negatives::All || in_window {
                rows.cls_x
                    .extend(f.classifier_row(&tokens, &s.obs, &steps[p], steps.get(p + 1)));
                rows.cls_y.push(0);
                rows.cls_op.push(steps[p].op);
            }
        }
        // Advance: a stale pointer at m < p within w·H steps of the end of segment m.
        for m in (0..p).rev() {
            if t >= starts[m + 1] + win {
                break;
            }
            rows.cls_x
                .extend(f.classifier_row(&tokens, &s.obs, &steps[m], steps.get(m + 1)));
            rows.cls_y.push(1);
            rows.cls_op.push(steps[m].op);
        }
    }
    rows
}

/// Rows of many episodes, built on `threads` threads, concatenated in episode order.
pub fn build_rows(
    f: &Featurizer,
    cfg: &TrainConfig,
    eps: &[&Episode],
    take: Take,
    threads: usize,
) -> Rows {
    let threads = threads.max(1).min(eps.len().max(1));
    let chunk = eps.len().div_ceil(threads).max(1);
    let parts: Vec<Rows> = std::thread::scope(|sc| {
        let handles: Vec<_> = eps
            .chunks(chunk)
            .map(|part| {
                sc.spawn(move || {
                    let mut r = Rows::default();
                    for ep in part {
                        r.extend(episode_rows(f, cfg, ep, take));
                    }
                    r
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("row building does not panic"))
            .collect()
    });
    let mut out = Rows::default();
    for p in parts {
        out.extend(p);
    }
    out
}

/// Inverse-frequency weights per (primitive, label) pair, mean 1 over the rows.
pub fn class_weights(ops: &[usize], labels: &[u8]) -> Vec<f32> {
    let mut counts: BTreeMap<(usize, u8), usize> = BTreeMap::new();
    for (o, l) in ops.iter().zip(labels) {
        *counts.entry((*o, *l)).or_default() += 1;
    }
    let n = ops.len() as f64;
    let k = counts.len() as f64;
    ops.iter()
        .zip(labels)
        .map(|(o, l)| (n / (k * counts[&(*o, *l)] as f64)) as f32)
        .collect()
}

/// One line of `train_log.jsonl`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct LogLine {
    pub epoch: usize,
    pub solver_steps: u64,
    pub classifier_steps: u64,
    pub lr: f64,
    pub train_solver_l2: f64,
    pub train_classifier_ce: Option<f64>,
    pub heldout_solver_l2: Option<f64>,
    pub heldout_classifier_ce: Option<f64>,
    pub heldout_classifier_acc: Option<f64>,
    /// Fraction of held-out decisions where the pointer, run by the classifier every H
    /// steps, equals the demonstration's primitive index.
    pub heldout_pointer_acc: Option<f64>,
    /// The same on the training episodes (reported instead when no episode is held out:
    /// the pointer rollout needs whole episodes).
    #[serde(default)]
    pub train_pointer_acc: Option<f64>,
    pub best: bool,
    pub elapsed_s: f64,
}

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
pub const LOG_FILE: &str = "train_log.jsonl";

/// A summary of a finished run.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct TrainReport {
    pub out: PathBuf,
    pub variant: Variant,
    pub train_episodes: usize,
    pub heldout_episodes: usize,
    pub tasks: usize,
    pub solver_rows: usize,
    pub classifier_rows: usize,
    pub parameters: usize,
    pub epochs: usize,
    pub best_epoch: usize,
    pub best_heldout_solver_l2: Option<f64>,
    pub last: Option<LogLine>,
    pub wall_s: f64,
    pub warnings: Vec<String>,
}

/// Normalised training tensors of one network.
struct Data {
    x: Tensor,
    y: Tensor,
    /// Solver: loss mask `(N, H·7)`; classifier: sample weights `(N)`.
    w: Tensor,
    n: usize,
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

fn ce(e: candle_core::Error) -> Diagnostic {
    Diagnostic::new(Code::Internal, format!("tensor operation failed: {e}"))
}

fn cosine_lr(cfg: &TrainConfig, step: u64, total: u64) -> f64 {
    let p = if total == 0 {
        1.0
    } else {
        (step as f64 / total as f64).min(1.0)
    };
    cfg.lr * (cfg.lr_final + (1.0 - cfg.lr_final) * 0.5 * (1.0 + (std::f64::consts::PI * p).cos()))
}

fn epoch_perm(seed: u64, salt: u64, epoch: usize, n: usize) -> Vec<u32> {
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

fn subset(vars: &BTreeMap<String, Var>, prefix: &str) -> BTreeMap<String, Var> {
    vars.iter()
        .filter(|(k, _)| k.starts_with(prefix))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

/// Runs the solver for `epochs` epochs; returns the mean training loss of the last epoch.
fn solver_epochs(
    policy: &Policy,
    opt: &mut AdamW,
    data: &Data,
    cfg: &TrainConfig,
    epochs: std::ops::Range<usize>,
    total_steps: u64,
) -> candle_core::Result<f64> {
    let mut last = 0.0;
    for epoch in epochs {
        let perm = epoch_perm(cfg.seed, 0x501, epoch, data.n);
        let mut noise_rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x7015e ^ epoch as u64);
        let (mut sum, mut count) = (0.0, 0usize);
        for chunk in perm.chunks(cfg.batch_size) {
            opt.lr = cosine_lr(cfg, opt.step_t, total_steps);
            let idx = Tensor::from_slice(chunk, chunk.len(), &Device::Cpu)?;
            let x = with_noise(data.x.index_select(&idx, 0)?, cfg, &mut noise_rng)?;
            let y = data.y.index_select(&idx, 0)?;
            let mask = data.w.index_select(&idx, 0)?;
            let dist = policy.solver.forward(&x)?;
            let denom = mask.sum_all()?.to_scalar::<f32>()?.max(1.0) as f64;
            let err = (&dist.mean - &y)?;
            let l2 = ((err.sqr()? * &mask)?.sum_all()? / denom)?;
            // Log-std NLL with the mean detached: trains σ only.
            let z2 = (dist.mean.detach() - &y)?
                .sqr()?
                .broadcast_mul(&(&dist.log_std * -2.0)?.exp()?)?;
            let nll = (((z2 * 0.5)?.broadcast_add(&dist.log_std)? * &mask)?.sum_all()? / denom)?;
            let loss = (&l2 + (nll * cfg.std_loss)?)?;
            let mut grads = loss.backward()?;
            clip_grad_norm(&mut grads, opt.vars(), cfg.clip)?;
            opt.step(&grads)?;
            let v = l2.to_scalar::<f32>()? as f64;
            if !v.is_finite() {
                candle_core::bail!("non-finite solver loss at epoch {epoch}");
            }
            sum += v * chunk.len() as f64;
            count += chunk.len();
        }
        last = sum / count.max(1) as f64;
    }
    Ok(last)
}

fn classifier_epochs(
    policy: &Policy,
    opt: &mut AdamW,
    data: &Data,
    cfg: &TrainConfig,
    epochs: std::ops::Range<usize>,
    total_steps: u64,
) -> candle_core::Result<f64> {
    let cls = policy
        .classifier
        .as_ref()
        .expect("classifier exists when its data does");
    let mut last = 0.0;
    for epoch in epochs {
        let perm = epoch_perm(cfg.seed, 0xc1a, epoch, data.n);
        let mut noise_rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xc7015e ^ epoch as u64);
        let (mut sum, mut count) = (0.0, 0usize);
        for chunk in perm.chunks(cfg.batch_size) {
            opt.lr = cosine_lr(cfg, opt.step_t, total_steps);
            let idx = Tensor::from_slice(chunk, chunk.len(), &Device::Cpu)?;
            let logits = cls.forward(&with_noise(
                data.x.index_select(&idx, 0)?,
                cfg,
                &mut noise_rng,
            )?)?;
            let loss = weighted_cross_entropy(
                &logits,
                &data.y.index_select(&idx, 0)?,
                &data.w.index_select(&idx, 0)?,
            )?;
            let mut grads = loss.backward()?;
            clip_grad_norm(&mut grads, opt.vars(), cfg.clip)?;
            opt.step(&grads)?;
            let v = loss.to_scalar::<f32>()? as f64;
            if !v.is_finite() {
                candle_core::bail!("non-finite classifier loss at epoch {epoch}");
            }
            sum += v * chunk.len() as f64;
            count += chunk.len();
        }
        last = sum / count.max(1) as f64;
    }
    Ok(last)
}

fn solver_loss(policy: &Policy, data: &Data) -> candle_core::Result<f64> {
    let mut sum = 0.0;
    let mut denom = 0.0;
    let mut s = 0;
    while s < data.n {
        let len = 1024.min(data.n - s);
        let d = policy.solver.forward(&data.x.narrow(0, s, len)?)?;
        let mask = data.w.narrow(0, s, len)?;
        sum += ((&d.mean - data.y.narrow(0, s, len)?)?.sqr()? * &mask)?
            .sum_all()?
            .to_scalar::<f32>()? as f64;
        denom += mask.sum_all()?.to_scalar::<f32>()? as f64;
        s += len;
    }
    Ok(sum / denom.max(1.0))
}

fn classifier_metrics(policy: &Policy, data: &Data) -> candle_core::Result<(f64, f64)> {
    let cls = policy.classifier.as_ref().expect("classifier exists");
    let logits = cls.forward(&data.x)?;
    let loss = weighted_cross_entropy(&logits, &data.y, &data.w)?.to_scalar::<f32>()? as f64;
    let pred = logits.argmax(D::Minus1)?.to_vec1::<u32>()?;
    let truth = data.y.argmax(D::Minus1)?.to_vec1::<u32>()?;
    let w = data.w.to_vec1::<f32>()?;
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

/// Hash of the training data that determines the run (episode identities and lengths, the
/// split and the config).
fn data_fingerprint(split: &Split, cfg: &TrainConfig) -> String {
    let mut s = String::new();
    for (tag, eps) in [("t", &split.train), ("h", &split.heldout)] {
        for e in eps {
            let first = e.steps.first().map(|s| s.action).unwrap_or_default();
            let last = e.steps.last().map(|s| s.action).unwrap_or_default();
            s.push_str(&format!(
                "{tag}|{}|{}|{}|{}|{:?}|{:?};",
                e.suite,
                e.task,
                e.seed,
                e.steps.len(),
                first,
                last
            ));
        }
    }
    s.push_str(&cfg.fingerprint());
    format!("{:016x}", fnv1a(s.as_bytes()))
}

/// Options of one `nsvlac train` run beyond the config.
pub struct TrainOptions {
    pub out: PathBuf,
    pub resume: bool,
    pub progress: bool,
    pub threads: usize,
    /// Stop (as if interrupted) once this many epochs are done; `--resume` continues.
    pub stop_after: Option<usize>,
}

fn mismatch(msg: String) -> Diagnostic {
    Diagnostic::new(Code::CheckpointMismatch, msg)
}

/// Trains a policy from `episodes` and writes it to `opts.out`.
pub fn train(
    episodes: &[Episode],
    cfg: &TrainConfig,
    opts: &TrainOptions,
) -> Result<TrainReport, Diagnostic> {
    cfg.validate()?;
    let started = Instant::now();
    let encoder: Box<dyn Encoder> = cfg.encoder.build().ok_or_else(|| {
        Diagnostic::new(
            Code::TrainConfig,
            format!("unknown encoder `{}`", cfg.encoder.kind),
        )
    })?;
    let sp = split(episodes, cfg.shots, cfg.heldout_fraction);
    let tasks: std::collections::BTreeSet<_> = sp
        .train
        .iter()
        .map(|e| (e.suite.clone(), e.task.clone()))
        .collect();
    let vocab = OpVocab::new(
        sp.train
            .iter()
            .flat_map(|e| e.plan.steps.iter().map(|s| s.op.as_str())),
    );
    let mut categories: Vec<String> = sp
        .train
        .iter()
        .flat_map(|e| {
            e.steps
                .first()
                .into_iter()
                .flat_map(|s| s.obs.objects.iter().map(|o| o.category.clone()))
        })
        .collect();
    categories.sort();
    categories.dedup();
    let f = Featurizer {
        encoder: encoder.as_ref(),
        arch: &cfg.arch,
        vocab: &vocab,
    };
    let threads = opts.threads.max(1);
    let (train_take, held_take) = if sp.block_heldout {
        (
            Take::Blocks {
                heldout: false,
                fraction: cfg.heldout_fraction,
            },
            Some(Take::Blocks {
                heldout: true,
                fraction: cfg.heldout_fraction,
            }),
        )
    } else {
        (
            Take::All,
            if sp.heldout.is_empty() {
                None
            } else {
                Some(Take::All)
            },
        )
    };
    let mut rows = build_rows(&f, cfg, &sp.train, train_take, threads);
    let held_eps: Vec<&Episode> = if sp.block_heldout {
        sp.train.clone()
    } else {
        sp.heldout.clone()
    };
    let mut held = held_take.map(|t| build_rows(&f, cfg, &held_eps, t, threads));
    let sw = f.solver_layout().width();
    let cw = f.classifier_width();
    let n_solver = rows.solver_x.len() / sw.max(1);
    if n_solver == 0 {
        return Err(Diagnostic::new(
            Code::DemosMissing,
            "the training demonstrations have no control steps",
        ));
    }
    // Statistics on the training split only.
    let solver_stats = Stats::fit(&rows.solver_x, sw, &f.solver_standardise());
    let classifier_stats = if rows.cls_y.is_empty() {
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
    let action_stats = Stats::fit(&action_rows, ACTION_DIM, &[true; ACTION_DIM]);
    let h = cfg.arch.horizon;
    let norm_actions = |y: &mut Vec<f32>| {
        for a in y.chunks_exact_mut(ACTION_DIM) {
            for (c, v) in a.iter_mut().enumerate() {
                *v = (*v - action_stats.mean[c]) / action_stats.std[c];
            }
        }
    };
    let to_data = |r: &mut Rows, solver: bool| -> candle_core::Result<Option<Data>> {
        if solver {
            solver_stats.apply_rows(&mut r.solver_x);
            norm_actions(&mut r.solver_y);
            let n = r.solver_x.len() / sw;
            Ok(Some(Data {
                x: tensor2(std::mem::take(&mut r.solver_x), sw)?,
                y: tensor2(std::mem::take(&mut r.solver_y), h * ACTION_DIM)?,
                w: tensor2(std::mem::take(&mut r.solver_mask), h * ACTION_DIM)?,
                n,
            }))
        } else if r.cls_y.is_empty() {
            Ok(None)
        } else {
            classifier_stats.apply_rows(&mut r.cls_x);
            let n = r.cls_y.len();
            let w = class_weights(&r.cls_op, &r.cls_y);
            Ok(Some(Data {
                x: tensor2(std::mem::take(&mut r.cls_x), cw)?,
                y: tensor2(onehot2(&r.cls_y), 2)?,
                w: Tensor::from_vec(w, n, &Device::Cpu)?,
                n,
            }))
        }
    };
    let n_cls = rows.cls_y.len();
    let solver_train = to_data(&mut rows, true).map_err(ce)?.expect("solver data");
    let cls_train = to_data(&mut rows, false).map_err(ce)?;
    let solver_held = match held.as_mut() {
        Some(r) if !r.solver_x.is_empty() => to_data(r, true).map_err(ce)?,
        _ => None,
    };
    let cls_held = match held.as_mut() {
        Some(r) => to_data(r, false).map_err(ce)?,
        None => None,
    };
    if cfg.arch.variant.uses_pointer() && cls_train.is_none() {
        eprintln!("note: no plan in the training demonstrations has two steps or more; the pointer classifier is not trained");
    }

    let data_fp = data_fingerprint(&sp, cfg);
    let training_info = serde_json::json!({
        "seed": cfg.seed, "shots": cfg.shots, "tasks": tasks.len(),
        "train_episodes": sp.train.len(), "heldout_episodes": sp.heldout.len(), "block_heldout": sp.block_heldout,
        "solver_rows": n_solver, "classifier_rows": n_cls, "data_fingerprint": data_fp, "config": cfg,
    });
    let config = PolicyConfig {
        format: FORMAT.into(),
        arch: cfg.arch.clone(),
        encoder: cfg.encoder.clone(),
        vocab: vocab.clone(),
        categories,
        classifier_stats,
        solver_stats,
        action_stats,
        weights: "model.safetensors".into(),
        weights_fnv1a: String::new(),
        training: training_info,
    };
    let (policy, errs) = Policy::build(config, Builder::init(cfg.seed))
        .map_err(|e| Diagnostic::new(Code::TrainConfig, e))?;
    if !errs.is_empty() {
        return Err(Diagnostic::new(
            Code::Internal,
            format!("fresh policy inconsistent: {errs:?}"),
        ));
    }
    let parameters: usize = policy.vars.values().map(|v| v.elem_count()).sum();
    let mut opt_s =
        AdamW::new(subset(&policy.vars, "solver."), cfg.lr, cfg.weight_decay).map_err(ce)?;
    let mut opt_c = AdamW::new(
        subset(&policy.vars, "classifier."),
        cfg.lr,
        cfg.weight_decay,
    )
    .map_err(ce)?;

    std::fs::create_dir_all(&opts.out).map_err(|e| {
        Diagnostic::new(
            Code::IoWrite,
            format!("cannot create `{}`: {e}", opts.out.display()),
        )
    })?;
    let mut state = TrainState {
        format: FORMAT.into(),
        epochs_done: 0,
        solver_steps: 0,
        classifier_steps: 0,
        best_heldout: None,
        best_epoch: 0,
        config_fingerprint: cfg.fingerprint(),
        data_fingerprint: data_fp.clone(),
        config: cfg.clone(),
    };
    if opts.resume {
        state = resume_into(&opts.out, &policy, &mut opt_s, &mut opt_c, cfg, &data_fp)?;
    } else if opts.out.join(STATE_FILE).exists() {
        // A fresh run replaces an old log.
        let _ = std::fs::remove_file(opts.out.join(LOG_FILE));
    }

    let per_epoch_s = solver_train.n.div_ceil(cfg.batch_size) as u64;
    let per_epoch_c = cls_train
        .as_ref()
        .map(|d| d.n.div_ceil(cfg.batch_size) as u64)
        .unwrap_or(0);
    let total_s = per_epoch_s * cfg.epochs as u64;
    let total_c = per_epoch_c * cfg.epochs as u64;
    let bar = if opts.progress {
        indicatif::ProgressBar::new(cfg.epochs as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} train [{bar:30}] {pos}/{len} epochs {elapsed_precise} eta {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_position(state.epochs_done as u64);
    let mut last_line = None;
    let stop = opts.stop_after.unwrap_or(cfg.epochs).min(cfg.epochs);
    while state.epochs_done < stop {
        let from = state.epochs_done;
        let to = (from + cfg.eval_every).min(stop);
        let (rs, rc) = std::thread::scope(|sc| {
            let hc = cls_train.as_ref().map(|d| {
                let (policy, opt_c) = (&policy, &mut opt_c);
                sc.spawn(move || classifier_epochs(policy, opt_c, d, cfg, from..to, total_c))
            });
            let rs = solver_epochs(&policy, &mut opt_s, &solver_train, cfg, from..to, total_s);
            (
                rs,
                hc.map(|h| h.join().expect("classifier training does not panic")),
            )
        });
        let diverged = |e: candle_core::Error| {
            Diagnostic::new(Code::TrainDiverged, format!("training stopped: {e}")).with_help("lower `lr` or raise `clip` in the --config file; resume from the last checkpoint with --resume")
        };
        let train_s = rs.map_err(diverged)?;
        let train_c = rc.transpose().map_err(diverged)?;
        state.epochs_done = to;
        state.solver_steps = opt_s.step_t;
        state.classifier_steps = opt_c.step_t;
        let held_s = solver_held
            .as_ref()
            .map(|d| solver_loss(&policy, d))
            .transpose()
            .map_err(ce)?;
        let held_c = match (&cls_held, &policy.classifier) {
            (Some(d), Some(_)) => Some(classifier_metrics(&policy, d).map_err(ce)?),
            _ => None,
        };
        let ptr_acc = pointer_rollout_accuracy(&policy, &held_eps).map_err(ce)?;
        let (held_ptr, train_ptr) = if sp.block_heldout {
            (None, ptr_acc)
        } else {
            (ptr_acc, None)
        };
        let score = held_s.unwrap_or(train_s);
        let best = state.best_heldout.is_none_or(|b| score < b) || held_s.is_none();
        if best {
            state.best_heldout = Some(score);
            state.best_epoch = to;
            checkpoint::save(&policy, &opts.out, "model.safetensors")?;
        }
        let line = LogLine {
            epoch: to,
            solver_steps: opt_s.step_t,
            classifier_steps: opt_c.step_t,
            lr: opt_s.lr,
            train_solver_l2: train_s,
            train_classifier_ce: train_c,
            heldout_solver_l2: held_s,
            heldout_classifier_ce: held_c.map(|c| c.0),
            heldout_classifier_acc: held_c.map(|c| c.1),
            heldout_pointer_acc: held_ptr,
            train_pointer_acc: train_ptr,
            best,
            elapsed_s: started.elapsed().as_secs_f64(),
        };
        append_log(&opts.out.join(LOG_FILE), &line)?;
        save_resume(&opts.out, &policy, &opt_s, &opt_c, &state)?;
        bar.set_position(to as u64);
        bar.set_message(format!(
            "l2 {:.4}{}{}",
            train_s,
            held_s.map(|v| format!(" held {v:.4}")).unwrap_or_default(),
            held_ptr
                .map(|v| format!(" held ptr {:.2}", v))
                .or_else(|| train_ptr.map(|v| format!(" train ptr {:.2}", v)))
                .unwrap_or_default()
        ));
        last_line = Some(line);
    }
    bar.finish_and_clear();
    if !opts.out.join(checkpoint::CONFIG_FILE).exists() {
        checkpoint::save(&policy, &opts.out, "model.safetensors")?;
    }
    Ok(TrainReport {
        out: opts.out.clone(),
        variant: cfg.arch.variant,
        train_episodes: sp.train.len(),
        heldout_episodes: sp.heldout.len(),
        tasks: tasks.len(),
        solver_rows: n_solver,
        classifier_rows: n_cls,
        parameters,
        epochs: state.epochs_done,
        best_epoch: state.best_epoch,
        best_heldout_solver_l2: state.best_heldout,
        last: last_line,
        wall_s: started.elapsed().as_secs_f64(),
        warnings: Vec::new(),
    })
}

fn append_log(path: &Path, line: &LogLine) -> Result<(), Diagnostic> {
    use std::io::Write;
    let text =
        serde_json::to_string(line).map_err(|e| Diagnostic::new(Code::Internal, e.to_string()))?;
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| {
            Diagnostic::new(
                Code::IoWrite,
                format!("cannot write `{}`: {e}", path.display()),
            )
        })?;
    writeln!(f, "{text}").map_err(|e| {
        Diagnostic::new(
            Code::IoWrite,
            format!("cannot write `{}`: {e}", path.display()),
        )
    })
}

fn save_resume(
    dir: &Path,
    policy: &Policy,
    opt_s: &AdamW,
    opt_c: &AdamW,
    state: &TrainState,
) -> Result<(), Diagnostic> {
    let tensors: HashMap<String, Tensor> = policy
        .vars
        .iter()
        .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
        .collect();
    save_tensors(&dir.join("last.safetensors"), &tensors)?;
    let mut ot = opt_s.state_tensors("solver_opt.");
    ot.extend(opt_c.state_tensors("classifier_opt."));
    save_tensors(&dir.join("optim.safetensors"), &ot)?;
    let text = serde_json::to_string_pretty(state)
        .map_err(|e| Diagnostic::new(Code::Internal, e.to_string()))?;
    write_atomic(&dir.join(STATE_FILE), text.as_bytes())
}

fn resume_into(
    dir: &Path,
    policy: &Policy,
    opt_s: &mut AdamW,
    opt_c: &mut AdamW,
    cfg: &TrainConfig,
    data_fp: &str,
) -> Result<TrainState, Diagnostic> {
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
    let (tensors, _) = load_tensors(&dir.join("last.safetensors"))?;
    let mut errors = Vec::new();
    for (k, v) in &policy.vars {
        match tensors.get(k) {
            Some(t) if t.dims() == v.dims() => v.set(t).map_err(ce)?,
            Some(t) => errors.push(format!(
                "`{k}` has shape {:?}, expected {:?}",
                t.dims(),
                v.dims()
            )),
            None => errors.push(format!("`{k}` is missing")),
        }
    }
    let (ot, _) = load_tensors(&dir.join("optim.safetensors"))?;
    errors.extend(opt_s.load_state("solver_opt.", &ot, state.solver_steps));
    errors.extend(opt_c.load_state("classifier_opt.", &ot, state.classifier_steps));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::checkpoint;
    use crate::policy::controller::NsController;
    use crate::policy::toy::{self, ToyWorld};
    use std::sync::Arc;

    pub(crate) fn tiny(variant: Variant, epochs: usize) -> TrainConfig {
        TrainConfig {
            arch: ArchConfig {
                variant,
                horizon: 4,
                top_k: 3,
                flat_k: 3,
                d_embed: 64,
                solver_hidden: 64,
                solver_blocks: 1,
                cls_hidden: 32,
                ..Default::default()
            },
            epochs,
            batch_size: 64,
            lr: 3e-3,
            eval_every: 5,
            ..Default::default()
        }
    }

    fn demos(n: u64) -> Vec<Episode> {
        (0..n).map(|s| ToyWorld::demo(s, 200)).collect()
    }

    fn opts(dir: &Path) -> TrainOptions {
        TrainOptions {
            out: dir.to_path_buf(),
            resume: false,
            progress: false,
            threads: 2,
            stop_after: None,
        }
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("nsvla-train-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn window_supervision_labels_both_sides_of_each_boundary() {
        let ep = ToyWorld::demo(3, 200);
        let enc = crate::policy::encode::ObjectCentricEncoder::default();
        let vocab = OpVocab::new(["pick", "place_on"]);
        for negatives in [Negatives::All, Negatives::Window] {
            let cfg = TrainConfig {
                negatives,
                ..tiny(Variant::NsVla, 1)
            };
            let f = Featurizer {
                encoder: &enc,
                arch: &cfg.arch,
                vocab: &vocab,
            };
            let rows = episode_rows(&f, &cfg, &ep, Take::All);
            let boundary = ep.steps.iter().position(|s| s.primitive == 1).unwrap();
            let win = cfg.window * cfg.arch.horizon;
            let pos = rows.cls_y.iter().filter(|&&y| y == 1).count();
            let neg = rows.cls_y.iter().filter(|&&y| y == 0).count();
            assert_eq!(
                pos,
                win.min(ep.steps.len() - boundary),
                "advance rows: the first w·H steps after the boundary"
            );
            match negatives {
                Negatives::All => assert_eq!(neg, boundary),
                Negatives::Window => assert_eq!(neg, win.min(boundary)),
            }
            assert_eq!(
                rows.solver_x.len() / f.solver_layout().width(),
                ep.steps.len()
            );
            // Chunk targets past the end are masked.
            let masked = rows.solver_mask.iter().filter(|&&m| m == 0.0).count();
            assert_eq!(masked, ACTION_DIM * (1..cfg.arch.horizon).sum::<usize>());
        }
    }

    #[test]
    fn class_weights_balance_pairs() {
        let w = class_weights(&[1, 1, 1, 2], &[0, 0, 1, 0]);
        let s0: f32 = w[..2].iter().sum();
        assert!(
            (s0 - w[2]).abs() < 1e-6 && (w[2] - w[3]).abs() < 1e-6,
            "{w:?}"
        );
        assert!((w.iter().sum::<f32>() / 4.0 - 1.0).abs() < 1e-6);
    }

    #[test]
    fn split_holds_out_the_next_demo_of_each_task() {
        let eps = demos(3);
        let s = split(&eps, 1, 0.1);
        assert_eq!(s.train.len(), 1);
        assert_eq!(s.train[0].seed, 0);
        assert_eq!(s.heldout.len(), 1);
        assert_eq!(s.heldout[0].seed, 1);
        assert!(!s.block_heldout);
        let s = split(&eps[..1], 1, 0.1);
        assert!(s.heldout.is_empty() && s.block_heldout);
    }

    /// End to end on the synthetic world: training lowers the losses, the pointer follows
    /// held-out demonstrations, the checkpoint reloads to the same decisions, and the
    /// learned controller solves unseen initial states.
    #[test]
    fn learns_the_toy_task_end_to_end() {
        let dir = tmp("e2e");
        let eps: Vec<Episode> = (0..40).map(|s| ToyWorld::demo_noisy(s, 300, 0.1)).collect();
        let cfg = TrainConfig {
            shots: 36,
            ..tiny(Variant::NsVla, 40)
        };
        let r = train(&eps, &cfg, &opts(&dir)).unwrap();
        let log: Vec<LogLine> = std::fs::read_to_string(dir.join(LOG_FILE))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(log.len(), 8);
        assert!(
            log.last().unwrap().train_solver_l2 < 0.7 * log[0].train_solver_l2,
            "{log:?}"
        );
        let acc = log.last().unwrap().heldout_pointer_acc.unwrap();
        assert!(acc > 0.85, "held-out pointer accuracy {acc}");
        assert!(r.best_heldout_solver_l2.is_some());
        let policy = Arc::new(checkpoint::load(&dir).unwrap());
        let mut wins = 0;
        for seed in 1000..1010 {
            let mut c = NsController::new(policy.clone());
            let (ok, _, trace) = toy::rollout(&mut c, seed, 150);
            assert!(trace.windows(2).all(|w| w[1] >= w[0] && w[1] - w[0] <= 1));
            wins += ok as usize;
        }
        // An untrained policy solves none; this configuration solved 14/20 when written.
        assert!(
            wins >= 5,
            "learned controller solved {wins}/10 unseen toy episodes"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn same_seed_same_bytes_and_resume_continues_exactly() {
        let eps = demos(3);
        let cfg = tiny(Variant::NsVla, 10);
        let (a, b, c) = (tmp("det-a"), tmp("det-b"), tmp("det-c"));
        train(&eps, &cfg, &opts(&a)).unwrap();
        train(&eps, &cfg, &opts(&b)).unwrap();
        let bytes = |d: &Path, f: &str| fnv1a(&std::fs::read(d.join(f)).unwrap());
        assert_eq!(bytes(&a, "last.safetensors"), bytes(&b, "last.safetensors"));
        assert_eq!(
            bytes(&a, "model.safetensors"),
            bytes(&b, "model.safetensors")
        );
        // 5 epochs, then resume to 10: identical to the uninterrupted run.
        train(
            &eps,
            &cfg,
            &TrainOptions {
                stop_after: Some(5),
                ..opts(&c)
            },
        )
        .unwrap();
        assert_ne!(bytes(&a, "last.safetensors"), bytes(&c, "last.safetensors"));
        train(
            &eps,
            &cfg,
            &TrainOptions {
                resume: true,
                ..opts(&c)
            },
        )
        .unwrap();
        assert_eq!(bytes(&a, "last.safetensors"), bytes(&c, "last.safetensors"));
        // Another seed, other weights.
        let d = tmp("det-d");
        train(
            &eps,
            &TrainConfig {
                seed: 1,
                ..cfg.clone()
            },
            &opts(&d),
        )
        .unwrap();
        assert_ne!(bytes(&a, "last.safetensors"), bytes(&d, "last.safetensors"));
        // Resuming with another configuration is refused.
        let e = train(
            &eps,
            &TrainConfig {
                lr: 1e-4,
                ..cfg.clone()
            },
            &TrainOptions {
                resume: true,
                ..opts(&c)
            },
        )
        .err()
        .unwrap();
        assert_eq!(e.code, Code::CheckpointMismatch);
        for d in [a, b, c, d] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    #[test]
    fn corrupt_and_mismatched_checkpoints_are_diagnosed() {
        let dir = tmp("corrupt");
        train(&demos(2), &tiny(Variant::Flat, 5), &opts(&dir)).unwrap();
        assert!(checkpoint::load(&dir).is_ok());
        let model = dir.join("model.safetensors");
        let good = std::fs::read(&model).unwrap();
        // Truncated weights.
        std::fs::write(&model, &good[..good.len() / 2]).unwrap();
        assert_eq!(
            checkpoint::load(&dir).err().unwrap().code,
            Code::CheckpointCorrupt
        );
        // Valid weights of the same architecture from another run: the hash does not match.
        let other = tmp("corrupt-other");
        train(
            &demos(2),
            &TrainConfig {
                seed: 7,
                ..tiny(Variant::Flat, 5)
            },
            &opts(&other),
        )
        .unwrap();
        std::fs::copy(other.join("model.safetensors"), &model).unwrap();
        let _ = std::fs::remove_dir_all(&other);
        assert_eq!(
            checkpoint::load(&dir).err().unwrap().code,
            Code::CheckpointMismatch
        );
        let cfg = checkpoint::read_config(&dir.join("config.json")).unwrap();
        // Weights of another architecture under a matching hash.
        std::fs::write(&model, &good).unwrap();
        let mut wrong = cfg.clone();
        wrong.arch.d_embed = 32;
        checkpoint::write_config(&dir, "config.json", &wrong).unwrap();
        let e = checkpoint::load(&dir).err().unwrap();
        assert_eq!(e.code, Code::CheckpointMismatch);
        assert!(e.notes.iter().any(|n| n.contains("shape")), "{e:?}");
        // Garbage config, missing directory.
        std::fs::write(dir.join("config.json"), "{not json").unwrap();
        assert_eq!(
            checkpoint::load(&dir).err().unwrap().code,
            Code::CheckpointCorrupt
        );
        assert_eq!(
            checkpoint::load(&dir.join("nope")).err().unwrap().code,
            Code::CheckpointRead
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn malformed_demo_files_are_diagnosed() {
        let dir = tmp("demos");
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(load_demos(&dir).err().unwrap().code, Code::DemosMissing);
        let ep = ToyWorld::demo(0, 200);
        std::fs::write(dir.join("a.json"), serde_json::to_string(&ep).unwrap()).unwrap();
        let (eps, _) = load_demos(&dir).unwrap();
        assert_eq!(eps, vec![ep]);
        std::fs::write(dir.join("b.jsonl"), "{\"suite\": 3}\n").unwrap();
        let e = load_demos(&dir).err().unwrap();
        assert_eq!(e.code, Code::DemosInvalid);
        assert!(e.notes[0].starts_with("line 1"), "{e:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn recorded_nsvdemo_files_are_read_and_corrupt_ones_diagnosed() {
        let dir = tmp("nsvdemo");
        let ep = ToyWorld::demo(3, 200);
        let path = crate::learn::demo::write(&dir, &ep).unwrap();
        std::fs::write(dir.join("index.json"), "{\"format\": \"nsvla.demo/1\"}").unwrap();
        let (eps, _) = load_demos(&dir).unwrap();
        assert_eq!(eps, vec![ep]);
        let mut bytes = std::fs::read(&path).unwrap();
        let n = bytes.len();
        bytes[n - 5] ^= 0x10;
        std::fs::write(&path, bytes).unwrap();
        assert_eq!(load_demos(&dir).err().unwrap().code, Code::DemoFormat);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn held_out_blocks_reach_short_episodes_at_the_requested_rate() {
        // 48-step episodes (6 chunks of 8): about 60 % hold a block out, 10 % of all blocks.
        let (mut with, mut held, mut total) = (0, 0, 0);
        for key in 0..1000u64 {
            let k = fnv1a(&key.to_le_bytes());
            let n = (0..48).filter(|&t| block_is_heldout(t, 8, k, 0.1)).count();
            assert_eq!(n % 8, 0, "blocks are whole chunks");
            with += (n > 0) as usize;
            held += n;
            total += 48;
        }
        assert!(
            (500..700).contains(&with),
            "{with} of 1000 episodes hold a block out"
        );
        let rate = held as f64 / total as f64;
        assert!((0.08..0.12).contains(&rate), "held-out rate {rate}");
    }
}
