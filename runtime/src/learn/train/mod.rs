//! Stage I of the paper (appendix F): supervised training of the pointer classifier and
//! behaviour cloning of the chunked solver from recorded demonstrations.
//!
//! One job per file:
//! - [`config`]: [`TrainConfig`] (the `--config` JSON) and its validation;
//! - [`demos`]: reading a demonstration directory ([`load_demos`]);
//! - [`split`]: which demonstrations and control steps train and which are held out
//!   (`shots` per task; the next demonstration of each task, or every tenth one-chunk
//!   block of the training episodes when there is none);
//! - [`rows`]: raw solver rows (teacher-forced pointer, next `H` expert actions) and
//!   classifier rows (segment-end window supervision, class weights per (primitive, label));
//! - [`corrective`]: corrective rows off the demonstrated path (CCIL-style), labelled with
//!   the chunk that returns to it (`corrective` in the config);
//! - [`examples`]: standardisation fit on the training split and the tensors built from it;
//! - [`epochs`]: the one epoch loop (AdamW, global-norm clipping, cosine learning rate,
//!   seeded batches and input noise), parameterised by each network's [`epochs::Objective`]:
//!   L2 on normalised chunks for the solver (plus a Gaussian NLL that only trains the
//!   log-std), weighted cross-entropy for the classifier;
//! - [`metrics`]: held-out losses and the pointer's rollout accuracy;
//! - [`resume`]: the resume state written after every period;
//! - [`log`]: `train_log.jsonl` and the progress bar.
//!
//! The output directory is one set of files ([`crate::files::begin_set`]): each period's
//! files (log, resume state, best checkpoint when it improved) are staged and committed
//! together, so a run killed at any moment leaves the previous period's set or the new one,
//! and `--resume` continues from it to the uninterrupted run's bytes. A new run into a
//! directory that holds one is refused (E0960) unless `--force`.
//!
//! This file runs them in order. The two networks are independent and train on two threads
//! (candle itself stays single-threaded). Outputs (in `--out`): `config.json` +
//! `model.safetensors` (best held-out solver loss, or the last epoch's weights with
//! `keep = "last"`), `last.safetensors` +
//! `optim.safetensors` + `state.json` (for `--resume`), `train_log.jsonl`. Deterministic per
//! seed: same demos, config and seed give the same bytes, whether or not the run was
//! interrupted and resumed.

mod augment;
mod config;
mod corrective;
mod demos;
mod epochs;
mod examples;
mod log;
mod metrics;
mod resume;
mod rows;
mod split;
#[cfg(test)]
mod tests;

pub use augment::{AugmentConfig, LayoutMotion};
pub use config::{Keep, Negatives, TrainConfig};
pub use corrective::{Correction, CorrectiveConfig, Displace, PointerCorrective};
pub use demos::load_demos;
pub use log::{LogLine, LOG_FILE};
pub use metrics::pointer_rollout_accuracy;
pub use resume::{TrainState, STATE_FILE};
pub use rows::{build_rows, class_weights, episode_rows, Rows};
pub use split::{split, Split, StepSelection, HELDOUT_BLOCK_CHUNKS};

use crate::files;
use crate::learn::demo::Episode;
use crate::policy::checkpoint;
use crate::policy::features::{Featurizer, OpVocab, Variant};
use crate::policy::nn::{AdamW, Builder};
use crate::policy::{Policy, PolicyConfig, FORMAT};
use candle_core::Var;
use epochs::{run_epochs, ClassifierObjective, SolverObjective};
use examples::{tensor_error, Normalisation, TrainingSet};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_support::unit::Mode;
use resume::{resume_into, stage_resume, Optimisers};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;
use std::path::PathBuf;
use std::time::Instant;

/// Options of one `nsvlac train` run beyond the config.
pub struct TrainOptions {
    pub out: PathBuf,
    pub resume: bool,
    pub progress: bool,
    pub threads: usize,
    /// Stop (as if interrupted) once this many epochs are done; `--resume` continues.
    pub stop_after: Option<usize>,
    /// Replace a run already in `out` (without it, a fresh run there is refused: E0960).
    pub force: bool,
}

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

