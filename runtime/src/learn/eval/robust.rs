//! The robustness report (`nsvlac eval --perturb ...`): the clean suite and every requested
//! perturbation ([`super::perturb`]), each a full evaluation on the same episode seeds, and
//! per cell SR, PSCR, the robustness ratio (perturbed SR / clean SR) and the paired count
//! of episodes won and lost against the clean run; per kind the mean over its levels; and
//! overall the mean perturbed SR over every cell, divided by the clean SR (the paper's
//! LIBERO-Plus figure is 72 %).
//!
//! A cell's `refused` counts episodes whose rewrite the compiler refused (language: a
//! failure, reported as such), `sim_errors` episodes the simulator could not build or run.
//! Ratios are `None` where the clean SR is 0.

use super::perturb::{Kind, Perturbation, KINDS};
use super::rewrite::{self, Rewrites};
use super::{evaluate, Agent, EvalConfig, EvalReport, SuiteResult};
use nsvla_compiler::diag::Diagnostic;
use serde::Serialize;
use std::path::Path;
use std::sync::Arc;

/// One task of one cell: its SR and each episode's success, in episode order.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct TaskCell {
    pub suite: String,
    pub task: String,
    pub success_rate: f64,
    pub pscr: f64,
    pub successes: Vec<bool>,
    /// Per episode, what the perturbation did (empty for the clean cell).
    pub perturbations: Vec<String>,
}

/// One evaluation of the suite: clean, or under one perturbation.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Cell {
    /// `clean`, or the perturbation (`robot=2`).
    pub spec: String,
    pub kind: String,
    /// 0 for the clean cell.
    pub level: u8,
    /// What the level means, concretely.
    pub meaning: String,
    pub overall: SuiteResult,
    pub suites: Vec<SuiteResult>,
    /// Perturbed SR / clean SR.
    pub ratio: Option<f64>,
    /// Episodes that succeed here and fail clean, and the reverse (same episode seeds).
    pub won: usize,
    pub lost: usize,
    /// Episodes whose instruction rewrite the compiler refused.
    pub refused: usize,
    pub sim_errors: usize,
    pub tasks: Vec<TaskCell>,
    pub wall_s: f64,
}

/// Per kind: the mean SR over its levels and its ratio to the clean SR.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct KindSummary {
    pub kind: String,
    pub levels: Vec<u8>,
    pub success_rate: f64,
    pub ratio: Option<f64>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct RobustnessReport {
    pub format: &'static str,
    pub agent: String,
    pub seed: u64,
    pub episodes_per_task: usize,
    pub clean: Cell,
    pub cells: Vec<Cell>,
    pub kinds: Vec<KindSummary>,
    /// Mean SR over every perturbed cell.
    pub perturbed_success_rate: f64,
    /// `perturbed_success_rate` / clean SR.
    pub robustness_ratio: Option<f64>,
    pub wall_s: f64,
}

fn ratio(sr: f64, clean: f64) -> Option<f64> {
    (clean > 0.0).then(|| sr / clean)
}

fn cell(spec: String, kind: &str, level: u8, meaning: String, r: &EvalReport) -> Cell {
    let count = |cause: &str| {
        r.tasks
            .iter()
            .flat_map(|t| t.episodes.iter())
            .filter(|e| !e.success && e.diagnosis.cause == cause)
            .count()
    };
    Cell {
        spec,
        kind: kind.to_string(),
        level,
        meaning,
        overall: r.overall.clone(),
        suites: r.suites.clone(),
        ratio: None,
        won: 0,
        lost: 0,
        refused: count("compile_error"),
        sim_errors: count("sim_error"),
        tasks: r
            .tasks
            .iter()
            .map(|t| TaskCell {
                suite: t.suite.clone(),
                task: t.task.clone(),
                success_rate: t.success_rate,
                pscr: t.pscr,
                successes: t.episodes.iter().map(|e| e.success).collect(),
                perturbations: t
                    .episodes
                    .iter()
                    .map(|e| e.perturbation.clone().unwrap_or_default())
                    .collect(),
            })
            .collect(),
        wall_s: r.wall_s,
    }
}

/// Paired counts of `c` against `clean`: (won, lost).
fn paired(c: &Cell, clean: &Cell) -> (usize, usize) {
    let mut won = 0;
    let mut lost = 0;
    for (a, b) in c.tasks.iter().zip(&clean.tasks) {
        for (x, y) in a.successes.iter().zip(&b.successes) {
            won += (*x && !*y) as usize;
            lost += (!*x && *y) as usize;
        }
    }
    (won, lost)
}

