//! Stage II: the hierarchical RL fine-tuner (the paper's section 4.3, Eq. rewards, Eq. bar,
//! Algorithm 1), `nsvlac finetune`.
//!
//! One iteration: choose tasks ([`sampling`]), collect `G` rollouts of each with sampling
//! on ([`collect`], worker threads through `nsvla_support::par::map`), score them
//! ([`rewards`]), update the pointer by H-GRPO and the solver by chunk-level AWR, both
//! KL-anchored to the frozen BC policy ([`update`]), refresh the prototypes from the
//! iteration's successful segments (after the update, so they are constant within an
//! iteration), then write the log line and the checkpoint ([`state`]).
//!
//! Invariants:
//! - the BC anchor is loaded once, frozen, and stored in `OUT/anchor/` so that a resumed
//!   run anchors to the same weights;
//! - same policy + suite + config + seed ⇒ the same weights, optimiser state, prototypes
//!   and log (bar the wall times), for any thread count; a run killed after iteration `k`
//!   and resumed ends where the uninterrupted one does, bit for bit (tested);
//! - rollout seeds are disjoint from evaluation and demonstration seeds;
//! - `OUT/config.json` + `OUT/model.safetensors` are a normal checkpoint after every
//!   iteration (`nsvlac eval --policy OUT`).

pub mod collect;
pub mod plot;
pub mod rewards;
pub mod sampling;
pub mod state;
pub mod update;

use crate::learn::demo::Episode;
use crate::policy::checkpoint;
use crate::policy::controller::RlSampling;
use crate::run::episode::horizon_for_suite;
use crate::run::tasks::TaskSpec;
use collect::{CollectConfig, Rollout};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::ir::Plan;
use rewards::{Prototypes, RewardConfig, Scored};
use sampling::TaskStats;
use serde::{Deserialize, Serialize};
use state::RunState;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use update::{Baselines, Batch, Optimisers, UpdateConfig};

/// The fine-tuner's configuration (`--config FILE` takes it as JSON; absent fields default).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FinetuneConfig {
    pub iters: usize,
    /// Rollouts per task and iteration (G).
    pub group: usize,
    /// Tasks per iteration (all when at least the suite's count).
    pub tasks_per_iter: usize,
    pub seed: u64,
    /// The flat baseline: one trajectory-level advantage for both factors.
    pub flat: bool,
    pub pointer_temperature: f32,
    pub log_std_min: f32,
    pub log_std_max: f32,
    /// Early stop after this many control steps without progress (0 disables).
    pub patience: u32,
    pub min_progress: f64,
    /// Segment-end prototypes kept per (task, step).
    pub prototype_cap: usize,
    /// Weight floor of the task sampler.
    pub sample_floor: f64,
    /// Overrides the per-suite horizons (for quick runs and tests).
    pub horizon: Option<u32>,
    pub rewards: RewardConfig,
    pub update: UpdateConfig,
}

impl Default for FinetuneConfig {
    fn default() -> Self {
        FinetuneConfig {
            iters: 30,
            group: 8,
            tasks_per_iter: 16,
            seed: 0,
            flat: false,
            pointer_temperature: 1.0,
            log_std_min: -2.3,
            log_std_max: -1.2,
            patience: 96,
            min_progress: 0.01,
            prototype_cap: 16,
            sample_floor: 0.05,
            horizon: None,
            rewards: RewardConfig::default(),
            update: UpdateConfig::default(),
        }
    }
}

impl FinetuneConfig {
    pub fn validate(&self) -> Result<(), Diagnostic> {
        let bad = |m: &str| Err(Diagnostic::new(Code::TrainConfig, m.to_string()));
        if self.group < 2 {
            return bad(
                "--group must be at least 2 (a group-relative advantage needs two rollouts)",
            );
        }
        if self.tasks_per_iter == 0 {
            return bad("tasks_per_iter must be at least 1");
        }
        if !(self.pointer_temperature > 0.0) || !(self.log_std_min <= self.log_std_max) {
            return bad("pointer_temperature must be positive and log_std_min <= log_std_max");
        }
        let u = &self.update;
        let r = &self.rewards;
        if !(u.beta_awr > 0.0 && u.awr_clip >= 1.0 && r.gamma > 0.0 && r.gamma <= 1.0) {
            return bad("beta_awr must be positive, awr_clip at least 1, gamma in (0, 1]");
        }
        Ok(())
    }
    /// The configuration without the iteration count (which `--resume` may extend).
    fn resumable(&self) -> FinetuneConfig {
        FinetuneConfig {
            iters: 0,
            ..self.clone()
        }
    }
}