/// A run in progress: the policy being trained, its optimisers and data.
struct Run<'a> {
    cfg: &'a TrainConfig,
    opts: &'a TrainOptions,
    policy: Policy,
    opt: Optimisers,
    set: TrainingSet,
    /// The episodes the pointer's rollout accuracy is measured on.
    heldout_source: Vec<&'a Episode>,
    block_heldout: bool,
    started: Instant,
    /// `train_log.jsonl` so far.
    log: String,
    /// The next commit replaces the directory's set (the first one of a fresh run).
    replace: bool,
}

/// Trains a policy from `episodes` and writes it to `opts.out`.
pub fn train(
    episodes: &[Episode],
    cfg: &TrainConfig,
    opts: &TrainOptions,
) -> Result<TrainReport, Diagnostic> {
    cfg.validate()?;
    let started = Instant::now();
    let encoder = cfg.encoder.build().ok_or_else(|| {
        Diagnostic::new(
            Code::TrainConfig,
            format!("unknown encoder `{}`", cfg.encoder.kind),
        )
    })?;
    let sp = split(episodes, cfg.shots, cfg.heldout_fraction);
    let tasks: BTreeSet<_> = sp
        .train
        .iter()
        .map(|e| (e.suite.clone(), e.task.clone()))
        .collect();
    let vocab = OpVocab::new(
        sp.train
            .iter()
            .flat_map(|e| e.plan.steps.iter().map(|s| s.op.as_str())),
    );
    let f = Featurizer {
        encoder: encoder.as_ref(),
        arch: &cfg.arch,
        vocab: &vocab,
    };
    let heldout_source = sp.heldout_source();
    let (set, norm) = TrainingSet::build(&f, cfg, &sp, &heldout_source, opts.threads.max(1))?;
    if cfg.arch.variant.uses_pointer() && set.classifier.is_none() {
        eprintln!("note: no plan in the training demonstrations has two steps or more; the pointer classifier is not trained");
    }
    let data_fp = sp.fingerprint(&cfg.fingerprint());
    let training_info = serde_json::json!({
        "seed": cfg.seed, "shots": cfg.shots, "tasks": tasks.len(),
        "train_episodes": sp.train.len(), "heldout_episodes": sp.heldout.len(), "block_heldout": sp.block_heldout,
        "solver_rows": set.solver_rows, "classifier_rows": set.classifier_rows, "data_fingerprint": data_fp, "config": cfg,
    });
    let policy = fresh_policy(
        cfg,
        vocab.clone(),
        training_categories(&sp),
        norm,
        training_info,
    )?;
    let parameters: usize = policy.vars.values().map(|v| v.elem_count()).sum();
    let opt = Optimisers {
        solver: AdamW::new(subset(&policy.vars, "solver."), cfg.lr, cfg.weight_decay)
            .map_err(tensor_error)?,
        classifier: AdamW::new(
            subset(&policy.vars, "classifier."),
            cfg.lr,
            cfg.weight_decay,
        )
        .map_err(tensor_error)?,
    };
    let mut run = Run {
        cfg,
        opts,
        policy,
        opt,
        set,
        heldout_source,
        block_heldout: sp.block_heldout,
        started,
        log: String::new(),
        replace: false,
    };
    let mut state = run.start(&data_fp)?;
    let last = run.periods(&mut state)?;
    if !opts.out.join(checkpoint::CONFIG_FILE).exists() {
        checkpoint::save(&run.policy, &opts.out, "model.safetensors")?;
    }
    Ok(TrainReport {
        out: opts.out.clone(),
        variant: cfg.arch.variant,
        train_episodes: sp.train.len(),
        heldout_episodes: sp.heldout.len(),
        tasks: tasks.len(),
        solver_rows: run.set.solver_rows,
        classifier_rows: run.set.classifier_rows,
        parameters,
        epochs: state.epochs_done,
        best_epoch: state.best_epoch,
        best_heldout_solver_l2: state.best_heldout,
        last,
        wall_s: started.elapsed().as_secs_f64(),
        warnings: Vec::new(),
    })
}

