//! Evaluation: run a controller (the learned policy, an ablation, or the scripted expert
//! for reference) on every task of a suite directory, several episodes each, and report
//! success rate (SR) per task and per suite, PSCR (plan-stage completion rate, computed by
//! the episode runner from each primitive's terminal condition), mean episode length, and
//! why each failed episode failed ([`diagnose`]).
//!
//! - Tasks: every `.bddl` file under the directory (sorted by path); the suite is the
//!   file's parent directory name. Each task's instruction (its `(:language ...)`) is
//!   compiled by the real compiler (`nsvla_compiler::driver`); a task whose instruction does
//!   not compile counts as failed in every episode and says why.
//! - Episodes: episode `j` of task `t` uses the world seed `fnv1a("eval", seed, t, j)`, so
//!   results do not depend on the thread count or scheduling; episodes run on `threads`
//!   worker threads (one candle thread each). Horizons are LIBERO's per-suite limits.
//! - `oracle_pointer`: the learned policy's pointer advances on the active step's terminal
//!   condition instead of the classifier, which splits failures between pointer and solver.
//! - `perturb`: one robustness perturbation ([`perturb`]; instruction rewrites from
//!   [`rewrite`]) applied to every episode; [`robust`] runs the clean suite and each
//!   perturbation on the same episode seeds and reports SR per kind and level and the
//!   robustness ratio.
//! - [`table`] renders the report as text, [`plot`] as a PNG.

pub mod diagnose;
pub mod perturb;
mod plot;
pub mod rewrite;
pub mod robust;
mod table;

pub use plot::plot;
pub use table::{robust_table, table};

use crate::control::Controller;
use crate::expert::ScriptedExpert;
use crate::policy::controller::{Execution, NsController};
use crate::policy::features::OpVocab;
use crate::policy::Policy;
use crate::run::episode::{horizon_for_suite, run_episode, NoObserver};
use crate::run::tasks::TaskSpec;
use crate::sim::{SimConfig, World};
use diagnose::{Diagnosis, StepTrace};
use nsvla_compiler::diag::Diagnostic;
use nsvla_compiler::ir::Plan;
use nsvla_compiler::scene::model::Scene;
use nsvla_support::hash::fnv1a;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// Which controller is evaluated.
#[derive(Clone)]
pub enum Agent {
    Learned(Arc<Policy>),
    /// The privileged scripted expert (a reference, not a learned result).
    Expert,
}

