//! The episode loop: a controller acts on the world until the goal holds or the horizon is
//! reached; goal atoms and every primitive's terminal condition are evaluated every step.
//!
//! A primitive's terminal condition is the conjunction of its positive IR effects that the
//! simulator can evaluate (`Holding(x)` for pick, `HandEmpty() & On(x, y)` for place_on,
//! `Open(x)` for open...). Primitive `k` counts as completed once its condition holds at a
//! step where the controller's pointer is at or past `k`; when the episode ends in success,
//! also if its condition's scene atoms hold at the end (`HandEmpty()` is not waited for: the
//! episode stops the moment the goal holds, before the last release). PSCR (plan-stage
//! completion rate) is the fraction of completed primitives.
//!
//! For diagnostics every primitive also records when the controller's pointer first
//! reached it (`reached_at`) and when its condition first held whatever the pointer
//! (`first_held`); the controller is told every step which conditions hold
//! ([`Controller::conditions`]).

use crate::control::{Controller, Decision};
use crate::obs::{Action, Observation};
use crate::sim::predicates::{self, PredContext};
use crate::sim::World;
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::ir::{Plan, Step};
use nsvla_compiler::scene::model::Atom;

/// LIBERO's episode limits (control steps) by suite name; 400 for anything else.
pub fn horizon_for_suite(suite: &str) -> u32 {
    match suite {
        "libero_spatial" => 220,
        "libero_object" => 280,
        "libero_goal" => 300,
        "libero_10" => 520,
        _ => 400,
    }
}

/// Hooks called every control step.
pub trait Observer {
    /// The action to execute for the controller's decision (default: as decided). Demo
    /// recording injects noise here.
    fn execute(&mut self, _obs: &Observation, decision: &Decision) -> Action {
        decision.action
    }
    /// Called after the decision, before the world steps.
    fn record(&mut self, _obs: &Observation, _decision: &Decision, _executed: &Action) {}
    /// Called with the world after every control step (and once before the first).
    fn after_step(&mut self, _world: &World) {}
    /// Whether to end the episode now (checked before every control step; the RL
    /// collector stops episodes that make no progress). The episode then ends unsuccessful
    /// unless its goal already holds.
    fn stop(&self) -> bool {
        false
    }
}

/// An observer that does nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

/// Status of one primitive of the plan.
#[derive(Clone, Debug, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub struct PrimitiveStatus {
    pub index: usize,
    pub op: String,
    /// The atoms of its terminal condition that the simulator evaluates.
    pub condition: Vec<String>,
    /// Effects left out of the condition (negated or not evaluable).
    pub unevaluated: Vec<String>,
    pub completed: bool,
    /// First control step at which the condition held with the pointer at or past it.
    pub completed_at: Option<u32>,
    /// First control step at which the condition held, wherever the pointer was (0: in the
    /// initial state).
    pub first_held: Option<u32>,
    /// First control step at which the controller's pointer was at or past this primitive
    /// (the step the decision was taken at; 0 for the first primitive).
    pub reached_at: Option<u32>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct EpisodeResult {
    pub success: bool,
    pub steps: u32,
    /// Plan-stage completion rate in [0, 1].
    pub pscr: f64,
    pub primitives: Vec<PrimitiveStatus>,
    /// Goal atoms and whether they held at the end.
    pub goal: Vec<(String, bool)>,
    /// The simulator failure that stopped the episode early, if any.
    #[serde(skip)]
    pub error: Option<Diagnostic>,
    /// Warnings: goal atoms or effects the simulator cannot evaluate.
    #[serde(skip)]
    pub warnings: Vec<Diagnostic>,
    pub wall_seconds: f64,
}

fn positive_effects(step: &nsvla_compiler::ir::Step) -> Vec<String> {
    step.effects
        .iter()
        .filter(|e| !e.trim_start().starts_with('!'))
        .map(|e| e.trim().to_string())
        .collect()
}

/// Whether each primitive's (non-empty) condition holds in `world` at control step `step`;
/// records the first step it did.
fn conditions_held(
    world: &World,
    prims: &mut [(PrimitiveStatus, Vec<Atom>)],
    step: u32,
    holds_all: &dyn Fn(&World, &[Atom]) -> bool,
) -> Vec<bool> {
    prims
        .iter_mut()
        .map(|(status, atoms)| {
            let h = !atoms.is_empty() && holds_all(world, atoms);
            if h {
                status.first_held.get_or_insert(step);
            }
            h
        })
        .collect()
}

/// A primitive's terminal condition: its positive effects that the simulator evaluates.
#[derive(Clone, Debug, PartialEq)]
pub struct TerminalCondition {
    /// The evaluable atoms, as written and parsed.
    pub condition: Vec<String>,
    pub atoms: Vec<Atom>,
    /// Effects left out (negated, malformed or not evaluable).
    pub unevaluated: Vec<String>,
}

impl TerminalCondition {
    /// Whether every atom holds in `world` (false for an empty condition: nothing to check
    /// is never a completion).
    pub fn holds(&self, world: &World, ctx: &PredContext) -> bool {
        !self.atoms.is_empty()
            && self
                .atoms
                .iter()
                .all(|a| predicates::eval(world, a, ctx).unwrap_or(false))
    }
}

