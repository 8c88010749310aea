//! `nsvlac train`: behaviour cloning of the solver and supervision of the pointer
//! classifier from recorded demonstrations (`nsvla_runtime::learn::train`).

use super::output::{Body, Document};
use super::{eprint_diagnostics, fail, read_input, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_runtime::learn::train::{self, TrainConfig, TrainOptions, TrainReport};
use nsvla_runtime::policy::features::Variant;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Directory of demonstrations (written by `nsvlac demos`)
    #[arg(long)]
    pub demos: PathBuf,
    /// Output directory of the checkpoint
    #[arg(long)]
    pub out: PathBuf,
    /// Training epochs (default: the config's, 200)
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Random seed (weights, batches)
    #[arg(long)]
    pub seed: Option<u64>,
    /// Demonstrations per task used for training (1 = the paper's 1-shot setting)
    #[arg(long)]
    pub shots: Option<usize>,
    /// Training configuration as JSON (fields of `TrainConfig`; absent fields default);
    /// `-` reads it from standard input
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Policy variant: the full model or one of the ablations
    #[arg(long, value_parser = ["nsvla", "flat", "no_prim_cond"])]
    pub variant: Option<String>,
    /// Standard deviation of Gaussian noise on the standardised network inputs during
    /// training (a regulariser; default: the config's, 0)
    #[arg(long)]
    pub input_noise: Option<f64>,
    /// Continue the run in --out from its last checkpoint
    #[arg(long)]
    pub resume: bool,
    /// Replace a run already in --out (without it, a new run there is refused)
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Worker threads for feature extraction and for training the two networks (at most 2
    /// are used; default: the available cores)
    #[arg(long, alias = "threads", default_value_t = nsvla_support::par::default_jobs())]
    pub jobs: usize,
    /// Output format: text, or one `nsvlac.train/1` JSON document
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// `nsvlac.train/1`: a finished training run.
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Trained {
    pub report: Option<TrainReport>,
}

impl Body for Trained {
    const KIND: &'static str = "train";
    const ABOUT: &'static str = "`nsvlac train`: the run's summary (data, epochs, best epoch, last losses, where the checkpoint is).";
}

pub fn run(args: Args) -> Exit {
    let mut cfg = match &args.config {
        Some(path) => {
            let text = match read_input(path) {
                Ok(t) => t,
                Err(d) => return fail::<Trained>(d, args.format),
            };
            match serde_json::from_str::<TrainConfig>(&text) {
                Ok(c) => c,
                Err(e) => {
                    return fail::<Trained>(
                        Diagnostic::new(
                            Code::TrainConfig,
                            format!("`{}` is not a valid training configuration", path.display()),
                        )
                        .with_note(e.to_string()),
                        args.format,
                    )
                }
            }
        }
        None => TrainConfig::default(),
    };
    if let Some(e) = args.epochs {
        cfg.epochs = e;
    }
    if let Some(s) = args.seed {
        cfg.seed = s;
    }
    if let Some(k) = args.shots {
        cfg.shots = k;
    }
    if let Some(n) = args.input_noise {
        cfg.input_noise = n;
    }
    if let Some(v) = &args.variant {
        cfg.arch.variant = Variant::parse(v).unwrap_or_default();
    }
    let (episodes, warnings) = match train::load_demos(&args.demos) {
        Ok(x) => x,
        Err(d) => return fail::<Trained>(d, args.format),
    };
    if args.format == Format::Text {
        eprint_diagnostics(&warnings, &Sources::new());
    }
    let opts = TrainOptions {
        out: args.out.clone(),
        resume: args.resume,
        progress: std::io::stderr().is_terminal(),
        threads: args.jobs.clamp(1, 2),
        stop_after: None,
        force: args.force,
    };
    match train::train(&episodes, &cfg, &opts) {
        Ok(report) => {
            match args.format {
                Format::Json => Document::new(
                    true,
                    &warnings,
                    &Sources::new(),
                    Trained {
                        report: Some(report),
                    },
                )
                .print(),
                Format::Text => {
                    println!(
                        "trained {} on {} demonstration(s) of {} task(s) ({} held out): {} solver rows, {} classifier rows, {} parameters",
                        report.variant.as_str(),
                        report.train_episodes,
                        report.tasks,
                        report.heldout_episodes,
                        report.solver_rows,
                        report.classifier_rows,
                        report.parameters
                    );
                    if let Some(l) = &report.last {
                        println!(
                            "epoch {}: train L2 {:.4}{}{}{}{}",
                            l.epoch,
                            l.train_solver_l2,
                            l.heldout_solver_l2
                                .map(|v| format!(", held-out L2 {v:.4}"))
                                .unwrap_or_default(),
                            l.train_classifier_ce
                                .map(|v| format!(", classifier CE {v:.4}"))
                                .unwrap_or_default(),
                            l.heldout_classifier_acc
                                .map(|v| format!(
                                    ", held-out classifier accuracy {:.1}%",
                                    100.0 * v
                                ))
                                .unwrap_or_default(),
                            l.heldout_pointer_acc
                                .map(|v| format!(", held-out pointer accuracy {:.1}%", 100.0 * v))
                                .or_else(|| l.train_pointer_acc.map(|v| format!(
                                    ", training-episode pointer accuracy {:.1}%",
                                    100.0 * v
                                )))
                                .unwrap_or_default(),
                        );
                    }
                    println!(
                        "best epoch {} -> {}/model.safetensors; {:.1}s",
                        report.best_epoch,
                        report.out.display(),
                        report.wall_s
                    );
                }
            }
            Exit::Ok
        }
        Err(d) => {
            let mut diags = warnings;
            diags.push(d);
            super::fail_with::<Trained>(&diags, &Sources::new(), args.format)
        }
    }
}
