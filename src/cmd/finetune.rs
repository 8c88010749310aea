//! `nsvlac finetune`: the hierarchical RL stage (`nsvla_runtime::learn::finetune`) from a
//! behaviour-cloned checkpoint: rollouts on a suite, H-GRPO on the pointer, AWR on the
//! solver, KL-anchored to the BC policy; a checkpoint and a log line every iteration.

use super::{eprint_diagnostics, fail, print_json, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_runtime::learn::finetune::{self, plot, FinetuneConfig, FinetuneOptions};
use nsvla_runtime::learn::train;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The behaviour-cloned checkpoint to start from (written by `nsvlac train`)
    #[arg(long, required_unless_present = "resume")]
    pub policy: Option<PathBuf>,
    /// Directory of .bddl task files (or one file) to roll out on
    #[arg(long)]
    pub suite: PathBuf,
    /// Only the tasks whose `suite/task` name contains one of these (repeatable)
    #[arg(long)]
    pub only: Vec<String>,
    /// Iterations (default: the config's, 30)
    #[arg(long)]
    pub iters: Option<usize>,
    /// Rollouts per task and iteration, G (default 8)
    #[arg(long)]
    pub group: Option<usize>,
    /// Tasks per iteration, drawn with weight on 0 < SR < 1 (default 16)
    #[arg(long)]
    pub tasks_per_iter: Option<usize>,
    /// Random seed (task draws, rollout worlds, sampling noise)
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory: checkpoint, RL state, log
    #[arg(long)]
    pub out: PathBuf,
    /// Demonstrations that seed the progress prototypes (written by `nsvlac demos`)
    #[arg(long)]
    pub demos: Option<PathBuf>,
    /// The flat baseline: one trajectory-level advantage for both factors
    #[arg(long)]
    pub flat: bool,
    /// Continue the run in --out from its last iteration
    #[arg(long)]
    pub resume: bool,
    /// Configuration as JSON (fields of `FinetuneConfig`; absent fields default)
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the per-suite episode horizons (control steps)
    #[arg(long)]
    pub horizon: Option<u32>,
    /// Parallel rollouts (results do not depend on it)
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Write a PNG of SR and KL per iteration here
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Other run directories drawn beside this one in --plot (e.g. the flat baseline)
    #[arg(long)]
    pub compare: Vec<PathBuf>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

fn read_config(path: &PathBuf) -> Result<FinetuneConfig, Diagnostic> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Diagnostic::new(
            Code::IoRead,
            format!("cannot read `{}`: {e}", path.display()),
        )
    })?;
    serde_json::from_str(&text).map_err(|e| {
        Diagnostic::new(
            Code::TrainConfig,
            format!(
                "`{}` is not a valid fine-tuning configuration",
                path.display()
            ),
        )
        .with_note(e.to_string())
    })
}

pub fn run(args: Args) -> Exit {
    let mut cfg = match &args.config {
        Some(p) => match read_config(p) {
            Ok(c) => c,
            Err(d) => return fail(d),
        },
        None => FinetuneConfig::default(),
    };
    if let Some(v) = args.iters {
        cfg.iters = v;
    }
    if let Some(v) = args.group {
        cfg.group = v;
    }
    if let Some(v) = args.tasks_per_iter {
        cfg.tasks_per_iter = v;
    }
    if let Some(v) = args.seed {
        cfg.seed = v;
    }
    if args.flat {
        cfg.flat = true;
    }
    if args.horizon.is_some() {
        cfg.horizon = args.horizon;
    }
    let mut tasks = match nsvla_runtime::run::tasks::load_suite(&args.suite) {
        Ok(t) => t,
        Err(d) => return fail(d),
    };
    if !args.only.is_empty() {
        tasks.retain(|t| {
            let key = format!("{}/{}", t.suite, t.task);
            args.only.iter().any(|o| key.contains(o.as_str()))
        });
        if tasks.is_empty() {
            return fail(Diagnostic::new(
                Code::EvalSuite,
                "no task of the suite matches --only",
            ));
        }
    }
    let demos = match &args.demos {
        Some(dir) => match train::load_demos(dir) {
            Ok((eps, warnings)) => {
                eprint_diagnostics(&warnings, &Sources::new());
                eps
            }
            Err(d) => return fail(d),
        },
        None => Vec::new(),
    };
    let opts = FinetuneOptions {
        policy: args.policy.clone().unwrap_or_default(),
        out: args.out.clone(),
        resume: args.resume,
        threads: args.threads.max(1),
        progress: std::io::stderr().is_terminal() && args.format == Format::Text,
        stop_after: None,
    };
    let report = match finetune::finetune(&tasks, &demos, &cfg, &opts) {
        Ok(r) => r,
        Err(d) => return fail(d),
    };
    if let Some(png) = &args.plot {
        let mut runs = vec![(
            if report.flat { "flat" } else { "hierarchical" }.to_string(),
            report.log.clone(),
        )];
        for dir in &args.compare {
            match finetune::read_log(dir) {
                Ok(l) => runs.push((dir.display().to_string(), l)),
                Err(d) => return fail(d),
            }
        }
        if let Err(d) = plot::plot(&runs, png) {
            return fail(d);
        }
    }
    match args.format {
        Format::Json => print_json(&report),
        Format::Text => {
            for l in &report.log {
                println!(
                    "iter {:>3}  SR {:>5.1}%  R^h {:.3}  KL ptr {:.2e}  KL sol {:.2e}  zero-signal {:.0}%  stopped {:.0}%  {:.1}s ({:.1}s/rollout)",
                    l.iteration,
                    100.0 * l.sr,
                    l.mean_r_high,
                    l.kl_pointer,
                    l.kl_solver,
                    100.0 * l.zero_signal_groups,
                    100.0 * l.stopped_early,
                    l.wall_s,
                    l.rollout_s
                );
            }
            println!(
                "{} iteration(s) on {} task(s) -> {} ({:.1}s)",
                report.iterations,
                report.tasks,
                report.out.display(),
                report.wall_s
            );
        }
    }
    Exit::Ok
}
