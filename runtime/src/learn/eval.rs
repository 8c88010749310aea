//! Evaluation: run a controller (the learned policy, an ablation, or the scripted expert
//! for reference) on every task of a suite directory, several episodes each, and report
//! success rate (SR) per task and per suite, PSCR (plan-stage completion rate, computed by
//! the episode runner from each primitive's terminal condition) and mean episode length.
//!
//! - Tasks: every `.bddl` file under the directory (sorted by path); the suite is the
//!   file's parent directory name. Each task's instruction (its `(:language ...)`) is
//!   compiled by the real compiler (`nsvla_compiler::driver`); a task whose instruction does
//!   not compile counts as failed in every episode and says why.
//! - Episodes: episode `j` of task `t` uses the world seed `fnv1a("eval", seed, t, j)`, so
//!   results do not depend on the thread count or scheduling; episodes run on `threads`
//!   worker threads (one candle thread each). Horizons are LIBERO's per-suite limits.

use crate::control::Controller;
use crate::expert::ScriptedExpert;
use crate::policy::controller::NsController;
use crate::policy::features::OpVocab;
use crate::policy::Policy;
use crate::run::episode::{horizon_for_suite, run_episode, NoObserver};
use crate::run::tasks::TaskSpec;
use crate::sim::{SimConfig, World};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::ir::Plan;
use nsvla_compiler::scene::model::Scene;
use nsvla_support::hash::fnv1a;
use serde::Serialize;
use std::path::Path;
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
    fn controller(&self, scene: &Scene) -> Box<dyn Controller> {
        match self {
            Agent::Learned(p) => Box::new(NsController::new(Arc::clone(p))),
            Agent::Expert => Box::new(ScriptedExpert::new(scene)),
        }
    }
}