impl Agent {
    pub fn name(&self) -> String {
        match self {
            Agent::Learned(p) => p.variant().as_str().to_string(),
            Agent::Expert => "scripted".into(),
        }
    }
    fn controller(&self, scene: &Scene, cfg: &EvalConfig) -> Box<dyn Controller> {
        match self {
            Agent::Learned(p) => {
                let mut c = NsController::new(Arc::clone(p));
                if let Some(e) = &cfg.execution {
                    c = c.with_execution(e.clone());
                }
                if cfg.oracle_pointer {
                    c = c.with_oracle_pointer();
                }
                Box::new(c)
            }
            Agent::Expert => Box::new(ScriptedExpert::new(scene)),
        }
    }
    /// The pointer's stuck window in control steps (`w·H`, w = 3 decisions).
    fn window(&self) -> u32 {
        match self {
            Agent::Learned(p) => 3 * p.config.arch.horizon as u32,
            Agent::Expert => 24,
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct EvalConfig {
    pub episodes: usize,
    pub seed: u64,
    pub threads: usize,
    /// Overrides the per-suite horizons (for quick checks).
    pub horizon: Option<u32>,
    /// Advance the learned policy's pointer on the terminal conditions.
    pub oracle_pointer: bool,
    /// How the learned policy executes its chunks (`None`: the paper's open loop).
    pub execution: Option<Execution>,
    /// A robustness perturbation applied to every episode.
    pub perturb: Option<perturb::Perturbation>,
    /// The compiled instruction rewrites of a `language` perturbation, per task.
    pub rewrites: Option<Arc<rewrite::Rewrites>>,
}

#[derive(Clone, Debug, Serialize, PartialEq, schemars::JsonSchema)]
pub struct EpisodeOutcome {
    pub seed: u64,
    pub success: bool,
    pub steps: u32,
    pub pscr: f64,
    /// Primitives completed, in plan order.
    pub completed: Vec<bool>,
    pub error: Option<String>,
    /// Per plan step: pointer arrival, first time its condition held, completion.
    pub trace: Vec<StepTrace>,
    pub diagnosis: Diagnosis,
    /// What the perturbation did in this episode (perturbed evaluations only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub perturbation: Option<String>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct TaskResult {
    pub suite: String,
    pub task: String,
    pub instruction: String,
    pub plan: Vec<String>,
    pub compile_error: Option<String>,
    pub episodes: Vec<EpisodeOutcome>,
    pub success_rate: f64,
    pub pscr: f64,
    pub mean_steps: f64,
    /// Failed episodes by cause (`solver@pick`, `pointer_premature@pick`, ...).
    pub causes: BTreeMap<String, usize>,
    pub premature_advances: usize,
    pub stuck_steps: usize,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct SuiteResult {
    pub suite: String,
    pub tasks: usize,
    pub episodes: usize,
    pub success_rate: f64,
    pub pscr: f64,
    pub mean_steps: f64,
    pub causes: BTreeMap<String, usize>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct EvalReport {
    pub format: &'static str,
    pub agent: String,
    pub seed: u64,
    pub episodes_per_task: usize,
    pub threads: usize,
    pub oracle_pointer: bool,
    /// The execution settings used (learned policies).
    pub execution: Option<Execution>,
    /// The robustness perturbation applied (`robot=2`, ...), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub perturbation: Option<String>,
    pub tasks: Vec<TaskResult>,
    pub suites: Vec<SuiteResult>,
    pub overall: SuiteResult,
    /// Primitives of the evaluated plans the policy never saw in training.
    pub unseen_primitives: Vec<String>,
    pub wall_s: f64,
}

/// World seed of episode `j` of task `t`.
pub fn episode_seed(seed: u64, task: &str, j: usize) -> u64 {
    fnv1a(format!("eval|{seed}|{task}|{j}").as_bytes())
}

fn not_run(seed: u64, steps: usize, why: String, cause: &str) -> EpisodeOutcome {
    EpisodeOutcome {
        seed,
        success: false,
        steps: 0,
        pscr: 0.0,
        completed: vec![false; steps],
        error: Some(why),
        trace: Vec::new(),
        diagnosis: Diagnosis::not_run(cause),
        perturbation: None,
    }
}

fn run_one(
    agent: &Agent,
    spec: &TaskSpec,
    plan: &Plan,
    seed: u64,
    horizon: u32,
    cfg: &EvalConfig,
) -> EpisodeOutcome {
    let sim_error = |d: Diagnostic| {
        let why = format!("{}: {}", d.code, d.message);
        not_run(seed, plan.steps.len(), why, "sim_error")
    };
    let (scene, late) = match &cfg.perturb {
        Some(p) => p.scene(&spec.scene, seed),
        None => (std::borrow::Cow::Borrowed(&spec.scene), 0),
    };
    let mut world = match World::with_late_objects(&scene, seed, SimConfig::default(), late) {
        Ok(w) => w,
        Err(d) => return sim_error(d),
    };
    let mut note = None;
    let mut ctrl = agent.controller(&scene, cfg);
    if let Some(p) = &cfg.perturb {
        match p.apply(&mut world, seed) {
            Ok(n) => note = Some(n),
            Err(d) => return sim_error(d),
        }
        ctrl = p.wrap(ctrl, seed);
    }
    let r = run_episode(&mut world, plan, ctrl.as_mut(), horizon, &mut NoObserver);
    let trace = diagnose::trace(&r.primitives);
    let mut diagnosis = diagnose::diagnose(&trace, r.success, r.steps, agent.window());
    if r.error.is_some() && !r.success {
        diagnosis.cause = "sim_error".into();
    }
    EpisodeOutcome {
        seed,
        success: r.success,
        steps: r.steps,
        pscr: r.pscr,
        completed: r.primitives.iter().map(|p| p.completed).collect(),
        error: r.error.map(|d| format!("{}: {}", d.code, d.message)),
        trace,
        diagnosis,
        perturbation: note,
    }
}

fn causes<'a>(eps: impl Iterator<Item = &'a EpisodeOutcome>) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for e in eps.filter(|e| !e.success) {
        *out.entry(e.diagnosis.key()).or_default() += 1;
    }
    out
}

fn summarise(name: &str, tasks: &[&TaskResult]) -> SuiteResult {
    let eps: Vec<&EpisodeOutcome> = tasks.iter().flat_map(|t| t.episodes.iter()).collect();
    let n = eps.len().max(1) as f64;
    SuiteResult {
        suite: name.to_string(),
        tasks: tasks.len(),
        episodes: eps.len(),
        success_rate: eps.iter().filter(|e| e.success).count() as f64 / n,
        pscr: eps.iter().map(|e| e.pscr).sum::<f64>() / n,
        mean_steps: eps.iter().map(|e| e.steps as f64).sum::<f64>() / n,
        causes: causes(eps.iter().copied()),
    }
}

/// Runs every (task, episode) job on the worker threads; outcomes in job order.
fn run_jobs(
    agent: &Agent,
    tasks: &[TaskSpec],
    cfg: &EvalConfig,
    progress: bool,
) -> Vec<EpisodeOutcome> {
    let jobs: Vec<(usize, usize)> = (0..tasks.len())
        .flat_map(|t| (0..cfg.episodes).map(move |j| (t, j)))
        .collect();
    let bar = crate::learn::progress::bar(
        progress,
        jobs.len() as u64,
        "{spinner} eval [{bar:30}] {pos}/{len} episodes {elapsed_precise} eta {eta} {msg}",
    );
    let successes = AtomicUsize::new(0);
    let outcomes = nsvla_support::par::map(cfg.threads, &jobs, |&(t, j)| {
        let spec = &tasks[t];
        let seed = episode_seed(cfg.seed, &format!("{}/{}", spec.suite, spec.task), j);
        let rewrite = cfg.rewrites.as_ref().map(|r| r.pick(t, j));
        let plan = rewrite.map(|r| &r.plan).unwrap_or(&spec.plan);
        let mut out = match plan {
            Ok(plan) => {
                let horizon = cfg
                    .horizon
                    .unwrap_or_else(|| horizon_for_suite(&spec.suite));
                run_one(agent, spec, plan, seed, horizon, cfg)
            }
            Err(e) => not_run(
                seed,
                0,
                format!("the instruction does not compile: {e}"),
                "compile_error",
            ),
        };
        if let Some(r) = rewrite {
            out.perturbation = Some(format!("rewrite {}: {}", r.id, r.instruction));
        }
        if out.success {
            successes.fetch_add(1, Ordering::SeqCst);
        }
        bar.inc(1);
        let done = bar.position().max(1);
        bar.set_message(format!(
            "SR {:.1}%",
            100.0 * successes.load(Ordering::SeqCst) as f64 / done as f64
        ));
        out
    });
    bar.finish_and_clear();
    outcomes
}

fn plan_text(plan: &Plan) -> Vec<String> {
    plan.steps
        .iter()
        .map(|s| {
            let args: Vec<&str> = s.args.values().filter_map(|v| v.as_str()).collect();
            format!("{}({})", s.op, args.join(", "))
        })
        .collect()
}

fn task_result(spec: &TaskSpec, episodes: Vec<EpisodeOutcome>) -> TaskResult {
    let n = episodes.len().max(1) as f64;
    TaskResult {
        suite: spec.suite.clone(),
        task: spec.task.clone(),
        instruction: spec.instruction.clone(),
        plan: spec.plan.as_ref().map(plan_text).unwrap_or_default(),
        compile_error: spec.plan.as_ref().err().cloned(),
        success_rate: episodes.iter().filter(|e| e.success).count() as f64 / n,
        pscr: episodes.iter().map(|e| e.pscr).sum::<f64>() / n,
        mean_steps: episodes.iter().map(|e| e.steps as f64).sum::<f64>() / n,
        causes: causes(episodes.iter()),
        premature_advances: episodes
            .iter()
            .map(|e| e.diagnosis.premature_advances)
            .sum(),
        stuck_steps: episodes.iter().map(|e| e.diagnosis.stuck_steps).sum(),
        episodes,
    }
}

/// Evaluates `agent` on `tasks`.
pub fn evaluate(agent: &Agent, tasks: &[TaskSpec], cfg: &EvalConfig, progress: bool) -> EvalReport {
    let started = std::time::Instant::now();
    let mut results = run_jobs(agent, tasks, cfg, progress).into_iter();
    let task_results: Vec<TaskResult> = tasks
        .iter()
        .map(|spec| {
            let episodes = (0..cfg.episodes)
                .map(|_| results.next().expect("one outcome per job"))
                .collect();
            task_result(spec, episodes)
        })
        .collect();
    let mut suite_names: Vec<String> = task_results.iter().map(|t| t.suite.clone()).collect();
    suite_names.sort();
    suite_names.dedup();
    let suites = suite_names
        .iter()
        .map(|s| {
            let of: Vec<&TaskResult> = task_results.iter().filter(|t| &t.suite == s).collect();
            summarise(s, &of)
        })
        .collect();
    let overall = summarise("all", &task_results.iter().collect::<Vec<_>>());
    let (unseen_primitives, execution) = match agent {
        Agent::Learned(p) => (
            unseen_ops(&p.config.vocab, tasks),
            Some(cfg.execution.clone().unwrap_or_else(|| p.execution())),
        ),
        Agent::Expert => (Vec::new(), None),
    };
    EvalReport {
        format: "nsvla.eval/2",
        agent: agent.name(),
        seed: cfg.seed,
        episodes_per_task: cfg.episodes,
        threads: cfg.threads,
        oracle_pointer: cfg.oracle_pointer,
        execution,
        perturbation: cfg.perturb.map(|p| p.spec()),
        tasks: task_results,
        suites,
        overall,
        unseen_primitives,
        wall_s: started.elapsed().as_secs_f64(),
    }
}

fn unseen_ops(vocab: &OpVocab, tasks: &[TaskSpec]) -> Vec<String> {
    let mut out: Vec<String> = tasks
        .iter()
        .filter_map(|t| t.plan.as_ref().ok())
        .flat_map(|p| p.steps.iter().map(|s| s.op.clone()))
        .filter(|op| vocab.index(op) == 0)
        .collect();
    out.sort();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episode_seeds_are_stable_and_distinct() {
        assert_eq!(episode_seed(0, "a/b", 0), episode_seed(0, "a/b", 0));
        assert_ne!(episode_seed(0, "a/b", 0), episode_seed(0, "a/b", 1));
        assert_ne!(episode_seed(0, "a/b", 0), episode_seed(1, "a/b", 0));
    }

    fn task() -> Vec<TaskSpec> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(
            "../tests/libero/libero_spatial/pick_up_the_black_bowl_from_table_center_and_place_it_on_the_plate.bddl",
        );
        crate::run::tasks::load_suite(&path).unwrap()
    }

    fn untrained() -> Agent {
        let arch = crate::policy::features::ArchConfig {
            horizon: 4,
            d_embed: 32,
            solver_hidden: 32,
            solver_blocks: 1,
            cls_hidden: 16,
            ..Default::default()
        };
        Agent::Learned(Arc::new(Policy::untrained(
            arch,
            OpVocab::new(["pick", "place_on"]),
            7,
        )))
    }

    #[test]
    fn an_oracle_pointer_eval_attributes_a_failure_to_the_solver() {
        let cfg = EvalConfig {
            episodes: 2,
            seed: 3,
            threads: 2,
            horizon: Some(24),
            oracle_pointer: true,
            execution: None,
            ..Default::default()
        };
        let r = evaluate(&untrained(), &task(), &cfg, false);
        assert!(r.oracle_pointer);
        assert_eq!(r.format, "nsvla.eval/2");
        let t = &r.tasks[0];
        assert_eq!(t.episodes.len(), 2);
        for e in &t.episodes {
            // An untrained solver never grasps the bowl; the oracle keeps the pointer on
            // the pick, so the failure is the solver's, on the pick.
            assert!(!e.success);
            assert_eq!(e.diagnosis.key(), "solver@pick", "{e:?}");
            assert_eq!(e.trace.len(), 2);
            assert_eq!(e.trace[0].reached_at, Some(0));
            assert_eq!(e.trace[1].reached_at, None, "never advanced past the pick");
            assert_eq!(e.diagnosis.premature_advances, 0);
        }
        assert_eq!(t.causes.get("solver@pick"), Some(&2));
        assert_eq!(r.overall.causes, t.causes);
    }

    #[test]
    fn a_classifier_that_leaves_an_unfinished_pick_is_blamed_on_the_pointer() {
        // The same untrained policy with its own (random) classifier over a long enough
        // horizon: wherever it advanced past the pick before holding, the cause is the
        // pointer's, and the per-task tally counts exactly the failed episodes.
        let cfg = EvalConfig {
            episodes: 2,
            seed: 3,
            threads: 2,
            horizon: Some(24),
            oracle_pointer: false,
            execution: Some(Execution {
                replan_every: 2,
                ensemble: Some(0.5),
                pointer_every: 0,
                grip_close_above: Some(0.5),
            }),
            ..Default::default()
        };
        let r = evaluate(&untrained(), &task(), &cfg, false);
        let t = &r.tasks[0];
        for e in &t.episodes {
            let advanced = e.trace[1].reached_at.is_some();
            let held = e.trace[0].completed_at.is_some();
            if advanced && !held {
                assert_eq!(e.diagnosis.key(), "pointer_premature@pick", "{e:?}");
            } else if !advanced {
                assert_eq!(e.diagnosis.key(), "solver@pick", "{e:?}");
            }
        }
        let failed = t.episodes.iter().filter(|e| !e.success).count();
        assert_eq!(t.causes.values().sum::<usize>(), failed);
        assert_eq!(r.execution.as_ref().unwrap().replan_every, 2);
    }
}
