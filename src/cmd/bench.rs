//! `nsvlac bench`: timings measured in-process (release builds give the real figures).
//!
//! `nsvlac bench sim`: control steps and physics steps per second on one core for a
//! LIBERO-sized scene (arm + wooden cabinet + 8 objects), driven by the scripted expert and
//! by smooth random actions.
//!
//! `nsvlac bench expert --suite DIR --seeds N`: the scripted expert's success table over a
//! directory of task files (compiled plans), per task and in total.
//!
//! `nsvlac bench compile`: compiler throughput (see `bench_compile.rs`).
//!
//! `nsvlac bench policy`: latency of one decision of the learned policy, split into the
//! frozen encoder, the pointer classifier (row building, normalisation, forward) and the
//! solver (row building, normalisation, forward of the H-step chunk), at batch size 1 on
//! one candle thread, on real observations of a LIBERO task in the simulator.

use super::output::{Body, Document};
use super::{eprint_diagnostics, fail, fail_with, Exit, Format};
use nsvla_compiler::diag::Sources;
use nsvla_compiler::diag::{Code, Diagnostic};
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
    /// Simulator throughput: control and physics steps per second on one core
    Sim(SimArgs),
    /// Scripted expert success table over a directory of task files
    Expert(ExpertArgs),
    /// Compiler throughput: instructions per second on one thread
    Compile(super::bench_compile::CompileArgs),
}

#[derive(clap::Args)]
pub struct SimArgs {
    /// Control steps timed per driver (expert, random actions)
    #[arg(long, default_value_t = 2000)]
    pub steps: u32,
    /// Simulator settings `key=value,...` (substeps, iters, pgs, ...)
    #[arg(long)]
    pub set: Option<String>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

#[derive(clap::Args)]
pub struct ExpertArgs {
    /// Directory of .bddl task files (searched recursively)
    #[arg(long, default_value = "tests/libero")]
    pub suite: PathBuf,
    /// Seeds per task (0..N)
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// First seed
    #[arg(long, default_value_t = 0)]
    pub first_seed: u64,
    /// Worker threads (default: the available cores)
    #[arg(long, alias = "threads", default_value_t = nsvla_support::par::default_jobs())]
    pub jobs: usize,
    /// Only task files whose path contains this text
    #[arg(long)]
    pub filter: Option<String>,
    /// Simulator settings `key=value,...`
    #[arg(long)]
    pub set: Option<String>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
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
    #[arg(
        long,
        default_value = "tests/libero/libero_10/LIVING_ROOM_SCENE2_put_both_the_alphabet_soup_and_the_tomato_sauce_in_the_basket.bddl"
    )]
    pub task: PathBuf,
    /// Timed decisions
    #[arg(long, default_value_t = 2000)]
    pub iters: usize,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// `nsvlac.bench/1`: a measurement. `results` has the shape of the benchmark named by
/// `benchmark` (`policy`, `sim`, `expert`, `compile`); the figures are measurements, not a
/// contract, so its schema is left open.
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Benchmark {
    pub benchmark: Option<String>,
    pub results: Option<serde_json::Value>,
}

impl Body for Benchmark {
    const KIND: &'static str = "bench";
    const ABOUT: &'static str = "`nsvlac bench ...`: the measurements of one benchmark.";
}

/// Print a benchmark's `--format json` document.
pub fn print_benchmark(what: &str, results: &impl serde::Serialize) {
    let body = Benchmark {
        benchmark: Some(what.to_string()),
        results: serde_json::to_value(results).ok(),
    };
    Document::new(true, &[], &Sources::new(), body).print();
}

