//! `nsvlac demos`: record demonstrations of the scripted expert on every task file of a
//! directory; only successful episodes are kept (format: `nsvla_runtime::learn::demo`), with a
//! report `index.json`. The directory is one set of files written as a unit
//! (`nsvla_runtime::files::begin_set`): an interrupted run leaves the previous set (or
//! nothing), never a part of the new one; an existing set is replaced only with `--force`.

use super::output::{Body, Document};
use super::{eprint_diagnostics, fail, Exit, Format};
use nsvla_compiler::diag::render::{to_json_diagnostics, JsonDiagnostic};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_runtime::learn::demo;
use nsvla_runtime::learn::record::record_episode;
use nsvla_runtime::run::tasks;
use nsvla_runtime::sim::SimConfig;
use nsvla_support::unit::Mode;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Directory of .bddl task files (searched recursively)
    #[arg(long)]
    pub scenes: PathBuf,
    /// Successful episodes to keep per task
    #[arg(long, default_value_t = 10)]
    pub per_task: usize,
    /// First seed; seeds seed, seed+1, ... are tried
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory
    #[arg(long)]
    pub out: PathBuf,
    /// Standard deviation of the Gaussian noise added to executed motion actions (DART)
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Give up on a task after this many episodes per kept one
    #[arg(long, default_value_t = 3)]
    pub tries_per_demo: usize,
    /// Worker threads (episodes are independent and deterministic per seed; default: the
    /// available cores)
    #[arg(long, alias = "threads", default_value_t = nsvla_support::par::default_jobs())]
    pub jobs: usize,
    /// Only task files whose path contains this text
    #[arg(long)]
    pub filter: Option<String>,
    /// Replace a demonstration set already in --out
    #[arg(long)]
    pub force: bool,
    /// Output format: text, or one `nsvlac.demos/1` JSON document
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// `nsvlac.demos/1`: the demonstrations recorded (what `index.json` in `--out` lists).
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Recorded {
    /// The output directory.
    pub out: Option<String>,
    pub seed: Option<u64>,
    pub noise: Option<f64>,
    pub per_task: Option<usize>,
    /// Successful episodes kept, of `tried`.
    pub kept: Option<usize>,
    pub tried: Option<usize>,
    /// Task files that did not compile (their errors are in `diagnostics`).
    pub did_not_compile: Option<usize>,
    pub tasks: Option<Vec<TaskReport>>,
}

impl Body for Recorded {
    const KIND: &'static str = "demos";
    const ABOUT: &'static str =
        "`nsvlac demos`: per task the successful episodes kept and the seeds that failed.";
}

#[derive(serde::Serialize, schemars::JsonSchema, Clone)]
pub struct TaskReport {
    pub suite: String,
    pub task: String,
    pub kept: usize,
    pub tried: usize,
    /// The `.nsvdemo` files written.
    pub files: Vec<String>,
    /// Seeds whose episode failed.
    pub failures: Vec<u64>,
}

