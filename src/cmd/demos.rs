//! `nsvlac demos`: record demonstrations of the scripted expert on every task file of a
//! directory; only successful episodes are kept (format: `nsvla_runtime::learn::demo`), with a
//! report `index.json`. The directory is one set of files written as a unit
//! (`nsvla_runtime::files::begin_set`): an interrupted run leaves the previous set (or
//! nothing), never a part of the new one; an existing set is replaced only with `--force`.

use super::{eprint_diagnostics, print_json, Exit, Format};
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
    /// Worker threads (episodes are independent and deterministic per seed)
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Only task files whose path contains this text
    #[arg(long)]
    pub filter: Option<String>,
    /// Replace a demonstration set already in --out
    #[arg(long)]
    pub force: bool,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

#[derive(serde::Serialize, Clone)]
struct TaskReport {
    suite: String,
    task: String,
    kept: usize,
    tried: usize,
    files: Vec<String>,
    failures: Vec<u64>,
}

pub fn run(args: Args) -> Exit {
    if !(args.noise >= 0.0 && args.noise.is_finite()) || args.per_task == 0 {
        eprintln!("error[E0003]: --noise must be a finite number >= 0 and --per-task at least 1");
        return Exit::Usage;
    }
    let files = match tasks::list(&args.scenes) {
        Ok(f) => f,
        Err(e) => {
            let d = Diagnostic::new(
                Code::IoRead,
                format!("cannot read `{}`: {e}", args.scenes.display()),
            );
            eprint_diagnostics(std::slice::from_ref(&d), &Sources::new());
            return Exit::Usage;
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
        eprintln!(
            "error[E0001]: no .bddl task files under `{}`",
            args.scenes.display()
        );
        return Exit::Usage;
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
        Err(d) => {
            eprint_diagnostics(std::slice::from_ref(&d), &Sources::new());
            return if d.code == Code::OutputExists {
                Exit::InputErrors
            } else {
                Exit::Usage
            };
        }
    };
    // Compile every task first (errors are reported, those tasks skipped).
    let mut compiled = Vec::new();
    let mut failed = 0;
    for f in &files {
        match tasks::load(f, None) {
            Ok(t) => compiled.push(t),
            Err((d, sources)) => {
                failed += 1;
                eprint_diagnostics(&d, &sources);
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
        eprint_diagnostics(std::slice::from_ref(&d), &Sources::new());
        return Exit::Usage;
    }
    match args.format {
        Format::Json => print_json(&manifest),
        Format::Text => {
            for r in &reports {
                println!("{:3}/{:<3} {}/{}", r.kept, r.tried, r.suite, r.task);
            }
            println!("kept {kept} successful episodes of {tried} tried ({} tasks, {failed} did not compile) in {}", reports.len(), args.out.display());
        }
    }
    eprint_diagnostics(&errs, &Sources::new());
    if failed > 0 || reports.iter().any(|r| r.kept < args.per_task) {
        Exit::InputErrors
    } else {
        Exit::Ok
    }
}
