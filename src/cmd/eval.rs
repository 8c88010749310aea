//! `nsvlac eval`: success rate, PSCR and episode length of a learned policy (or of the
//! scripted expert, for reference) on a suite of LIBERO task files; with `--perturb`, the
//! robustness report (the clean suite and each perturbation on the same episode seeds).

use super::output::{Body, Document};
use super::{fail, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_runtime::learn::eval::robust::RobustnessReport;
use nsvla_runtime::learn::eval::{self, perturb, Agent, EvalConfig, EvalReport};
use nsvla_runtime::policy::checkpoint;
use nsvla_runtime::policy::controller::Execution;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(clap::Args)]
pub struct Args {
    /// Directory of .bddl task files (searched recursively; the parent directory names the suite)
    #[arg(long)]
    pub suite: PathBuf,
    /// Checkpoint directory written by `nsvlac train`
    #[arg(long, required_unless_present = "expert", conflicts_with = "expert")]
    pub policy: Option<PathBuf>,
    /// Evaluate the privileged scripted expert instead (a reference, not a learned result)
    #[arg(long)]
    pub expert: bool,
    /// Episodes per task
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Base seed of the episodes' initial states
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Parallel episodes (results do not depend on it; default: the available cores)
    #[arg(long, alias = "threads", default_value_t = nsvla_support::par::default_jobs())]
    pub jobs: usize,
    /// Override the per-suite episode horizons (control steps)
    #[arg(long)]
    pub horizon: Option<u32>,
    /// Write a PNG plot of SR and PSCR here
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Advance the learned policy's pointer on each step's terminal condition (evaluated in
    /// the simulator) instead of its classifier: splits failures between pointer and solver
    #[arg(long, conflicts_with = "expert")]
    pub oracle_pointer: bool,
    /// Execution of the learned policy: control steps executed per decision (1..=H;
    /// default: the checkpoint's `execution` in its config.json, else H, the paper's
    /// open-loop chunks)
    #[arg(long, conflicts_with = "expert")]
    pub replan: Option<usize>,
    /// Execution of the learned policy: temporal ensembling of the overlapping chunks
    /// (ACT), the i-th oldest weighted exp(-M·i); `off` executes the newest (default: the
    /// checkpoint's `execution`, else off)
    #[arg(long, conflicts_with = "expert", value_name = "M")]
    pub ensemble: Option<String>,
    /// Execution of the learned policy: control steps between pointer updates (0, the
    /// default: at every decision)
    #[arg(long, conflicts_with = "expert")]
    pub pointer_every: Option<usize>,
    /// Execution of the learned policy: a gripper command above this value is executed as
    /// fully closed (+1) instead of a partial finger target (default: as regressed)
    #[arg(long, conflicts_with = "expert", value_name = "G")]
    pub grip_close_above: Option<f32>,
    /// Robustness suite: also evaluate under KIND[=LEVEL] (robot, layout, distractors,
    /// noise, language; LEVEL 1-3, without one all three; `all`: every kind and level) on
    /// the same episode seeds, and report SR per kind and level and the robustness ratio
    /// (perturbed SR / clean SR). Repeatable
    #[arg(long, value_name = "KIND[=LEVEL]")]
    pub perturb: Vec<String>,
    /// Instruction rewrites for `--perturb language` (JSON lines with scene, level 1-5,
    /// instruction)
    #[arg(long, default_value = "tests/language/libero_paraphrase.jsonl")]
    pub paraphrases: PathBuf,
    /// Output format: the table, or one `nsvlac.eval/1` JSON document
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// `nsvlac.eval/1`: an evaluation (the runtime's `EvalReport`).
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Evaluated {
    /// The evaluation (with `--perturb`: the clean one).
    pub report: Option<EvalReport>,
    /// With `--perturb`: every cell's SR, the ratios to the clean SR, per kind.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robustness: Option<RobustnessReport>,
}

impl Body for Evaluated {
    const KIND: &'static str = "eval";
    const ABOUT: &'static str =
        "`nsvlac eval`: success rate, PSCR and episode length per task, per suite and overall.";
}

/// The execution the flags ask for, from the checkpoint's default (`default`, whose
/// chunks have `h` steps).
fn execution(args: &Args, default: Execution, h: usize) -> Result<Execution, Diagnostic> {
    let mut e = default;
    if let Some(r) = args.replan {
        e.replan_every = r.clamp(1, h.max(1));
    }
    if let Some(p) = args.pointer_every {
        e.pointer_every = p;
    }
    if let Some(g) = args.grip_close_above {
        if !(-1.0..=1.0).contains(&g) {
            return Err(Diagnostic::new(
                Code::Usage,
                format!("`--grip-close-above {g}` is not in [-1, 1]"),
            ));
        }
        e.grip_close_above = Some(g);
    }
    match args.ensemble.as_deref() {
        None => {}
        Some("off") => e.ensemble = None,
        Some(v) => match v.parse::<f32>() {
            Ok(k) if k >= 0.0 && k.is_finite() => e.ensemble = Some(k),
            _ => {
                return Err(Diagnostic::new(
                    Code::Usage,
                    format!("`--ensemble {v}` is not a non-negative number or `off`"),
                ))
            }
        },
    }
    Ok(e)
}

pub fn run(args: Args) -> Exit {
    let perts = match perturb::parse_specs(&args.perturb) {
        Ok(p) => p,
        Err(d) => return fail::<Evaluated>(d, args.format),
    };
    let agent = match &args.policy {
        Some(dir) => match checkpoint::load(dir) {
            Ok(p) => Agent::Learned(Arc::new(p)),
            Err(d) => return fail::<Evaluated>(d, args.format),
        },
        None => Agent::Expert,
    };
    let tasks = match nsvla_runtime::run::tasks::load_suite(&args.suite) {
        Ok(t) => t,
        Err(d) => return fail::<Evaluated>(d, args.format),
    };
    // The report carries each task's compile error too (`compile_error`).
    if args.format == Format::Text {
        for t in tasks.iter().filter(|t| t.plan.is_err()) {
            eprintln!(
                "warning: `{}` does not compile; its episodes count as failures: {}",
                t.path.display(),
                t.plan.as_ref().err().cloned().unwrap_or_default()
            );
        }
    }
    let execution = match &agent {
        Agent::Learned(p) => match execution(&args, p.execution(), p.config.arch.horizon) {
            Ok(e) => Some(e),
            Err(d) => return fail::<Evaluated>(d, args.format),
        },
        Agent::Expert => None,
    };
    let mut warnings: Vec<Diagnostic> = Vec::new();
    let cfg = EvalConfig {
        episodes: args.episodes.max(1),
        seed: args.seed,
        threads: args.jobs.max(1),
        horizon: args.horizon,
        oracle_pointer: args.oracle_pointer,
        execution,
        ..Default::default()
    };
    let progress = std::io::stderr().is_terminal();
    let (report, robustness) = if perts.is_empty() {
        (eval::evaluate(&agent, &tasks, &cfg, progress), None)
    } else {
        match eval::robust::robustness(&agent, &tasks, &cfg, &perts, &args.paraphrases, progress) {
            Ok((r, rb)) => (r, Some(rb)),
            Err(d) => return fail::<Evaluated>(d, args.format),
        }
    };
    let mut exit = Exit::Ok;
    if let Some(p) = &args.plot {
        if let Err(d) = eval::plot(&report, p) {
            exit = super::exit_for(std::slice::from_ref(&d)).max_severity();
            warnings.push(d);
        }
    }
    match args.format {
        Format::Json => {
            let body = Evaluated {
                report: Some(report),
                robustness,
            };
            Document::new(exit == Exit::Ok, &warnings, &Sources::new(), body).print();
        }
        Format::Text => {
            let mut text = eval::table(&report);
            if let Some(rb) = &robustness {
                text.push('\n');
                text.push_str(&eval::robust_table(rb));
            }
            super::write_stdout(text.as_bytes());
            if exit != Exit::Ok {
                super::eprint_diagnostics(&warnings[warnings.len() - 1..], &Sources::new());
            }
        }
    }
    exit
}