pub fn run(args: Args) -> Exit {
    if !(args.noise >= 0.0 && args.noise.is_finite()) || args.per_task == 0 {
        let d = Diagnostic::new(
            Code::Usage,
            "--noise must be a finite number >= 0 and --per-task at least 1",
        );
        return fail::<Recorded>(d, args.format);
    }
    let files = match tasks::list(&args.scenes) {
        Ok(f) => f,
        Err(e) => {
            let d = Diagnostic::new(
                Code::IoRead,
                format!("cannot read `{}`: {e}", args.scenes.display()),
            );
            return fail::<Recorded>(d, args.format);
        }
    };
    let files: Vec<PathBuf> = files
        .into_iter()
        .filter(|f| {
            args.filter
                .as_deref()
                .is_none_or(|t| f.display().to_string().contains(t))
        })
        .collect();
    if files.is_empty() {
        let d = Diagnostic::new(
            Code::IoRead,
            format!("no .bddl task files under `{}`", args.scenes.display()),
        );
        return fail::<Recorded>(d, args.format);
    }
    let set = nsvla_runtime::files::recover_set(&args.out)
        .and_then(|()| {
            nsvla_runtime::files::refuse_overwrite(
                &args.out,
                &["index.json"],
                args.force,
                "demonstration set",
                "pass --force to replace it, or choose another --out",
            )
        })
        .and_then(|()| nsvla_runtime::files::begin_set(&args.out, Mode::Replace));
    let set = match set {
        Ok(w) => w,
        Err(d) => return fail::<Recorded>(d, args.format),
    };
    // Compile every task first (errors are reported, those tasks skipped).
    let mut compiled = Vec::new();
    let mut failed = 0;
    let mut json: Vec<JsonDiagnostic> = Vec::new();
    for f in &files {
        match tasks::load(f, None) {
            Ok(t) => compiled.push(t),
            Err((d, sources)) => {
                failed += 1;
                match args.format {
                    Format::Text => eprint_diagnostics(&d, &sources),
                    Format::Json => json.extend(to_json_diagnostics(&d, &sources)),
                }
            }
        }
    }
    let bar = indicatif::ProgressBar::new((compiled.len() * args.per_task) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} kept {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let cfg = SimConfig::default();
    let per_task = nsvla_support::par::map(args.jobs, &compiled, |task| {
        let mut rep = TaskReport {
            suite: task.suite.clone(),
            task: task.scene.id.clone(),
            kept: 0,
            tried: 0,
            files: vec![],
            failures: vec![],
        };
        let mut errors = Vec::new();
        let mut seed = args.seed;
        while rep.kept < args.per_task && rep.tried < args.per_task * args.tries_per_demo.max(1) {
            rep.tried += 1;
            match record_episode(task, seed, args.noise, cfg) {
                Ok((ep, _)) if ep.success => match demo::stage(&set, &ep) {
                    Ok(name) => {
                        rep.kept += 1;
                        rep.files.push(name);
                        bar.inc(1);
                    }
                    Err(d) => errors.push(d),
                },
                Ok(_) => rep.failures.push(seed),
                Err(d) => {
                    rep.failures.push(seed);
                    errors.push(d.with_note(format!("task {} seed {seed}", task.scene.id)));
                }
            }
            seed += 1;
        }
        bar.set_message(task.scene.id.chars().take(40).collect::<String>());
        (rep, errors)
    });
    bar.finish_and_clear();
    let (reports, errs): (Vec<TaskReport>, Vec<Vec<Diagnostic>>) = per_task.into_iter().unzip();
    let errs: Vec<Diagnostic> = errs.into_iter().flatten().collect();
    let kept: usize = reports.iter().map(|r| r.kept).sum();
    let tried: usize = reports.iter().map(|r| r.tried).sum();
    let manifest = serde_json::json!({
        "format": "nsvla.demo/1",
        "seed": args.seed,
        "noise": args.noise,
        "per_task": args.per_task,
        "kept": kept,
        "tried": tried,
        "tasks": reports,
    });
    let index = serde_json::to_string_pretty(&manifest).unwrap_or_default();
    let written = nsvla_runtime::files::stage(&set, "index.json", index.as_bytes())
        .and_then(|_| nsvla_runtime::files::commit(set));
    if let Err(d) = written {
        return fail::<Recorded>(d, args.format);
    }
    let exit = if failed > 0 || reports.iter().any(|r| r.kept < args.per_task) {
        Exit::InputErrors
    } else {
        Exit::Ok
    };
    match args.format {
        Format::Json => {
            json.extend(to_json_diagnostics(&errs, &Sources::new()));
            let body = Recorded {
                out: Some(args.out.display().to_string()),
                seed: Some(args.seed),
                noise: Some(args.noise),
                per_task: Some(args.per_task),
                kept: Some(kept),
                tried: Some(tried),
                did_not_compile: Some(failed),
                tasks: Some(reports),
            };
            Document::from_json(exit == Exit::Ok, json, body).print();
            return exit;
        }
        Format::Text => {
            for r in &reports {
                println!("{:3}/{:<3} {}/{}", r.kept, r.tried, r.suite, r.task);
            }
            println!("kept {kept} successful episodes of {tried} tried ({} tasks, {failed} did not compile) in {}", reports.len(), args.out.display());
        }
    }
    eprint_diagnostics(&errs, &Sources::new());
    exit
}
