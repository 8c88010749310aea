//! `nsvlac run`: compile an instruction (or load a plan), execute it with the scripted
//! expert (or, with `--policy DIR`, the learned policy) in the simulator, report success,
//! PSCR, steps and wall time; optionally render frames and a contact sheet of the episode,
//! and (`--trace-expert`) print the scripted expert's trace.

use super::{eprint_diagnostics, exit_for, load_scene, print_json, Exit, Format};
use nsvla_compiler::diag::{render, Code, Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use nsvla_runtime::control::Controller;
use nsvla_runtime::expert::trace::TraceLevel;
use nsvla_runtime::expert::ScriptedExpert;
use nsvla_runtime::run::episode::{horizon_for_suite, run_episode, EpisodeResult, Observer};
use nsvla_runtime::sim::render::{self as img, Camera, Image};
use nsvla_runtime::sim::{SimConfig, World};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverKind {
    /// The scripted expert (closed-loop phase machines on the simulator's state)
    Scripted,
    /// The learned classifier and chunked solver loaded from `--policy`
    Learned,
}

/// What `--trace-expert` records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TraceKind {
    /// Phase changes and what the skills plan (grasps, release points, pushes, joints)
    Skills,
    /// That, and every object's observed pose at every control step
    Objects,
}

#[derive(clap::Args)]
pub struct Args {
    /// The instruction to execute (default: the scene's own `(:language ...)`)
    pub instruction: Option<String>,
    /// Execute this plan IR document instead of compiling an instruction
    #[arg(long, conflicts_with = "instruction")]
    pub plan: Option<PathBuf>,
    /// Scene: a LIBERO .bddl task file or a .nsv file (default: stdlib's kitchen)
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Seed of the initial state (object placement, joint states)
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Control-step limit (default: the suite's LIBERO horizon, 400 otherwise)
    #[arg(long)]
    pub horizon: Option<u32>,
    /// Write frames (every 4th step), the final frame and a contact sheet to this directory
    #[arg(long)]
    pub render: Option<PathBuf>,
    /// Frame size in pixels (square)
    #[arg(long, default_value_t = 128)]
    pub size: u32,
    /// Execute with the learned policy of this checkpoint (written by `nsvlac train`)
    /// instead of the scripted expert
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Who acts: the scripted expert, or the learned pointer + solver of `--policy`
    /// (default: learned when `--policy` is given, else scripted)
    #[arg(long, value_enum)]
    pub solver: Option<SolverKind>,
    /// Print the scripted expert's trace: one line per event before the summary, or the
    /// `expert_trace` array with `--format json` (`--trace-expert=objects`: also every
    /// object's pose at every step)
    #[arg(
        long,
        value_enum,
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "skills"
    )]
    pub trace_expert: Option<TraceKind>,
    /// Simulator settings `key=value,...` (substeps, iters, pgs, hz, ...), for experiments
    #[arg(long)]
    pub set: Option<String>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// Records frames of the episode.
struct Frames {
    every: u32,
    size: u32,
    step: u32,
    frames: Vec<(u32, Image, Image)>,
}

impl Observer for Frames {
    fn after_step(&mut self, world: &World) {
        if self.step % self.every == 0 {
            let a = img::render(world, &Camera::agentview(world), self.size, self.size);
            let b = img::render(world, &Camera::topdown(world), self.size, self.size);
            self.frames.push((self.step, a, b));
        }
        self.step += 1;
    }
}

fn write_frames(
    dir: &Path,
    frames: &Frames,
    last: (Image, Image),
) -> Result<Vec<PathBuf>, Diagnostic> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Diagnostic::new(
            nsvla_compiler::diag::Code::IoWrite,
            format!("cannot create `{}`: {e}", dir.display()),
        )
    })?;
    let mut written = Vec::new();
    for (k, a, b) in &frames.frames {
        let p = dir.join(format!("frame_{k:04}.png"));
        img::contact_sheet(&[a.clone(), b.clone()], 2).save(&p)?;
        written.push(p);
    }
    let p = dir.join("final.png");
    img::contact_sheet(&[last.0.clone(), last.1.clone()], 2).save(&p)?;
    written.push(p);
    // Contact sheet: up to 16 agentview frames evenly spaced, the final frame last.
    let n = frames.frames.len();
    let pick = 15.min(n);
    let mut sheet: Vec<Image> = (0..pick)
        .map(|i| frames.frames[i * n / pick.max(1)].1.clone())
        .collect();
    sheet.push(last.0);
    let p = dir.join("sheet.png");
    img::contact_sheet(&sheet, 4).save(&p)?;
    written.push(p);
    Ok(written)
}