/// One line of `finetune_log.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct LogLine {
    pub iteration: usize,
    pub tasks: Vec<String>,
    pub rollouts: usize,
    /// Success rate of the iteration's rollouts (sampling on).
    pub sr: f64,
    pub pscr: f64,
    pub mean_r_high: f64,
    /// Fraction of groups whose returns were all equal (no pointer signal).
    pub zero_signal_groups: f64,
    pub kl_pointer: f64,
    pub kl_solver: f64,
    pub pointer_entropy: f64,
    pub pointer_loss: f64,
    pub solver_loss: f64,
    /// Per rollout means of the weighted low-level terms.
    pub prog: f64,
    pub sub: f64,
    pub sm: f64,
    pub gr: f64,
    pub boundaries_paid: f64,
    pub boundaries_unpaid: f64,
    pub stopped_early: f64,
    pub mean_steps: f64,
    pub pointer_decisions: usize,
    pub solver_decisions: usize,
    pub prototypes: usize,
    /// Wall times (seconds): collection, update, the whole iteration; mean rollout time.
    pub collect_s: f64,
    pub update_s: f64,
    pub wall_s: f64,
    pub rollout_s: f64,
}

/// How a run is driven.
#[derive(Clone, Debug, Default)]
pub struct FinetuneOptions {
    /// The BC policy to start from (ignored on resume: `OUT/anchor` is used).
    pub policy: PathBuf,
    pub out: PathBuf,
    pub resume: bool,
    pub threads: usize,
    pub progress: bool,
    /// Stop after this many iterations of this invocation (tests of resume).
    pub stop_after: Option<usize>,
    /// Replace a run already in `out` (without it, a fresh run there is refused: E0960).
    pub force: bool,
}

/// What a run returns.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct FinetuneReport {
    pub format: &'static str,
    pub out: PathBuf,
    pub flat: bool,
    pub iterations: usize,
    pub tasks: usize,
    pub log: Vec<LogLine>,
    pub wall_s: f64,
}

/// A compiled task the fine-tuner can run.
struct Job<'a> {
    key: String,
    spec: &'a TaskSpec,
    plan: &'a Plan,
    horizon: u32,
}

fn internal(e: candle_core::Error) -> Diagnostic {
    Diagnostic::new(Code::Internal, format!("the RL update failed: {e}"))
}

/// Seeds the prototypes from the segment ends of demonstrations of the suite's tasks
/// (matched by suite, task and an identical plan).
pub fn seed_prototypes(protos: &mut Prototypes, tasks: &[TaskSpec], demos: &[Episode]) -> usize {
    let mut added = 0;
    for ep in demos.iter().filter(|e| e.success) {
        let Some(spec) = tasks
            .iter()
            .find(|t| t.suite == ep.suite && t.task == ep.task)
        else {
            continue;
        };
        let Ok(plan) = &spec.plan else { continue };
        if plan.steps.len() != ep.plan.steps.len()
            || plan
                .steps
                .iter()
                .zip(&ep.plan.steps)
                .any(|(a, b)| a.op != b.op || a.args != b.args)
        {
            continue;
        }
        let key = format!("{}/{}", spec.suite, spec.task);
        for (i, st) in ep.steps.iter().enumerate() {
            let last = i + 1 == ep.steps.len();
            let ends = last || ep.steps[i + 1].primitive != st.primitive;
            if ends && st.primitive < plan.steps.len() {
                protos.push(
                    &key,
                    st.primitive,
                    rewards::state_features(&st.obs, &plan.steps[st.primitive]),
                );
                added += 1;
            }
        }
    }
    added
}

