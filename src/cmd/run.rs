//! `nsvlac run`: compile an instruction (or load a plan), execute it with the scripted
//! expert (or, with `--policy DIR`, the learned policy) in the simulator, report success,
//! PSCR, steps and wall time; optionally render frames and a contact sheet of the episode,
//! and (`--trace-expert`) print the scripted expert's trace; `--record FILE` writes every
//! step's observation and action as one JSON episode (the demonstration format's fields),
//! for comparing a policy's path with the expert's from the same initial state.

use super::output::{Body, Document};
use super::{eprint_diagnostics, exit_for, fail_with, load_scene, one_stdin, read_input};
use super::{Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use nsvla_runtime::control::Controller;
use nsvla_runtime::control::Decision;
use nsvla_runtime::expert::trace::TraceLevel;
use nsvla_runtime::expert::ScriptedExpert;
use nsvla_runtime::learn::demo::Episode;
use nsvla_runtime::learn::record::Recorder;
use nsvla_runtime::obs::{Action, Observation};
use nsvla_runtime::run::episode::PrimitiveStatus;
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
    /// Execute this plan IR document (or what `compile --format json` printed) instead of
    /// compiling an instruction; `-` reads it from standard input
    #[arg(long, conflicts_with = "instruction")]
    pub plan: Option<PathBuf>,
    /// Scene: a LIBERO .bddl task file or a .nsv file (default: stdlib's kitchen); `-`
    /// reads it from standard input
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
    /// Write the episode (every step's observation, action and active primitive) to this
    /// JSON file: an `Episode` of the demonstration format, whoever acts
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Output format: text, or one `nsvlac.run/1` JSON document
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// `nsvlac.run/1`: one episode in the simulator (the fields are `null` when no episode
/// ran: the instruction or plan did not compile, the scene or checkpoint did not load).
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct RunOutcome {
    pub scene: Option<String>,
    pub instruction: Option<String>,
    pub seed: Option<u64>,
    /// `scripted`, or the learned policy's variant.
    pub controller: Option<String>,
    pub success: Option<bool>,
    /// Plan-stage completion rate in [0, 1].
    pub pscr: Option<f64>,
    /// Control steps.
    pub steps: Option<u32>,
    pub wall_seconds: Option<f64>,
    pub episode_seconds: Option<f64>,
    pub primitives: Option<Vec<PrimitiveStatus>>,
    pub goal: Option<Vec<GoalAtom>>,
    /// The simulator failure that stopped the episode early.
    pub error: Option<String>,
    /// Frames written with `--render`.
    pub frames: Option<Vec<String>>,
    /// The scripted expert's trace with `--trace-expert`: one record per event.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub expert_trace: Option<Vec<serde_json::Value>>,
}

impl Body for RunOutcome {
    const KIND: &'static str = "run";
    const ABOUT: &'static str = "`nsvlac run`: one episode of a plan in the simulator: success, PSCR, per-primitive status, the goal atoms.";
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct GoalAtom {
    pub atom: String,
    pub holds: bool,
}

/// Records frames of the episode.
struct Frames {
    every: u32,
    size: u32,
    step: u32,
    frames: Vec<(u32, Image, Image)>,
}

/// What the episode records: frames with `--render`, steps with `--record`.
struct Recording {
    frames: Option<Frames>,
    steps: Option<Recorder>,
}

impl Observer for Recording {
    fn record(&mut self, obs: &Observation, decision: &Decision, executed: &Action) {
        if let Some(r) = &mut self.steps {
            r.record(obs, decision, executed);
        }
    }
    fn after_step(&mut self, world: &World) {
        if let Some(f) = &mut self.frames {
            f.after_step(world);
        }
    }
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
    if let Err(d) = one_stdin(&[args.plan.as_deref(), args.scene.as_deref()]) {
        return fail_with::<RunOutcome>(&[d], &Sources::new(), args.format);
    }
    let (scene, scene_warnings) =
        match load_scene::<RunOutcome>(&mut session, args.scene.as_deref(), args.format) {
            Ok(s) => s,
            Err(e) => return e,
        };
    let compiled = match &args.plan {
        Some(path) => match read_input(path) {
            Ok(text) => {
                let name = if path.as_os_str() == "-" {
                    "<stdin>".to_string()
                } else {
                    path.display().to_string()
                };
                session.check_plan(&name, &super::plan_input(&text), Some(&scene))
            }
            Err(d) => return fail_with::<RunOutcome>(&[d], &Sources::new(), args.format),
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
        let mut diags = scene_warnings;
        diags.extend(compiled.diagnostics.iter().cloned());
        return fail_with::<RunOutcome>(&diags, &session.sources, args.format);
    };
    let fail = |d: Diagnostic| {
        let mut diags = scene_warnings.clone();
        diags.push(d);
        fail_with::<RunOutcome>(&diags, &session.sources, args.format)
    };
    let cfg = match args
        .set
        .as_deref()
        .map(|s| SimConfig::default().with_overrides(s))
        .transpose()
    {
        Ok(c) => c.unwrap_or_default(),
        Err(e) => return fail(Diagnostic::new(Code::Usage, format!("--set: {e}"))),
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
        Err(d) => return fail(d),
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
        return fail(d);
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
            Err(d) => return fail(d),
        },
        None => None,
    };
    let ctrl: &mut dyn Controller = match &mut learned {
        Some(c) => c,
        None => &mut expert,
    };
    let mut recording = Recording {
        frames: args.render.is_some().then(|| Frames {
            every: 4,
            size: args.size.clamp(16, 1024),
            step: 0,
            frames: Vec::new(),
        }),
        steps: args.record.is_some().then(|| Recorder::new(0.0, 0)),
    };
    let result = run_episode(&mut world, &plan, ctrl, horizon, &mut recording);
    let wall = t0.elapsed().as_secs_f64();
    let mut diags: Vec<Diagnostic> = scene_warnings.clone();
    diags.extend(
        compiled
            .diagnostics
            .iter()
            .filter(|d| !d.is_error())
            .cloned(),
    );
    diags.extend(world.warnings.iter().cloned());
    diags.extend(result.warnings.iter().cloned());
    if learned.is_none() {
        diags.extend(expert.plan_errors());
    }
    if let Some(e) = &result.error {
        diags.push(e.clone());
    }
    let mut written = Vec::new();
    if let (Some(dir), Some(frames)) = (&args.render, &recording.frames) {
        let a = img::render(&world, &Camera::agentview(&world), frames.size, frames.size);
        let b = img::render(&world, &Camera::topdown(&world), frames.size, frames.size);
        match write_frames(dir, frames, (a, b)) {
            Ok(w) => written = w,
            Err(d) => diags.push(d),
        }
    }
    if let (Some(path), Some(rec)) = (&args.record, recording.steps.take()) {
        let ep = Episode {
            suite: suite.clone(),
            task: plan.scene.clone(),
            instruction: plan.instruction.clone(),
            plan: plan.clone(),
            seed: args.seed,
            success: result.success,
            steps: rec.steps,
        };
        let bytes = serde_json::to_vec(&ep).unwrap_or_default();
        if let Err(d) = nsvla_runtime::files::write_atomic(path, &bytes) {
            diags.push(d);
        }
    }
    let controller = learned
        .as_ref()
        .map(|c| c.name().to_string())
        .unwrap_or_else(|| "scripted".into());
    let exit = exit_for(&diags);
    if args.format == Format::Json {
        let outcome = RunOutcome {
            scene: Some(plan.scene.clone()),
            instruction: Some(plan.instruction.clone()),
            seed: Some(args.seed),
            controller: Some(controller),
            success: Some(result.success),
            pscr: Some(result.pscr),
            steps: Some(result.steps),
            wall_seconds: Some(wall),
            episode_seconds: Some(result.wall_seconds),
            primitives: Some(result.primitives.clone()),
            goal: Some(
                result
                    .goal
                    .iter()
                    .map(|(g, ok)| GoalAtom {
                        atom: g.clone(),
                        holds: *ok,
                    })
                    .collect(),
            ),
            error: result.error.as_ref().map(|d| d.message.clone()),
            frames: Some(written.iter().map(|p| p.display().to_string()).collect()),
            expert_trace: (learned.is_none() && expert.trace().on()).then(|| {
                expert
                    .trace()
                    .records()
                    .iter()
                    .map(|r| serde_json::to_value(r).unwrap_or_default())
                    .collect()
            }),
        };
        Document::new(exit == Exit::Ok, &diags, &session.sources, outcome).print();
        return exit;
    }
    print_result(
        &plan,
        &result,
        wall,
        &written,
        learned.is_none().then_some(&expert),
        &controller,
        args.seed,
    );
    eprint_diagnostics(&diags, &session.sources);
    exit
}

/// The episode as text on stdout.
fn print_result(
    plan: &nsvla_compiler::ir::Plan,
    r: &EpisodeResult,
    wall: f64,
    written: &[PathBuf],
    expert: Option<&ScriptedExpert>,
    controller: &str,
    seed: u64,
) {
    let done = r.primitives.iter().filter(|p| p.completed).count();
    if let Some(t) = expert.map(|e| e.trace()).filter(|t| t.on()) {
        for record in t.records() {
            println!("{record}");
        }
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