/// The terminal condition of `step` in `world` (see the module docs).
pub fn terminal_condition(world: &World, ctx: &PredContext, step: &Step) -> TerminalCondition {
    let mut condition = Vec::new();
    let mut atoms = Vec::new();
    let mut unevaluated: Vec<String> = step
        .effects
        .iter()
        .filter(|e| e.trim_start().starts_with('!'))
        .cloned()
        .collect();
    for e in positive_effects(step) {
        match e.parse::<Atom>() {
            Ok(a) if predicates::eval(world, &a, ctx).is_ok() => {
                condition.push(e);
                atoms.push(a);
            }
            _ => unevaluated.push(e),
        }
    }
    TerminalCondition {
        condition,
        atoms,
        unevaluated,
    }
}

/// Run one episode of `plan` with `controller` for at most `horizon` control steps.
pub fn run_episode(
    world: &mut World,
    plan: &Plan,
    controller: &mut dyn Controller,
    horizon: u32,
    observer: &mut dyn Observer,
) -> EpisodeResult {
    let t0 = std::time::Instant::now();
    let ctx = PredContext::new(world);
    let mut warnings = Vec::new();
    // Goal atoms.
    let mut goal_atoms: Vec<(String, Option<Atom>)> = Vec::new();
    for g in plan.goal.iter().chain(plan.goal_from_scene.iter()) {
        if goal_atoms.iter().any(|(s, _)| s == g) {
            continue;
        }
        match g.parse::<Atom>() {
            Ok(a) => match predicates::eval(world, &a, &ctx) {
                Ok(_) => goal_atoms.push((g.clone(), Some(a))),
                Err(e) => {
                    warnings.push(
                        Diagnostic::new(
                            Code::SimPredicate,
                            format!("goal atom `{g}` cannot be evaluated: {}", e.0),
                        )
                        .with_note("the episode cannot succeed"),
                    );
                    goal_atoms.push((g.clone(), None));
                }
            },
            Err(e) => {
                warnings.push(Diagnostic::new(
                    Code::SimPredicate,
                    format!("goal atom `{g}` is malformed: {e}"),
                ));
                goal_atoms.push((g.clone(), None));
            }
        }
    }
    // Terminal conditions.
    let mut prims: Vec<(PrimitiveStatus, Vec<Atom>)> = plan
        .steps
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let c = terminal_condition(world, &ctx, s);
            (
                PrimitiveStatus {
                    index: k,
                    op: s.op.clone(),
                    condition: c.condition,
                    unevaluated: c.unevaluated,
                    completed: false,
                    completed_at: None,
                    first_held: None,
                    reached_at: None,
                },
                c.atoms,
            )
        })
        .collect();

    let holds_all = |world: &World, atoms: &[Atom]| {
        atoms
            .iter()
            .all(|a| predicates::eval(world, a, &ctx).unwrap_or(false))
    };
    let goal_holds = |world: &World| {
        goal_atoms.iter().all(|(_, a)| {
            a.as_ref()
                .is_some_and(|a| predicates::eval(world, a, &ctx).unwrap_or(false))
        })
    };

    let mut obs = world.observe();
    controller.reset(plan, &obs);
    observer.after_step(world);
    let mut success = !goal_atoms.is_empty() && goal_holds(world);
    let mut error = None;
    let mut pointer = 0usize;
    let mut steps = 0u32;
    let mut held = conditions_held(world, &mut prims, 0, &holds_all);
    while !success && steps < horizon && !observer.stop() {
        controller.conditions(&held);
        let decision = controller.act(&obs);
        pointer = pointer.max(decision.pointer);
        for (status, _) in prims.iter_mut().take(pointer + 1) {
            status.reached_at.get_or_insert(steps);
        }
        let executed = observer.execute(&obs, &decision);
        observer.record(&obs, &decision, &executed);
        if let Err(d) = world.step(&executed) {
            error = Some(d);
            break;
        }
        steps += 1;
        observer.after_step(world);
        obs = world.observe();
        held = conditions_held(world, &mut prims, steps, &holds_all);
        for ((status, _), &h) in prims.iter_mut().zip(&held) {
            if !status.completed && status.index <= pointer && h {
                status.completed = true;
                status.completed_at = Some(steps);
            }
        }
        success = !goal_atoms.is_empty() && goal_holds(world);
    }
    // On success, primitives whose conditions hold at the end count as completed too. The
    // episode stops the moment the goal holds (LIBERO), so the release that ends the last
    // place has no time to happen: the hand's state is not required then, only the
    // conditions on the scene (the same predicates as the goal's).
    if success {
        for (status, atoms) in prims.iter_mut() {
            let scene_atoms: Vec<Atom> = atoms
                .iter()
                .filter(|a| !a.pred.eq_ignore_ascii_case("HandEmpty"))
                .cloned()
                .collect();
            if !status.completed && !scene_atoms.is_empty() && holds_all(world, &scene_atoms) {
                status.completed = true;
                status.completed_at = Some(steps);
            }
        }
    }
    let goal = goal_atoms
        .iter()
        .map(|(s, a)| {
            (
                s.clone(),
                a.as_ref()
                    .is_some_and(|a| predicates::eval(world, a, &ctx).unwrap_or(false)),
            )
        })
        .collect();
    let n = prims.len();
    let done = prims.iter().filter(|(s, _)| s.completed).count();
    EpisodeResult {
        success,
        steps,
        pscr: if n == 0 {
            if success {
                1.0
            } else {
                0.0
            }
        } else {
            done as f64 / n as f64
        },
        primitives: prims.into_iter().map(|(s, _)| s).collect(),
        goal,
        error,
        warnings,
        wall_seconds: t0.elapsed().as_secs_f64(),
    }
}