/// Compiles the rewrites every `language` perturbation of `perts` needs (before anything
/// runs, so that a suite the file does not cover fails at once).
fn rewrites_for(
    perts: &[Perturbation],
    tasks: &[crate::run::tasks::TaskSpec],
    file: &Path,
) -> Result<Vec<Option<Arc<Rewrites>>>, Diagnostic> {
    perts
        .iter()
        .map(|p| match p.kind {
            Kind::Language => {
                rewrite::load(file, tasks, p.paraphrase_level()).map(|r| Some(Arc::new(r)))
            }
            _ => Ok(None),
        })
        .collect()
}

/// Runs the clean suite and every perturbation of `perts`; the clean evaluation's full
/// report and the robustness report.
pub fn robustness(
    agent: &Agent,
    tasks: &[crate::run::tasks::TaskSpec],
    cfg: &EvalConfig,
    perts: &[Perturbation],
    paraphrases: &Path,
    progress: bool,
) -> Result<(EvalReport, RobustnessReport), Diagnostic> {
    let started = std::time::Instant::now();
    let rewrites = rewrites_for(perts, tasks, paraphrases)?;
    let clean_cfg = EvalConfig {
        perturb: None,
        rewrites: None,
        ..cfg.clone()
    };
    let clean_report = evaluate(agent, tasks, &clean_cfg, progress);
    let mut clean = cell(
        "clean".into(),
        "clean",
        0,
        "no perturbation".into(),
        &clean_report,
    );
    clean.ratio = Some(1.0);
    let clean_sr = clean.overall.success_rate;
    let mut cells = Vec::new();
    for (p, rw) in perts.iter().zip(rewrites) {
        let pcfg = EvalConfig {
            perturb: Some(*p),
            rewrites: rw,
            ..cfg.clone()
        };
        let r = evaluate(agent, tasks, &pcfg, progress);
        let mut c = cell(p.spec(), p.kind.as_str(), p.level, p.meaning(), &r);
        c.ratio = ratio(c.overall.success_rate, clean_sr);
        (c.won, c.lost) = paired(&c, &clean);
        cells.push(c);
    }
    let kinds: Vec<KindSummary> = KINDS
        .iter()
        .filter_map(|k| {
            let of: Vec<&Cell> = cells.iter().filter(|c| c.kind == k.as_str()).collect();
            if of.is_empty() {
                return None;
            }
            let sr = of.iter().map(|c| c.overall.success_rate).sum::<f64>() / of.len() as f64;
            Some(KindSummary {
                kind: k.as_str().to_string(),
                levels: of.iter().map(|c| c.level).collect(),
                success_rate: sr,
                ratio: ratio(sr, clean_sr),
            })
        })
        .collect();
    let perturbed = if cells.is_empty() {
        clean_sr
    } else {
        cells.iter().map(|c| c.overall.success_rate).sum::<f64>() / cells.len() as f64
    };
    let report = RobustnessReport {
        format: "nsvla.robustness/1",
        agent: clean_report.agent.clone(),
        seed: cfg.seed,
        episodes_per_task: cfg.episodes,
        clean,
        cells,
        kinds,
        perturbed_success_rate: perturbed,
        robustness_ratio: ratio(perturbed, clean_sr),
        wall_s: started.elapsed().as_secs_f64(),
    };
    Ok((clean_report, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_expert_report_has_a_cell_per_perturbation_and_the_same_seed_gives_the_same_numbers() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(
            "../tests/libero/libero_spatial/pick_up_the_black_bowl_from_table_center_and_place_it_on_the_plate.bddl",
        );
        let tasks = crate::run::tasks::load_suite(&path).unwrap();
        let cfg = EvalConfig {
            episodes: 1,
            seed: 7,
            threads: 2,
            horizon: Some(30),
            ..Default::default()
        };
        let perts =
            super::super::perturb::parse_specs(&["noise=3".into(), "layout=1".into()]).unwrap();
        let file =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/language/libero_paraphrase.jsonl");
        let run = || {
            robustness(&Agent::Expert, &tasks, &cfg, &perts, &file, false)
                .unwrap()
                .1
        };
        let a = run();
        assert_eq!(a.cells.len(), 2);
        assert_eq!(a.cells[0].spec, "layout=1");
        assert_eq!(a.clean.overall.episodes, 1);
        let b = run();
        for (x, y) in a.cells.iter().zip(&b.cells) {
            assert_eq!(x.tasks[0].successes, y.tasks[0].successes);
            assert_eq!(x.overall.pscr, y.overall.pscr);
        }
        assert_eq!(a.kinds.len(), 2);
    }
}