#[derive(Clone, Debug)]
pub struct EvalConfig {
    pub episodes: usize,
    pub seed: u64,
    pub threads: usize,
    /// Overrides the per-suite horizons (for quick checks).
    pub horizon: Option<u32>,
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
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct SuiteResult {
    pub suite: String,
    pub tasks: usize,
    pub episodes: usize,
    pub success_rate: f64,
    pub pscr: f64,
    pub mean_steps: f64,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct EvalReport {
    pub format: &'static str,
    pub agent: String,
    pub seed: u64,
    pub episodes_per_task: usize,
    pub threads: usize,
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

fn run_one(agent: &Agent, spec: &TaskSpec, plan: &Plan, seed: u64, horizon: u32) -> EpisodeOutcome {
    let mut world = match World::new(&spec.scene, seed, SimConfig::default()) {
        Ok(w) => w,
        Err(d) => {
            return EpisodeOutcome {
                seed,
                success: false,
                steps: 0,
                pscr: 0.0,
                completed: vec![false; plan.steps.len()],
                error: Some(format!("{}: {}", d.code, d.message)),
            }
        }
    };
    let mut ctrl = agent.controller(&spec.scene);
    let r = run_episode(&mut world, plan, ctrl.as_mut(), horizon, &mut NoObserver);
    EpisodeOutcome {
        seed,
        success: r.success,
        steps: r.steps,
        pscr: r.pscr,
        completed: r.primitives.iter().map(|p| p.completed).collect(),
        error: r.error.map(|d| format!("{}: {}", d.code, d.message)),
    }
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
    }
}

/// Evaluates `agent` on `tasks`.
pub fn evaluate(agent: &Agent, tasks: &[TaskSpec], cfg: &EvalConfig, progress: bool) -> EvalReport {
    let started = std::time::Instant::now();
    let jobs: Vec<(usize, usize)> = (0..tasks.len())
        .flat_map(|t| (0..cfg.episodes).map(move |j| (t, j)))
        .collect();
    let bar = if progress {
        indicatif::ProgressBar::new(jobs.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} eval [{bar:30}] {pos}/{len} episodes {elapsed_precise} eta {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let successes = AtomicUsize::new(0);
    let outcomes = nsvla_support::par::map(cfg.threads, &jobs, |&(t, j)| {
        let spec = &tasks[t];
        let seed = episode_seed(cfg.seed, &format!("{}/{}", spec.suite, spec.task), j);
        let out = match &spec.plan {
            Ok(plan) => run_one(
                agent,
                spec,
                plan,
                seed,
                cfg.horizon
                    .unwrap_or_else(|| horizon_for_suite(&spec.suite)),
            ),
            Err(e) => EpisodeOutcome {
                seed,
                success: false,
                steps: 0,
                pscr: 0.0,
                completed: vec![],
                error: Some(format!("the instruction does not compile: {e}")),
            },
        };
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
    let mut results = outcomes.into_iter();
    let mut task_results = Vec::new();
    for spec in tasks {
        let episodes: Vec<EpisodeOutcome> = (0..cfg.episodes)
            .map(|_| results.next().expect("one outcome per job"))
            .collect();
        let n = episodes.len().max(1) as f64;
        task_results.push(TaskResult {
            suite: spec.suite.clone(),
            task: spec.task.clone(),
            instruction: spec.instruction.clone(),
            plan: spec
                .plan
                .as_ref()
                .map(|p| {
                    p.steps
                        .iter()
                        .map(|s| {
                            format!(
                                "{}({})",
                                s.op,
                                s.args
                                    .values()
                                    .filter_map(|v| v.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            )
                        })
                        .collect()
                })
                .unwrap_or_default(),
            compile_error: spec.plan.as_ref().err().cloned(),
            success_rate: episodes.iter().filter(|e| e.success).count() as f64 / n,
            pscr: episodes.iter().map(|e| e.pscr).sum::<f64>() / n,
            mean_steps: episodes.iter().map(|e| e.steps as f64).sum::<f64>() / n,
            episodes,
        });
    }
    let mut suite_names: Vec<String> = task_results.iter().map(|t| t.suite.clone()).collect();
    suite_names.dedup();
    suite_names.sort();
    suite_names.dedup();
    let suites = suite_names
        .iter()
        .map(|s| {
            summarise(
                s,
                &task_results
                    .iter()
                    .filter(|t| &t.suite == s)
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let overall = summarise("all", &task_results.iter().collect::<Vec<_>>());
    let unseen_primitives = match agent {
        Agent::Learned(p) => unseen_ops(&p.config.vocab, tasks),
        Agent::Expert => Vec::new(),
    };
    EvalReport {
        format: "nsvla.eval/1",
        agent: agent.name(),
        seed: cfg.seed,
        episodes_per_task: cfg.episodes,
        threads: cfg.threads,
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

/// The report as a text table.
pub fn table(r: &EvalReport) -> String {
    let mut s = format!(
        "agent {}  episodes/task {}  seed {}  wall {:.1}s\n\n",
        r.agent, r.episodes_per_task, r.seed, r.wall_s
    );
    s.push_str(&format!(
        "{:<14} {:<72} {:>6} {:>6} {:>7}\n",
        "suite", "task", "SR%", "PSCR%", "steps"
    ));
    for t in &r.tasks {
        let name: String = t.task.chars().take(72).collect();
        s.push_str(&format!(
            "{:<14} {:<72} {:>6.1} {:>6.1} {:>7.1}{}\n",
            t.suite,
            name,
            100.0 * t.success_rate,
            100.0 * t.pscr,
            t.mean_steps,
            t.compile_error
                .as_ref()
                .map(|_| "  (does not compile)")
                .unwrap_or("")
        ));
    }
    s.push('\n');
    s.push_str(&format!(
        "{:<14} {:>6} {:>9} {:>6} {:>6} {:>7}\n",
        "suite", "tasks", "episodes", "SR%", "PSCR%", "steps"
    ));
    for x in r.suites.iter().chain(std::iter::once(&r.overall)) {
        s.push_str(&format!(
            "{:<14} {:>6} {:>9} {:>6.1} {:>6.1} {:>7.1}\n",
            x.suite,
            x.tasks,
            x.episodes,
            100.0 * x.success_rate,
            100.0 * x.pscr,
            x.mean_steps
        ));
    }
    if !r.unseen_primitives.is_empty() {
        s.push_str(&format!(
            "\nwarning[W0957]: primitives never seen in training: {}\n",
            r.unseen_primitives.join(", ")
        ));
    }
    s
}

/// A PNG with SR and PSCR per suite (left) and SR per task (right).
pub fn plot(r: &EvalReport, path: &Path) -> Result<(), Diagnostic> {
    use plotters::prelude::*;
    let err = |e: String| {
        Diagnostic::new(
            Code::IoWrite,
            format!("cannot draw the plot `{}`: {e}", path.display()),
        )
    };
    let root = BitMapBackend::new(path, (1400, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (left, right) = root.split_horizontally(520);
    let suites: Vec<&SuiteResult> = r.suites.iter().chain(std::iter::once(&r.overall)).collect();
    let n = suites.len();
    let mut chart = ChartBuilder::on(&left)
        .caption(
            format!("{}: SR and PSCR per suite", r.agent),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(60)
        .y_label_area_size(44)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..100f64)
        .map_err(|e| err(e.to_string()))?;
    let labels: Vec<String> = suites
        .iter()
        .map(|s| s.suite.replace("libero_", ""))
        .collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            if x.fract().abs() < 1e-6 && *x >= 0.0 {
                labels.get(x.round() as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("%")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let sr_color = RGBColor(52, 101, 164);
    let pscr_color = RGBColor(237, 142, 45);
    chart
        .draw_series(suites.iter().enumerate().map(|(i, s)| {
            Rectangle::new(
                [(i as f64 - 0.38, 0.0), (i as f64, 100.0 * s.success_rate)],
                sr_color.filled(),
            )
        }))
        .map_err(|e| err(e.to_string()))?
        .label("SR")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], sr_color.filled()));
    chart
        .draw_series(suites.iter().enumerate().map(|(i, s)| {
            Rectangle::new(
                [(i as f64, 0.0), (i as f64 + 0.38, 100.0 * s.pscr)],
                pscr_color.filled(),
            )
        }))
        .map_err(|e| err(e.to_string()))?
        .label("PSCR")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], pscr_color.filled()));
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| err(e.to_string()))?;

    let m = r.tasks.len().max(1);
    let mut tchart = ChartBuilder::on(&right)
        .caption(
            format!("SR per task ({} episodes each)", r.episodes_per_task),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(44)
        .build_cartesian_2d(0f64..m as f64, 0f64..100f64)
        .map_err(|e| err(e.to_string()))?;
    tchart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("task (sorted by suite, then name)")
        .y_desc("%")
        .x_labels(0)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let palette = [
        RGBColor(52, 101, 164),
        RGBColor(78, 154, 6),
        RGBColor(204, 0, 0),
        RGBColor(117, 80, 123),
        RGBColor(193, 125, 17),
    ];
    let suite_index = |s: &str| r.suites.iter().position(|x| x.suite == s).unwrap_or(0);
    tchart
        .draw_series(r.tasks.iter().enumerate().map(|(i, t)| {
            let c = palette[suite_index(&t.suite) % palette.len()];
            Rectangle::new(
                [
                    (i as f64 + 0.1, 0.0),
                    (i as f64 + 0.9, (100.0 * t.success_rate).max(0.6)),
                ],
                c.filled(),
            )
        }))
        .map_err(|e| err(e.to_string()))?;
    for (k, s) in r.suites.iter().enumerate() {
        let c = palette[k % palette.len()];
        tchart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(|e| err(e.to_string()))?
            .label(s.suite.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
    }
    tchart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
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
}