pub fn run(args: Args) -> Exit {
    let mut session = Session::new();
    session.set_route(super::semantic::route_state());
    let scene = match load_scene(&mut session, args.scene.as_deref(), args.format) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let compiled = match &args.plan {
        Some(path) => match nsvla_compiler::diag::input::read_source(path) {
            Ok(text) => session.check_plan(&path.display().to_string(), &text, Some(&scene)),
            Err(d) => {
                eprint_diagnostics(std::slice::from_ref(&d), &Sources::new());
                return super::exit_for(std::slice::from_ref(&d));
            }
        },
        None => {
            let text = args
                .instruction
                .clone()
                .or_else(|| scene.language.clone())
                .unwrap_or_default();
            session.compile(&text, &scene)
        }
    };
    let Some(plan) = compiled.plan.clone() else {
        report_diags(&compiled.diagnostics, &session.sources, args.format);
        return match exit_for(&compiled.diagnostics) {
            Exit::Ok => Exit::InputErrors,
            e => e,
        };
    };
    let cfg = match args
        .set
        .as_deref()
        .map(|s| SimConfig::default().with_overrides(s))
        .transpose()
    {
        Ok(c) => c.unwrap_or_default(),
        Err(e) => {
            eprintln!("error[E0003]: --set: {e}");
            return Exit::Usage;
        }
    };
    let suite = args
        .scene
        .as_deref()
        .map(nsvla_runtime::run::tasks::suite_of)
        .unwrap_or_default();
    let horizon = args.horizon.unwrap_or_else(|| horizon_for_suite(&suite));
    let t0 = std::time::Instant::now();
    let mut world = match World::new(&scene, args.seed, cfg) {
        Ok(w) => w,
        Err(d) => {
            report_diags(std::slice::from_ref(&d), &session.sources, args.format);
            return exit_for(&[d]);
        }
    };
    let trace = match args.trace_expert {
        None => TraceLevel::Off,
        Some(TraceKind::Skills) => TraceLevel::Skills,
        Some(TraceKind::Objects) => TraceLevel::Objects,
    };
    let mut expert = ScriptedExpert::traced(&scene, trace);
    let solver = args.solver.unwrap_or(if args.policy.is_some() {
        SolverKind::Learned
    } else {
        SolverKind::Scripted
    });
    let usage = if solver != SolverKind::Learned {
        None
    } else if args.policy.is_none() {
        Some(
            Diagnostic::new(
                Code::Usage,
                "`--solver learned` needs a checkpoint: `--policy DIR`",
            )
            .with_help("train one with `nsvlac train --demos DIR --out DIR`"),
        )
    } else if args.trace_expert.is_some() {
        Some(
            Diagnostic::new(
                Code::Usage,
                "`--trace-expert` traces the scripted expert, but the learned policy acts here",
            )
            .with_help("add `--solver scripted`, or leave out `--trace-expert`"),
        )
    } else {
        None
    };
    if let Some(d) = usage {
        report_diags(std::slice::from_ref(&d), &session.sources, args.format);
        return exit_for(&[d]);
    }
    let mut learned = match args
        .policy
        .as_ref()
        .filter(|_| solver == SolverKind::Learned)
    {
        Some(dir) => match nsvla_runtime::policy::checkpoint::load(dir) {
            Ok(p) => Some(nsvla_runtime::policy::controller::NsController::new(
                std::sync::Arc::new(p),
            )),
            Err(d) => {
                report_diags(std::slice::from_ref(&d), &session.sources, args.format);
                return exit_for(&[d]);
            }
        },
        None => None,
    };
    let ctrl: &mut dyn Controller = match &mut learned {
        Some(c) => c,
        None => &mut expert,
    };
    let mut frames = Frames {
        every: 4,
        size: args.size.clamp(16, 1024),
        step: 0,
        frames: Vec::new(),
    };
    let result = if args.render.is_some() {
        run_episode(&mut world, &plan, ctrl, horizon, &mut frames)
    } else {
        run_episode(
            &mut world,
            &plan,
            ctrl,
            horizon,
            &mut nsvla_runtime::run::episode::NoObserver,
        )
    };
    let wall = t0.elapsed().as_secs_f64();
    let mut diags: Vec<Diagnostic> = compiled
        .diagnostics
        .iter()
        .filter(|d| !d.is_error())
        .cloned()
        .collect();
    diags.extend(world.warnings.iter().cloned());
    diags.extend(result.warnings.iter().cloned());
    if learned.is_none() {
        diags.extend(expert.plan_errors());
    }
    if let Some(e) = &result.error {
        diags.push(e.clone());
    }
    let mut written = Vec::new();
    if let Some(dir) = &args.render {
        let a = img::render(&world, &Camera::agentview(&world), frames.size, frames.size);
        let b = img::render(&world, &Camera::topdown(&world), frames.size, frames.size);
        match write_frames(dir, &frames, (a, b)) {
            Ok(w) => written = w,
            Err(d) => diags.push(d),
        }
    }
    let controller = learned
        .as_ref()
        .map(|c| c.name().to_string())
        .unwrap_or_else(|| "scripted".into());
    print_result(
        &args,
        &plan,
        &result,
        wall,
        &written,
        learned.is_none().then_some(&expert),
        &controller,
        args.seed,
    );
    report_diags(&diags, &session.sources, args.format);
    exit_for(&diags)
}