/// Object categories of the training scenes (recorded in the checkpoint for reports).
fn training_categories(sp: &Split) -> Vec<String> {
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
    categories
}

/// A policy with freshly initialised weights (seeded by `cfg.seed`) and the training
/// split's standardisation.
fn fresh_policy(
    cfg: &TrainConfig,
    vocab: OpVocab,
    categories: Vec<String>,
    norm: Normalisation,
    training: serde_json::Value,
) -> Result<Policy, Diagnostic> {
    let config = PolicyConfig {
        format: FORMAT.into(),
        arch: cfg.arch.clone(),
        encoder: cfg.encoder.clone(),
        vocab,
        categories,
        classifier_stats: norm.classifier,
        solver_stats: norm.solver,
        action_stats: norm.actions,
        weights: "model.safetensors".into(),
        weights_fnv1a: String::new(),
        training,
        execution: cfg.execution.clone(),
    };
    let (policy, errs) = Policy::build(config, Builder::init(cfg.seed))
        .map_err(|e| Diagnostic::new(Code::TrainConfig, e))?;
    if !errs.is_empty() {
        return Err(Diagnostic::new(
            Code::Internal,
            format!("fresh policy inconsistent: {errs:?}"),
        ));
    }
    Ok(policy)
}

fn subset(vars: &BTreeMap<String, Var>, prefix: &str) -> BTreeMap<String, Var> {
    vars.iter()
        .filter(|(k, _)| k.starts_with(prefix))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

fn diverged(e: candle_core::Error) -> Diagnostic {
    Diagnostic::new(Code::TrainDiverged, format!("training stopped: {e}")).with_help(
        "lower `lr` or raise `clip` in the --config file; resume from the last checkpoint with --resume",
    )
}

impl Run<'_> {
    /// Creates the output directory and returns the state to start from: fresh, or the
    /// saved one with `--resume`.
    fn start(&mut self, data_fp: &str) -> Result<TrainState, Diagnostic> {
        let out = &self.opts.out;
        std::fs::create_dir_all(out).map_err(|e| {
            Diagnostic::new(
                Code::IoWrite,
                format!("cannot create `{}`: {e}", out.display()),
            )
        })?;
        if self.opts.resume {
            let state = resume_into(out, &self.policy, &mut self.opt, self.cfg, data_fp)?;
            // Verified with the set by `resume_into`.
            self.log = std::fs::read_to_string(out.join(LOG_FILE)).unwrap_or_default();
            return Ok(state);
        }
        files::recover_set(out)?;
        files::refuse_overwrite(
            out,
            &[STATE_FILE, checkpoint::CONFIG_FILE],
            self.opts.force,
            "training run",
            "pass --resume to continue it, --force to replace it, or choose another --out",
        )?;
        self.replace = true;
        Ok(TrainState::fresh(self.cfg, data_fp))
    }

    /// Optimiser steps of the whole run for `data_len` examples.
    fn total_steps(&self, data_len: usize) -> u64 {
        data_len.div_ceil(self.cfg.batch_size) as u64 * self.cfg.epochs as u64
    }

    /// Trains in periods of `eval_every` epochs until `epochs` (or `stop_after`) are done;
    /// after each: measure, keep the best checkpoint, log, save the resume state.
    fn periods(&mut self, state: &mut TrainState) -> Result<Option<LogLine>, Diagnostic> {
        let cfg = self.cfg;
        let bar = log::progress_bar(self.opts.progress, cfg.epochs, state.epochs_done);
        let mut last_line = None;
        let stop = self.opts.stop_after.unwrap_or(cfg.epochs).min(cfg.epochs);
        while state.epochs_done < stop {
            let from = state.epochs_done;
            let to = (from + cfg.eval_every).min(stop);
            let (train_s, train_c) = self.train_period(from..to)?;
            state.epochs_done = to;
            state.solver_steps = self.opt.solver.step_t;
            state.classifier_steps = self.opt.classifier.step_t;
            let mode = if self.replace {
                Mode::Replace
            } else {
                Mode::Update
            };
            let w = files::begin_set(&self.opts.out, mode)?;
            let line = self.measure(state, train_s, train_c, &w)?;
            self.log.push_str(&log::log_line(&line)?);
            files::stage(&w, LOG_FILE, self.log.as_bytes())?;
            stage_resume(&w, &self.policy, &self.opt, state)?;
            files::commit(w)?;
            self.replace = false;
            bar.set_position(to as u64);
            bar.set_message(line.progress_message());
            last_line = Some(line);
        }
        bar.finish_and_clear();
        Ok(last_line)
    }

    /// Trains both networks over `epochs`, the classifier on a second thread; returns their
    /// mean training losses of the last epoch.
    fn train_period(&mut self, epochs: Range<usize>) -> Result<(f64, Option<f64>), Diagnostic> {
        let cfg = self.cfg;
        let total_s = self.total_steps(self.set.solver.len);
        let total_c = self
            .set
            .classifier
            .as_ref()
            .map(|d| self.total_steps(d.len))
            .unwrap_or(0);
        let policy = &self.policy;
        let (opt_s, opt_c) = (&mut self.opt.solver, &mut self.opt.classifier);
        let (solver_data, classifier_data) = (&self.set.solver, self.set.classifier.as_ref());
        let (rs, rc) = std::thread::scope(|sc| {
            let hc = classifier_data.map(|d| {
                let range = epochs.clone();
                sc.spawn(move || {
                    let classifier = policy
                        .classifier
                        .as_ref()
                        .expect("classifier exists when its data does");
                    let objective = ClassifierObjective { classifier };
                    run_epochs(&objective, opt_c, d, cfg, range, total_c)
                })
            });
            let objective = SolverObjective {
                solver: policy.solver.as_ref(),
                std_loss: cfg.std_loss,
                gripper_loss: cfg.gripper_loss,
            };
            let rs = run_epochs(&objective, opt_s, solver_data, cfg, epochs, total_s);
            (
                rs,
                hc.map(|h| h.join().expect("classifier training does not panic")),
            )
        });
        Ok((rs.map_err(diverged)?, rc.transpose().map_err(diverged)?))
    }

    /// Measures the policy after a period, stages it into `w` as `model.safetensors` when
    /// its held-out solver loss is the best so far (or when nothing is held out), and
    /// returns the log line.
    fn measure(
        &self,
        state: &mut TrainState,
        train_s: f64,
        train_c: Option<f64>,
        w: &nsvla_support::unit::Writer,
    ) -> Result<LogLine, Diagnostic> {
        let policy = &self.policy;
        let held_s = self
            .set
            .heldout_solver
            .as_ref()
            .map(|d| metrics::solver_loss(policy, d))
            .transpose()
            .map_err(tensor_error)?;
        let held_c = match (&self.set.heldout_classifier, &policy.classifier) {
            (Some(d), Some(_)) => {
                Some(metrics::classifier_metrics(policy, d).map_err(tensor_error)?)
            }
            _ => None,
        };
        let ptr_acc =
            pointer_rollout_accuracy(policy, &self.heldout_source).map_err(tensor_error)?;
        let (held_ptr, train_ptr) = if self.block_heldout {
            (None, ptr_acc)
        } else {
            (ptr_acc, None)
        };
        let score = held_s.unwrap_or(train_s);
        let best = state.best_heldout.is_none_or(|b| score < b) || held_s.is_none();
        if best {
            state.best_heldout = Some(score);
            state.best_epoch = state.epochs_done;
        }
        if best || self.cfg.keep == Keep::Last {
            checkpoint::stage(policy, w, "model.safetensors")?;
        }
        Ok(LogLine {
            epoch: state.epochs_done,
            solver_steps: self.opt.solver.step_t,
            classifier_steps: self.opt.classifier.step_t,
            lr: self.opt.solver.lr,
            train_solver_l2: train_s,
            train_classifier_ce: train_c,
            heldout_solver_l2: held_s,
            heldout_classifier_ce: held_c.map(|c| c.0),
            heldout_classifier_acc: held_c.map(|c| c.1),
            heldout_pointer_acc: held_ptr,
            train_pointer_acc: train_ptr,
            best,
            elapsed_s: self.started.elapsed().as_secs_f64(),
        })
    }
}