/// Runs (or resumes) the fine-tuner on `tasks`; `demos` seed the prototypes of a fresh run.
pub fn finetune(
    tasks: &[TaskSpec],
    demos: &[Episode],
    cfg: &FinetuneConfig,
    opts: &FinetuneOptions,
) -> Result<FinetuneReport, Diagnostic> {
    cfg.validate()?;
    let started = std::time::Instant::now();
    let jobs: Vec<Job> = tasks
        .iter()
        .filter_map(|t| {
            t.plan.as_ref().ok().map(|plan| Job {
                key: format!("{}/{}", t.suite, t.task),
                spec: t,
                plan,
                horizon: cfg.horizon.unwrap_or_else(|| horizon_for_suite(&t.suite)),
            })
        })
        .filter(|j| !j.plan.steps.is_empty())
        .collect();
    if jobs.is_empty() {
        return Err(Diagnostic::new(
            Code::EvalSuite,
            "no task of the suite compiles to a plan: nothing to fine-tune on",
        ));
    }
    let keys: Vec<String> = jobs.iter().map(|j| j.key.clone()).collect();
    let mut st = if opts.resume && state::exists(&opts.out)? {
        let st = state::load(&opts.out, &keys)?;
        if st.config.resumable() != cfg.resumable() {
            return Err(Diagnostic::new(
                Code::CheckpointMismatch,
                format!(
                    "`{}` was written by a run with another configuration",
                    opts.out.display()
                ),
            )
            .with_help(
                "resume with the same options (only --iters may change), or start in a new --out",
            ));
        }
        st
    } else {
        crate::files::refuse_overwrite(
            &opts.out,
            &[state::STATE_FILE, checkpoint::CONFIG_FILE],
            opts.force,
            "fine-tuning run",
            "pass --resume to continue it, --force to replace it, or choose another --out",
        )?;
        let policy = state::trained(checkpoint::load(&opts.policy)?);
        let anchor = checkpoint::load(&opts.policy)?;
        let mut protos = Prototypes::new(cfg.prototype_cap);
        seed_prototypes(&mut protos, tasks, demos);
        let opt = Optimisers::new(&policy, &cfg.update).map_err(internal)?;
        let st = RunState {
            config: cfg.clone(),
            tasks: keys.clone(),
            iteration: 0,
            policy: Arc::new(policy),
            anchor: Arc::new(anchor),
            opt,
            protos,
            baselines: Baselines::default(),
            stats: TaskStats::new(keys.len(), cfg.sample_floor),
            log: Vec::new(),
        };
        state::save_anchor(&opts.out, &st.anchor)?;
        state::save(&opts.out, &st)?;
        st
    };
    st.config.iters = cfg.iters;
    let mut ran = 0usize;
    while st.iteration < cfg.iters {
        if opts.stop_after.is_some_and(|n| ran >= n) {
            break;
        }
        let line = iterate(&mut st, &jobs, cfg, opts)?;
        if !(line.pointer_loss.is_finite() && line.solver_loss.is_finite()) {
            return Err(Diagnostic::new(
                Code::TrainDiverged,
                format!("iteration {}: a loss became non-finite", line.iteration),
            ));
        }
        st.log.push(line);
        st.iteration += 1;
        state::save(&opts.out, &st)?;
        ran += 1;
    }
    Ok(FinetuneReport {
        format: "nsvla.finetune/1",
        out: opts.out.clone(),
        flat: cfg.flat,
        iterations: st.iteration,
        tasks: jobs.len(),
        log: st.log.clone(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// One iteration: collect, score, update, refresh the prototypes; returns its log line.
fn iterate(
    st: &mut RunState,
    jobs: &[Job],
    cfg: &FinetuneConfig,
    opts: &FinetuneOptions,
) -> Result<LogLine, Diagnostic> {
    let t0 = std::time::Instant::now();
    let it = st.iteration;
    let chosen = st.stats.choose(cfg.seed, it, cfg.tasks_per_iter, cfg.group);
    let work: Vec<(usize, usize)> = chosen
        .iter()
        .flat_map(|&t| (0..cfg.group).map(move |i| (t, i)))
        .collect();
    let snapshots: Vec<_> = jobs.iter().map(|j| st.protos.of_task(&j.key)).collect();
    let bar = if opts.progress {
        indicatif::ProgressBar::new(work.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{spinner}} iteration {}/{} [{{bar:30}}] {{pos}}/{{len}} rollouts {{elapsed_precise}} eta {{eta}}",
            it + 1,
            cfg.iters
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let policy = Arc::clone(&st.policy);
    let rollouts: Vec<Rollout> = nsvla_support::par::map(opts.threads, &work, |&(t, i)| {
        let j = &jobs[t];
        let c = CollectConfig {
            sampling: RlSampling {
                seed: sampling::sampler_seed(cfg.seed, it, &j.key, i),
                pointer_temperature: cfg.pointer_temperature,
                log_std_min: cfg.log_std_min,
                log_std_max: cfg.log_std_max,
            },
            horizon: j.horizon,
            patience: cfg.patience,
            min_progress: cfg.min_progress,
        };
        let seed = sampling::rollout_seed(cfg.seed, it, &j.key, i);
        let r = collect::rollout(&policy, j.spec, j.plan, seed, &snapshots[t], &c);
        bar.inc(1);
        r
    });
    bar.finish_and_clear();
    let collect_s = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();

    // Score every rollout with the prototypes of this iteration.
    let scored: Vec<Scored> = work
        .iter()
        .zip(&rollouts)
        .map(|(&(t, _), r)| {
            let phi: Vec<f64> = r
                .chunks
                .iter()
                .map(|c| rewards::potential_in(&snapshots[t], c.m, &c.ell))
                .collect();
            rewards::score(&cfg.rewards, r.success, &r.chunks, &phi)
        })
        .collect();

    // Advantages and the batch.
    let mut batch = Batch {
        cls_width: st
            .policy
            .classifier
            .as_ref()
            .map(|_| {
                rollouts
                    .iter()
                    .flat_map(|r| r.decisions.iter())
                    .find_map(|d| d.cls_row.as_ref().map(|r| r.len()))
                    .unwrap_or(0)
            })
            .unwrap_or(0),
        ..Batch::default()
    };
    let mut zero_groups = 0usize;
    let mut solver_adv: Vec<f64> = Vec::new();
    let mut baseline_samples: Vec<(String, usize, f64)> = Vec::new();
    let mut sigma: Option<Vec<f32>> = None;
    for (g, &t) in chosen.iter().enumerate() {
        let idx: Vec<usize> = (g * cfg.group..(g + 1) * cfg.group).collect();
        let returns: Vec<f64> = idx
            .iter()
            .map(|&k| {
                if cfg.flat {
                    scored[k].r_task
                } else {
                    scored[k].r_high
                }
            })
            .collect();
        let (adv, signal) = update::group_advantages(&returns, cfg.flat);
        if !signal {
            zero_groups += 1;
        }
        let successes = idx.iter().filter(|&&k| rollouts[k].success).count();
        st.stats.observe(t, successes, cfg.group);
        for (a, &k) in adv.iter().zip(&idx) {
            let r = &rollouts[k];
            for d in &r.decisions {
                if let Some(row) = d.cls_row.as_ref().filter(|r| r.len() == batch.cls_width) {
                    batch.cls_rows.extend_from_slice(row);
                    batch.cls_taken.push(u8::from(d.pointer.boundary));
                    batch.cls_adv.push(*a as f32);
                }
            }
            if cfg.flat && !signal {
                continue;
            }
            for (j, d) in r.decisions.iter().enumerate() {
                if batch.sol_width == 0 {
                    batch.sol_width = d.solver_row.len();
                }
                if d.solver_row.len() != batch.sol_width {
                    continue;
                }
                batch.sol_rows.extend_from_slice(&d.solver_row);
                batch.targets.extend_from_slice(&r.executed[j]);
                let out = r.executed[j].len();
                let n_exec = r.executed_steps[j] * crate::obs::ACTION_DIM;
                batch
                    .mask
                    .extend((0..out).map(|q| if q < n_exec { 1.0f32 } else { 0.0 }));
                sigma.get_or_insert_with(|| d.log_std.clone());
                if cfg.flat {
                    solver_adv.push(*a);
                } else {
                    let m = r.chunks[j].m;
                    let g_t = scored[k].low_return[j];
                    let b = st.baselines.get(&jobs[t].key, m).unwrap_or(g_t);
                    solver_adv.push(g_t - b);
                    baseline_samples.push((jobs[t].key.clone(), m, g_t));
                }
            }
        }
    }
    let awr_in = if cfg.flat {
        solver_adv.clone()
    } else {
        update::standardise_batch(&solver_adv)
    };
    batch.sol_w = update::awr_weights(&awr_in, cfg.update.beta_awr, cfg.update.awr_clip)
        .into_iter()
        .map(|w| w as f32)
        .collect();
    batch.inv_2var = sigma
        .unwrap_or_default()
        .iter()
        .map(|l| 0.5 / (2.0 * l).exp())
        .collect();
    let stats = update::update(
        &st.policy,
        &st.anchor,
        &mut st.opt,
        &batch,
        &cfg.update,
        cfg.pointer_temperature as f64,
    )
    .map_err(internal)?;
    st.baselines
        .update(&baseline_samples, cfg.update.baseline_decay);

    // Refresh the prototypes from successful segments (between iterations).
    for (&(t, _), r) in work.iter().zip(&rollouts) {
        let key = &jobs[t].key;
        for c in &r.chunks {
            if let (true, true, Some(ell)) = (c.boundary, c.boundary_verified, &c.ell_left) {
                st.protos.push(key, c.m - 1, ell.clone());
            }
        }
        if let Some((m, ell)) = &r.final_ell {
            st.protos.push(key, *m, ell.clone());
        }
    }
    let update_s = t1.elapsed().as_secs_f64();
    let n = rollouts.len().max(1) as f64;
    Ok(LogLine {
        iteration: it,
        tasks: chosen.iter().map(|&t| jobs[t].key.clone()).collect(),
        rollouts: rollouts.len(),
        sr: rollouts.iter().filter(|r| r.success).count() as f64 / n,
        pscr: mean(rollouts.iter().map(|r| r.pscr)),
        mean_r_high: mean(scored.iter().map(|s| s.r_high)),
        zero_signal_groups: zero_groups as f64 / chosen.len().max(1) as f64,
        kl_pointer: stats.kl_pointer,
        kl_solver: stats.kl_solver,
        pointer_entropy: stats.pointer_entropy,
        pointer_loss: stats.pointer_loss,
        solver_loss: stats.solver_loss,
        prog: mean(scored.iter().map(|s| s.prog)),
        sub: mean(scored.iter().map(|s| s.sub)),
        sm: mean(scored.iter().map(|s| s.sm)),
        gr: mean(scored.iter().map(|s| s.gr)),
        boundaries_paid: mean(scored.iter().map(|s| s.boundaries_paid as f64)),
        boundaries_unpaid: mean(scored.iter().map(|s| s.boundaries_unpaid as f64)),
        stopped_early: rollouts.iter().filter(|r| r.stopped_early).count() as f64 / n,
        mean_steps: mean(rollouts.iter().map(|r| r.steps as f64)),
        pointer_decisions: batch.pointer_decisions(),
        solver_decisions: batch.solver_decisions(),
        prototypes: st.protos.len(),
        collect_s,
        update_s,
        wall_s: t0.elapsed().as_secs_f64(),
        rollout_s: mean(rollouts.iter().map(|r| r.wall_s)),
    })
}

/// The log of a run directory (for `--plot` of another run).
pub fn read_log(out: &Path) -> Result<Vec<LogLine>, Diagnostic> {
    state::read_log(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::controller::Execution;
    use crate::policy::features::{ArchConfig, OpVocab};
    use crate::policy::Policy;
    use crate::run::tasks::load_suite;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("nsvla-finetune-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    /// A small untrained policy saved as a checkpoint, and one LIBERO task.
    fn fixture(name: &str) -> (PathBuf, Vec<TaskSpec>) {
        let arch = ArchConfig {
            horizon: 4,
            d_embed: 32,
            solver_hidden: 32,
            solver_blocks: 1,
            cls_hidden: 16,
            ..ArchConfig::default()
        };
        let policy = Policy::untrained(
            arch,
            OpVocab::new(["pick", "place_on", "place_in", "open", "turn_on"]),
            3,
        );
        let dir = tmp(name).join("bc");
        checkpoint::save(&policy, &dir, "model.safetensors").unwrap();
        let task = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests/libero/libero_goal/open_the_top_drawer_and_put_the_bowl_inside.bddl");
        (dir, load_suite(&task).unwrap())
    }

    fn tiny() -> FinetuneConfig {
        FinetuneConfig {
            iters: 2,
            group: 2,
            tasks_per_iter: 1,
            seed: 5,
            horizon: Some(24),
            patience: 12,
            update: UpdateConfig {
                steps: 2,
                ..UpdateConfig::default()
            },
            ..FinetuneConfig::default()
        }
    }

    fn run(
        policy: &Path,
        tasks: &[TaskSpec],
        out: &Path,
        cfg: &FinetuneConfig,
        threads: usize,
        resume: bool,
        stop_after: Option<usize>,
    ) -> FinetuneReport {
        let opts = FinetuneOptions {
            policy: policy.to_path_buf(),
            out: out.to_path_buf(),
            resume,
            threads,
            progress: false,
            stop_after,
            force: false,
        };
        finetune(tasks, &[], cfg, &opts).unwrap()
    }

    /// The log without its wall times.
    fn timeless(log: &[LogLine]) -> Vec<LogLine> {
        log.iter()
            .map(|l| LogLine {
                collect_s: 0.0,
                update_s: 0.0,
                wall_s: 0.0,
                rollout_s: 0.0,
                ..l.clone()
            })
            .collect()
    }

    fn bytes(dir: &Path, name: &str) -> Vec<u8> {
        std::fs::read(dir.join(name)).unwrap()
    }

    #[test]
    fn same_seed_same_result_and_a_killed_run_resumes_to_it_bit_for_bit() {
        let (policy, tasks) = fixture("resume");
        let root = policy.parent().unwrap().to_path_buf();
        let cfg = tiny();
        let a = root.join("a");
        let ra = run(&policy, &tasks, &a, &cfg, 1, false, None);
        assert_eq!(ra.iterations, 2);
        // The same run on two threads.
        let b = root.join("b");
        let rb = run(&policy, &tasks, &b, &cfg, 2, false, None);
        // Killed after one iteration, then resumed.
        let c = root.join("c");
        let rc1 = run(&policy, &tasks, &c, &cfg, 2, false, Some(1));
        assert_eq!(rc1.iterations, 1);
        let rc = run(Path::new("/nonexistent"), &tasks, &c, &cfg, 1, true, None);
        assert_eq!(rc.iterations, 2);
        for (name, dir) in [("b", &b), ("c", &c)] {
            for f in ["model.safetensors", "rl-0002.safetensors", "config.json"] {
                assert!(bytes(&a, f) == bytes(dir, f), "{name}: {f} differs");
            }
        }
        assert_eq!(timeless(&ra.log), timeless(&rb.log));
        assert_eq!(timeless(&ra.log), timeless(&rc.log));
        assert_eq!(timeless(&read_log(&c).unwrap()), timeless(&ra.log));
        // It learned something, and the result is an ordinary checkpoint.
        assert!(bytes(&a, "model.safetensors") != bytes(&policy, "model.safetensors"));
        assert!(ra
            .log
            .iter()
            .all(|l| l.solver_decisions > 0 && l.kl_solver >= 0.0));
        assert!(ra.log[1].kl_solver > 0.0, "{:?}", ra.log[1]);
        checkpoint::load(&a).unwrap();
        // Resuming with another configuration is refused.
        let other = FinetuneConfig {
            group: 3,
            ..cfg.clone()
        };
        let opts = FinetuneOptions {
            policy: policy.clone(),
            out: a.clone(),
            resume: true,
            threads: 1,
            progress: false,
            stop_after: None,
            force: false,
        };
        let e = finetune(&tasks, &[], &other, &opts).err().unwrap();
        assert_eq!(e.code, Code::CheckpointMismatch);
        // A different seed is a different run.
        let d = root.join("d");
        run(
            &policy,
            &tasks,
            &d,
            &FinetuneConfig { seed: 6, ..cfg },
            2,
            false,
            None,
        );
        assert!(bytes(&a, "model.safetensors") != bytes(&d, "model.safetensors"));
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn the_fine_tuned_checkpoint_executes_open_loop_whatever_its_start_names() {
        let (bc, tasks) = fixture("execution");
        let root = bc.parent().unwrap().to_path_buf();
        let ensembled = Execution {
            replan_every: 1,
            ensemble: Some(0.1),
            pointer_every: 0,
            grip_close_above: None,
        };
        let mut start = checkpoint::load(&bc).unwrap();
        start.config.execution = Some(ensembled.clone());
        let p = root.join("ensembled");
        checkpoint::save(&start, &p, "model.safetensors").unwrap();
        let out = root.join("out");
        let cfg = FinetuneConfig { iters: 2, ..tiny() };
        run(&p, &tasks, &out, &cfg, 1, false, Some(1));
        let h = start.config.arch.horizon;
        let after_one = checkpoint::load(&out).unwrap();
        assert_eq!(after_one.config.execution, None);
        assert_eq!(after_one.execution(), Execution::open_loop(h));
        // The anchor keeps the start's config; a resumed run writes open loop too.
        let anchor = checkpoint::load(&out.join(state::ANCHOR_DIR)).unwrap();
        assert_eq!(anchor.config.execution, Some(ensembled));
        run(&p, &tasks, &out, &cfg, 1, true, None);
        assert_eq!(checkpoint::load(&out).unwrap().config.execution, None);
        let _ = std::fs::remove_dir_all(&root);
    }
}