fn stats(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len().max(1);
    let mean = v.iter().sum::<f64>() / n as f64;
    let q = |p: f64| {
        v.get(((n as f64 - 1.0) * p).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    serde_json::json!({"mean_us": mean, "median_us": q(0.5), "p90_us": q(0.9), "min_us": q(0.0)})
}

pub fn run(args: Args) -> Exit {
    match args.what {
        What::Policy(a) => policy(a),
        What::Sim(a) => sim(a),
        What::Expert(a) => expert(a),
        What::Compile(a) => super::bench_compile::compile(a),
    }
}

fn policy(a: PolicyArgs) -> Exit {
    let mut session = Session::new();
    let (scene, diags) = session.load_scene(&a.task);
    let Some(scene) = scene else {
        return fail_with::<Benchmark>(&diags, &session.sources, a.format);
    };
    let instruction = scene.language.clone().unwrap_or_default();
    let Some(plan) = session.compile(&instruction, &scene).plan else {
        return fail::<Benchmark>(
            Diagnostic::new(
                Code::EvalSuite,
                format!("the instruction of `{}` does not compile", a.task.display()),
            ),
            a.format,
        );
    };
    let policy = match &a.policy {
        Some(dir) => match checkpoint::load(dir) {
            Ok(p) => p,
            Err(d) => return fail::<Benchmark>(d, a.format),
        },
        None => Policy::untrained(
            ArchConfig::default(),
            OpVocab::new(plan.steps.iter().map(|s| s.op.as_str())),
            0,
        ),
    };
    let mut world = match World::new(&scene, 0, SimConfig::default()) {
        Ok(w) => w,
        Err(d) => return fail::<Benchmark>(d, a.format),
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
            let _ = std::hint::black_box(policy.pointer_logits(
                &tokens,
                obs,
                &steps[m],
                steps.get(m + 1),
            ));
        }
        let t2 = Instant::now();
        let _ = std::hint::black_box(policy.chunk_normalised(
            &tokens,
            obs,
            steps.get(m),
            m,
            plan.steps.len(),
        ));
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
        Format::Json => print_benchmark("policy", &report),
        Format::Text => {
            let g = |k: &str, f: &str| report[k][f].as_f64().unwrap_or(0.0);
            println!(
                "policy {} ({}, {} parameters, H = {}), {} tokens, {} decisions{}",
                report["policy"].as_str().unwrap_or(""),
                report["variant"].as_str().unwrap_or(""),
                params,
                policy.config.arch.horizon,
                report["tokens"],
                a.iters,
                if cfg!(debug_assertions) {
                    " [debug build: use --release]"
                } else {
                    ""
                }
            );
            println!(
                "{:<12} {:>10} {:>10} {:>10}",
                "part", "median µs", "mean µs", "p90 µs"
            );
            for k in ["encoder", "classifier", "solver", "decision"] {
                println!(
                    "{:<12} {:>10.1} {:>10.1} {:>10.1}",
                    k,
                    g(k, "median_us"),
                    g(k, "mean_us"),
                    g(k, "p90_us")
                );
            }
            println!(
                "per control step (one decision per H = {} steps): {:.1} µs",
                policy.config.arch.horizon,
                g("decision", "mean_us") / policy.config.arch.horizon.max(1) as f64
            );
        }
    }
    Exit::Ok
}

fn sim_config(set: Option<&str>, format: Format) -> Result<SimConfig, Exit> {
    match set
        .map(|s| SimConfig::default().with_overrides(s))
        .transpose()
    {
        Ok(c) => Ok(c.unwrap_or_default()),
        Err(e) => Err(fail::<Benchmark>(
            Diagnostic::new(Code::Usage, format!("--set: {e}")),
            format,
        )),
    }
}

fn sim(a: SimArgs) -> Exit {
    use nsvla_runtime::expert::ScriptedExpert;
    use nsvla_runtime::run::episode::{run_episode, NoObserver};
    let cfg = match sim_config(a.set.as_deref(), a.format) {
        Ok(c) => c,
        Err(e) => return e,
    };
    let scene = nsvla_runtime::run::tasks::bench_scene();
    let mut session = Session::new();
    let out = session.compile(scene.language.as_deref().unwrap_or_default(), &scene);
    let Some(plan) = out.plan else {
        let mut diags = out.diagnostics.clone();
        diags.push(Diagnostic::new(
            Code::EvalSuite,
            "the bench scene's instruction does not compile",
        ));
        return fail_with::<Benchmark>(&diags, &session.sources, a.format);
    };
    // Expert-driven: repeated episodes until the step budget is used.
    let mut expert_steps = 0u32;
    let mut expert_secs = 0.0;
    let mut seed = 0;
    while expert_steps < a.steps {
        let mut world = match World::new(&scene, seed, cfg) {
            Ok(w) => w,
            Err(d) => return fail::<Benchmark>(d, a.format),
        };
        let mut ex = ScriptedExpert::new(&scene);
        let t0 = Instant::now();
        let r = run_episode(
            &mut world,
            &plan,
            &mut ex,
            (a.steps - expert_steps).min(300),
            &mut NoObserver,
        );
        expert_secs += t0.elapsed().as_secs_f64();
        expert_steps += r.steps.max(1);
        seed += 1;
    }
    // Smooth random actions (an Ornstein-Uhlenbeck-like walk), the gripper toggling.
    let mut world = match World::new(&scene, 0, cfg) {
        Ok(w) => w,
        Err(d) => return fail::<Benchmark>(d, a.format),
    };
    let mut state = [0f32; 6];
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut uniform = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f32 / (1u64 << 53) as f32 * 2.0 - 1.0
    };
    let t0 = Instant::now();
    let mut random_steps = 0u32;
    let mut random_error = None;
    for k in 0..a.steps {
        for v in state.iter_mut() {
            *v = (0.9 * *v + 0.3 * uniform()).clamp(-1.0, 1.0);
        }
        let mut act = [
            state[0],
            state[1],
            state[2],
            0.3 * state[3],
            0.3 * state[4],
            0.3 * state[5],
            if (k / 25) % 2 == 0 { 1.0 } else { -1.0 },
        ];
        // Keep the hand above the table and within reach.
        let tcp = world.tcp().translation.vector;
        let home = nalgebra::Vector3::new(
            world.arena_spec.robot_base.x + 0.5,
            0.0,
            world.arena_spec.surface_z + 0.2,
        );
        for i in 0..3 {
            act[i] = (act[i] + ((home[i] - tcp[i]) * 4.0) as f32).clamp(-1.0, 1.0);
        }
        if let Err(d) = world.step(&act) {
            random_error = Some(d);
            break;
        }
        random_steps += 1;
    }
    let random_secs = t0.elapsed().as_secs_f64();
    let report = serde_json::json!({
        "scene": "arm + wooden_cabinet + 8 objects (kitchen table)",
        "substeps": cfg.substeps,
        "dt": cfg.dt(),
        "solver_iterations": cfg.solver_iterations,
        "pgs_iterations": cfg.pgs_iterations,
        "debug_build": cfg!(debug_assertions),
        "expert": {"control_steps": expert_steps, "seconds": expert_secs, "control_steps_per_s": expert_steps as f64 / expert_secs, "physics_steps_per_s": (expert_steps as f64 * cfg.substeps as f64) / expert_secs},
        "random": {"control_steps": random_steps, "seconds": random_secs, "control_steps_per_s": random_steps as f64 / random_secs, "physics_steps_per_s": (random_steps as f64 * cfg.substeps as f64) / random_secs, "error": random_error.as_ref().map(|d| d.message.clone())},
    });
    match a.format {
        Format::Json => print_benchmark("sim", &report),
        Format::Text => {
            println!(
                "scene: arm + wooden_cabinet + 8 objects; dt {:.4} s ({} physics steps per control step), {} solver x {} PGS iterations{}",
                cfg.dt(),
                cfg.substeps,
                cfg.solver_iterations,
                cfg.pgs_iterations,
                if cfg!(debug_assertions) { " [debug build: use --release]" } else { "" }
            );
            for k in ["expert", "random"] {
                println!(
                    "{:<7} {:>6} control steps in {:>6.2} s: {:>7.0} control steps/s, {:>8.0} physics steps/s (one core)",
                    k,
                    report[k]["control_steps"],
                    report[k]["seconds"].as_f64().unwrap_or(0.0),
                    report[k]["control_steps_per_s"].as_f64().unwrap_or(0.0),
                    report[k]["physics_steps_per_s"].as_f64().unwrap_or(0.0)
                );
            }
            if let Some(d) = &random_error {
                println!("random actions stopped early: {}", d.message);
            }
        }
    }
    Exit::Ok
}