fn report_diags(diags: &[Diagnostic], sources: &Sources, format: Format) {
    match format {
        Format::Text => eprint_diagnostics(diags, sources),
        Format::Json => {
            if !diags.is_empty() {
                eprintln!(
                    "{}",
                    serde_json::to_string(&render::to_json(diags, sources)).unwrap_or_default()
                );
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn print_result(
    args: &Args,
    plan: &nsvla_compiler::ir::Plan,
    r: &EpisodeResult,
    wall: f64,
    written: &[PathBuf],
    expert: Option<&ScriptedExpert>,
    controller: &str,
    seed: u64,
) {
    let done = r.primitives.iter().filter(|p| p.completed).count();
    let trace = expert.map(|e| e.trace()).filter(|t| t.on());
    match args.format {
        Format::Json => {
            let mut v = serde_json::json!({
                "scene": plan.scene,
                "instruction": plan.instruction,
                "seed": seed,
                "controller": controller,
                "success": r.success,
                "pscr": r.pscr,
                "steps": r.steps,
                "wall_seconds": wall,
                "episode_seconds": r.wall_seconds,
                "primitives": r.primitives,
                "goal": r.goal.iter().map(|(g, ok)| serde_json::json!({"atom": g, "holds": ok})).collect::<Vec<_>>(),
                "error": r.error.as_ref().map(|d| d.message.clone()),
                "frames": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            });
            if let Some(t) = trace {
                v["expert_trace"] = serde_json::to_value(t.records()).unwrap_or_default();
            }
            print_json(&v);
        }
        Format::Text => {
            for record in trace.map(|t| t.records()).unwrap_or_default() {
                println!("{record}");
            }
            println!(
                "scene {} seed {} ({controller}): {:?}",
                plan.scene, seed, plan.instruction
            );
            for p in &r.primitives {
                let args: Vec<String> = plan.steps[p.index]
                    .args
                    .iter()
                    .map(|(k, v)| format!("{k}={}", v.as_str().unwrap_or_default()))
                    .collect();
                let status = match p.completed_at {
                    Some(t) => format!("done at step {t}"),
                    None => "not done".to_string(),
                };
                println!(
                    "  {}. {}({}) [{}]: {}",
                    p.index + 1,
                    p.op,
                    args.join(", "),
                    p.condition.join(" & "),
                    status
                );
            }
            for (g, ok) in &r.goal {
                println!(
                    "  goal {g}: {}",
                    if *ok { "holds" } else { "does not hold" }
                );
            }
            println!(
                "success: {}  PSCR: {:.2} ({}/{})  steps: {}  wall: {:.2} s",
                r.success,
                r.pscr,
                done,
                r.primitives.len(),
                r.steps,
                wall
            );
            if !r.success {
                if let Some(k) = expert.and_then(|e| e.status.gave_up) {
                    println!("  the expert gave up on step {}", k + 1);
                }
            }
            if let Some(p) = written.last() {
                println!(
                    "  frames: {} files, contact sheet {}",
                    written.len(),
                    p.display()
                );
            }
        }
    }
}
