//! `nsvlac bench`: timings measured in-process (release builds give the real figures).
//!
//! `nsvlac bench policy`: latency of one decision of the learned policy, split into the
//! frozen encoder, the pointer classifier (row building, normalisation, forward) and the
//! solver (row building, normalisation, forward of the H-step chunk), at batch size 1 on
//! one candle thread, on real observations of a LIBERO task in the simulator.

use super::{eprint_diagnostics, exit_for, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use nsvla_runtime::policy::features::{ArchConfig, OpVocab};
use nsvla_runtime::policy::{checkpoint, Policy};
use nsvla_runtime::sim::{SimConfig, World};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Subcommand)]
pub enum What {
    /// Decision latency of the learned policy (classifier + solver forward)
    Policy(PolicyArgs),
}

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Args)]
pub struct PolicyArgs {
    /// Checkpoint directory (default: an untrained policy of the default architecture)
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Task file whose simulated observations are used
    #[arg(long, default_value = "tests/libero/libero_10/LIVING_ROOM_SCENE2_put_both_the_alphabet_soup_and_the_tomato_sauce_in_the_basket.bddl")]
    pub task: PathBuf,
    /// Timed decisions
    #[arg(long, default_value_t = 2000)]
    pub iters: usize,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

fn fail(d: Diagnostic) -> Exit {
    eprint_diagnostics(std::slice::from_ref(&d), &Sources::new());
    exit_for(&[d])
}

fn stats(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len().max(1);
    let mean = v.iter().sum::<f64>() / n as f64;
    let q = |p: f64| v.get(((n as f64 - 1.0) * p).round() as usize).copied().unwrap_or(0.0);
    serde_json::json!({"mean_us": mean, "median_us": q(0.5), "p90_us": q(0.9), "min_us": q(0.0)})
}

pub fn run(args: Args) -> Exit {
    match args.what {
        What::Policy(a) => policy(a),
    }
}

fn policy(a: PolicyArgs) -> Exit {
    let mut session = Session::new();
    let (scene, diags) = session.load_scene(&a.task);
    let Some(scene) = scene else {
        eprint_diagnostics(&diags, &session.sources);
        return exit_for(&diags);
    };
    let instruction = scene.language.clone().unwrap_or_default();
    let Some(plan) = session.compile(&instruction, &scene).plan else {
        return fail(Diagnostic::new(Code::EvalSuite, format!("the instruction of `{}` does not compile", a.task.display())));
    };
    let policy = match &a.policy {
        Some(dir) => match checkpoint::load(dir) {
            Ok(p) => p,
            Err(d) => return fail(d),
        },
        None => Policy::untrained(ArchConfig::default(), OpVocab::new(plan.steps.iter().map(|s| s.op.as_str())), 0),
    };
    let mut world = match World::new(&scene, 0, SimConfig::default()) {
        Ok(w) => w,
        Err(d) => return fail(d),
    };
    // A pool of real observations along a short random-free trajectory (the arm holds).
    let mut pool = Vec::new();
    for _ in 0..16 {
        pool.push(world.observe());
        if world.step(&[0.0, 0.0, -0.2, 0.0, 0.0, 0.0, -1.0]).is_err() {
            break;
        }
    }
    let f = policy.featurizer();
    let (mut enc, mut cls, mut sol, mut total) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..a.iters + 50 {
        let obs = &pool[i % pool.len()];
        let t0 = Instant::now();
        let tokens = policy.encoder.encode(obs, &plan.instruction);
        let steps = f.plan_steps(&plan, &tokens, obs);
        let t1 = Instant::now();
        let m = (i / 7) % plan.steps.len().max(1);
        if policy.classifier.is_some() && !steps.is_empty() {
            let _ = std::hint::black_box(policy.pointer_logits(&tokens, obs, &steps[m], steps.get(m + 1)));
        }
        let t2 = Instant::now();
        let _ = std::hint::black_box(policy.chunk_normalised(&tokens, obs, steps.get(m), m, plan.steps.len()));
        let t3 = Instant::now();
        if i >= 50 {
            enc.push((t1 - t0).as_secs_f64() * 1e6);
            cls.push((t2 - t1).as_secs_f64() * 1e6);
            sol.push((t3 - t2).as_secs_f64() * 1e6);
            total.push((t3 - t0).as_secs_f64() * 1e6);
        }
    }
    let params: usize = policy.vars.values().map(|v| v.elem_count()).sum();
    let report = serde_json::json!({
        "policy": a.policy.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "untrained default architecture".into()),
        "variant": policy.variant().as_str(),
        "parameters": params,
        "horizon": policy.config.arch.horizon,
        "task": a.task.display().to_string(),
        "tokens": pool[0].objects.len() + nsvla_runtime::policy::encode::words(&plan.instruction).len(),
        "iters": a.iters,
        "candle_threads": std::env::var("CANDLE_NUM_THREADS").unwrap_or_default(),
        "debug_build": cfg!(debug_assertions),
        "encoder": stats(enc),
        "classifier": stats(cls),
        "solver": stats(sol),
        "decision": stats(total),
    });
    match a.format {
        Format::Json => println!("{}", serde_json::to_string_pretty(&report).unwrap_or_default()),
        Format::Text => {
            let g = |k: &str, f: &str| report[k][f].as_f64().unwrap_or(0.0);
            println!("policy {} ({}, {} parameters, H = {}), {} tokens, {} decisions{}", report["policy"].as_str().unwrap_or(""), report["variant"].as_str().unwrap_or(""), params, policy.config.arch.horizon, report["tokens"], a.iters, if cfg!(debug_assertions) { " [debug build: use --release]" } else { "" });
            println!("{:<12} {:>10} {:>10} {:>10}", "part", "median µs", "mean µs", "p90 µs");
            for k in ["encoder", "classifier", "solver", "decision"] {
                println!("{:<12} {:>10.1} {:>10.1} {:>10.1}", k, g(k, "median_us"), g(k, "mean_us"), g(k, "p90_us"));
            }
            println!("per control step (one decision per H = {} steps): {:.1} µs", policy.config.arch.horizon, g("decision", "mean_us") / policy.config.arch.horizon.max(1) as f64);
        }
    }
    Exit::Ok
}