fn expert(a: ExpertArgs) -> Exit {
    use nsvla_runtime::expert::ScriptedExpert;
    use nsvla_runtime::run::episode::{run_episode, NoObserver};
    use std::sync::atomic::Ordering;
    let cfg = match sim_config(a.set.as_deref(), a.format) {
        Ok(c) => c,
        Err(e) => return e,
    };
    let files = match nsvla_runtime::run::tasks::list(&a.suite) {
        Ok(f) => f,
        Err(e) => {
            return fail::<Benchmark>(
                Diagnostic::new(
                    Code::IoRead,
                    format!("cannot read `{}`: {e}", a.suite.display()),
                ),
                a.format,
            )
        }
    };
    let files: Vec<PathBuf> = files
        .into_iter()
        .filter(|f| {
            a.filter
                .as_deref()
                .is_none_or(|t| f.display().to_string().contains(t))
        })
        .collect();
    let mut tasks = Vec::new();
    let mut not_compiled = Vec::new();
    for f in &files {
        match nsvla_runtime::run::tasks::load(f, None) {
            Ok(t) => tasks.push(t),
            Err((d, sources)) => {
                if a.format == Format::Text {
                    eprint_diagnostics(&d, &sources);
                }
                not_compiled.push(f.display().to_string());
            }
        }
    }
    #[derive(serde::Serialize)]
    struct Row {
        suite: String,
        task: String,
        episodes: u64,
        successes: u64,
        pscr: f64,
        mean_steps: f64,
        failures: Vec<String>,
    }
    let bar = indicatif::ProgressBar::new(tasks.len() as u64 * a.seeds);
    let steps_total = std::sync::atomic::AtomicU64::new(0);
    let t0 = Instant::now();
    let rows = nsvla_support::par::map(a.jobs, &tasks, |t| {
        let mut row = Row {
            suite: t.suite.clone(),
            task: t.scene.id.clone(),
            episodes: a.seeds,
            successes: 0,
            pscr: 0.0,
            mean_steps: 0.0,
            failures: vec![],
        };
        for seed in a.first_seed..a.first_seed + a.seeds {
            match World::new(&t.scene, seed, cfg) {
                Err(d) => row.failures.push(format!("seed {seed}: {}", d.message)),
                Ok(mut w) => {
                    let mut ex = ScriptedExpert::new(&t.scene);
                    let r = run_episode(&mut w, &t.plan, &mut ex, t.horizon, &mut NoObserver);
                    steps_total.fetch_add(r.steps as u64, Ordering::Relaxed);
                    row.pscr += r.pscr;
                    row.mean_steps += r.steps as f64;
                    if r.success {
                        row.successes += 1;
                    } else {
                        let why = match (&r.error, ex.status.gave_up) {
                            (Some(e), _) => format!("error: {}", e.message),
                            (None, Some(k)) => {
                                format!("gave up on step {} ({})", k + 1, ex.status.phase)
                            }
                            (None, None) => format!("horizon, last phase {}", ex.status.phase),
                        };
                        row.failures.push(format!("seed {seed}: {why}"));
                    }
                }
            }
            bar.inc(1);
        }
        row.pscr /= a.seeds.max(1) as f64;
        row.mean_steps /= a.seeds.max(1) as f64;
        row
    });
    bar.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    let eps: u64 = rows.iter().map(|r| r.episodes).sum();
    let ok: u64 = rows.iter().map(|r| r.successes).sum();
    let good = rows
        .iter()
        .filter(|r| r.successes as f64 >= 0.9 * r.episodes as f64)
        .count();
    let steps = steps_total.load(Ordering::Relaxed);
    match a.format {
        Format::Json => print_benchmark(
            "expert",
            &serde_json::json!({"tasks": rows, "episodes": eps, "successes": ok, "tasks_at_90": good, "not_compiled": not_compiled, "seconds": secs, "control_steps": steps}),
        ),
        Format::Text => {
            println!("| suite | task | success | PSCR | steps |");
            println!("|---|---|---|---|---|");
            for r in &rows {
                println!(
                    "| {} | {} | {}/{} | {:.2} | {:.0} |",
                    r.suite, r.task, r.successes, r.episodes, r.pscr, r.mean_steps
                );
            }
            println!();
            println!(
                "total {ok}/{eps} episodes ({:.1}%), {good}/{} tasks at >= 90%; {} control steps in {:.1} s on {} threads",
                100.0 * ok as f64 / eps.max(1) as f64,
                rows.len(),
                steps,
                secs,
                a.jobs.max(1)
            );
            for r in rows.iter().filter(|r| !r.failures.is_empty()) {
                println!("  {}/{}: {}", r.suite, r.task, r.failures.join("; "));
            }
            for f in &not_compiled {
                println!("  did not compile: {f}");
            }
        }
    }
    Exit::Ok
}
