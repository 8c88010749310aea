//! The collector: rollouts of the current policy with sampling on, as a pure function of
//! (policy snapshot, task, seeds, prototype snapshot), so that rollouts can run anywhere
//! and in any order.
//!
//! One rollout is one episode of the real loop (`run::episode::run_episode`) with the
//! learned controller in RL mode ([`NsController::with_rl`]: the pointer sampled from its
//! masked {stay, advance} softmax, the solver from its Gaussian with a clamped log-std,
//! the gripper as decided) and an [`Observer`] that records per control step what the
//! rewards need (the pointer in force, the executed action, `ℓ(s, m)`, whether the active
//! step's terminal condition holds). Per decision the controller records the classifier
//! and solver rows, the sampled chunk and its log-probabilities.
//!
//! **Early stop**: an episode ends unsuccessfully once, for `patience` control steps, the
//! active step's condition has not newly held, the pointer has not moved and `Φ` has not
//! improved by `min_progress` metres over its best in the segment (a stuck arm costs no
//! more simulation). Without prototypes for the step, `Φ` is constant and the rule reduces
//! to "no completion and no pointer move for `patience` steps".

use super::rewards::{potential_in, smoothness, state_features, ChunkFacts};
use crate::control::Decision;
use crate::obs::{Action, Observation, ACTION_DIM};
use crate::policy::controller::{NsController, RlDecision, RlSampling, GRIPPER_DIM};
use crate::policy::Policy;
use crate::run::episode::{run_episode, terminal_condition, Observer, TerminalCondition};
use crate::run::tasks::TaskSpec;
use crate::sim::predicates::PredContext;
use crate::sim::{SimConfig, World};
use nsvla_compiler::ir::Plan;
use std::collections::BTreeMap;
use std::sync::Arc;

/// How rollouts are run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollectConfig {
    pub sampling: RlSampling,
    pub horizon: u32,
    /// Early stop after this many control steps without progress (0 disables).
    pub patience: u32,
    /// The least improvement of `Φ` (metres) that counts as progress.
    pub min_progress: f64,
}

/// One rollout: the decisions (for the update) and the chunk facts (for the rewards).
#[derive(Clone, Debug)]
pub struct Rollout {
    pub seed: u64,
    pub success: bool,
    pub steps: u32,
    pub pscr: f64,
    pub stopped_early: bool,
    pub decisions: Vec<RlDecision>,
    pub chunks: Vec<ChunkFacts>,
    /// The executed actions of each chunk, in normalised action space, `H·7` each (zeros
    /// past the executed steps), and how many steps ran.
    pub executed: Vec<Vec<f32>>,
    pub executed_steps: Vec<usize>,
    /// `ℓ` at the end of a successful episode, for the last step's prototypes.
    pub final_ell: Option<(usize, Vec<f32>)>,
    pub error: Option<String>,
    pub wall_s: f64,
}

/// Per-state facts: the pointer in force when the state was reached, whether that step's
/// condition holds and whether its scene atoms (all but `HandEmpty`) hold.
#[derive(Clone, Copy, Debug, Default)]
struct StateFacts {
    m: usize,
    holds: bool,
    scene_holds: bool,
}

struct Recorder<'a> {
    plan: &'a Plan,
    protos: &'a BTreeMap<usize, Vec<Vec<f32>>>,
    patience: u32,
    min_progress: f64,
    conds: Vec<TerminalCondition>,
    ctx: Option<PredContext>,
    /// Per control step: the pointer, `ℓ(obs, m)`, `ℓ(obs, previous m)` when it moved, the
    /// executed action and the gripper command the step asks for.
    pointer: Vec<usize>,
    ell: Vec<Vec<f32>>,
    ell_left: Vec<Option<Vec<f32>>>,
    executed: Vec<Action>,
    wanted_grip: Vec<Option<f32>>,
    /// Per state (0 = before the first step).
    states: Vec<StateFacts>,
    first_hold: Vec<Option<usize>>,
    // Early-stop tracking.
    best_phi: f64,
    idle: u32,
}

impl Recorder<'_> {
    fn m_now(&self) -> usize {
        self.pointer.last().copied().unwrap_or(0)
    }
    /// The gripper command step `m` asks for at `obs`: close near the object of a step that
    /// ends holding it, open once a step that ends with the hand empty has its scene atoms.
    fn wanted(&self, obs: &Observation, m: usize, scene_holds: bool) -> Option<f32> {
        let cond = self.conds.get(m)?;
        for a in &cond.atoms {
            if a.pred.eq_ignore_ascii_case("Holding") {
                let near = a
                    .args
                    .first()
                    .and_then(|x| obs.object(x))
                    .map(|o| o.rel_pos.iter().map(|v| v * v).sum::<f32>().sqrt() < 0.06)
                    .unwrap_or(false);
                return near.then_some(1.0);
            }
        }
        let ends_empty = cond
            .atoms
            .iter()
            .any(|a| a.pred.eq_ignore_ascii_case("HandEmpty"));
        (ends_empty && scene_holds).then_some(-1.0)
    }
}

impl Observer for Recorder<'_> {
    fn record(&mut self, obs: &Observation, decision: &Decision, executed: &Action) {
        let prev = self.m_now();
        let m = decision.pointer;
        let step = &self.plan.steps[m.min(self.plan.steps.len().saturating_sub(1))];
        let ell = state_features(obs, step);
        let moved = !self.pointer.is_empty() && m != prev;
        self.ell_left.push(
            moved.then(|| {
                state_features(obs, &self.plan.steps[prev.min(self.plan.steps.len() - 1)])
            }),
        );
        let scene_holds = self
            .states
            .last()
            .is_some_and(|s| s.m == m && s.scene_holds);
        self.wanted_grip.push(self.wanted(obs, m, scene_holds));
        let phi = potential_in(self.protos, m, &ell);
        if moved {
            self.best_phi = phi;
            self.idle = 0;
        } else if phi > self.best_phi + self.min_progress {
            self.best_phi = phi;
            self.idle = 0;
        } else {
            self.idle += 1;
        }
        self.pointer.push(m);
        self.ell.push(ell);
        self.executed.push(*executed);
    }

    fn after_step(&mut self, world: &World) {
        if self.ctx.is_none() {
            let ctx = PredContext::new(world);
            self.conds = self
                .plan
                .steps
                .iter()
                .map(|s| terminal_condition(world, &ctx, s))
                .collect();
            self.first_hold = vec![None; self.plan.steps.len()];
            self.ctx = Some(ctx);
        }
        let ctx = self.ctx.as_ref().expect("set above");
        let m = self.m_now();
        let (holds, scene_holds) = match self.conds.get(m) {
            Some(c) => {
                let holds = c.holds(world, ctx);
                let scene = TerminalCondition {
                    atoms: c
                        .atoms
                        .iter()
                        .filter(|a| !a.pred.eq_ignore_ascii_case("HandEmpty"))
                        .cloned()
                        .collect(),
                    condition: Vec::new(),
                    unevaluated: Vec::new(),
                };
                (holds, holds || scene.holds(world, ctx))
            }
            None => (false, false),
        };
        let s = self.states.len();
        if holds && m < self.first_hold.len() && self.first_hold[m].is_none() {
            self.first_hold[m] = Some(s);
            self.idle = 0;
        }
        self.states.push(StateFacts {
            m,
            holds,
            scene_holds,
        });
    }

    fn stop(&self) -> bool {
        self.patience > 0 && self.idle >= self.patience
    }
}

/// Runs one rollout of `task` with world seed `seed` (the sampler's seed is in `cfg`).
pub fn rollout(
    policy: &Arc<Policy>,
    task: &TaskSpec,
    plan: &Plan,
    seed: u64,
    protos: &BTreeMap<usize, Vec<Vec<f32>>>,
    cfg: &CollectConfig,
) -> Rollout {
    let t0 = std::time::Instant::now();
    let mut out = Rollout {
        seed,
        success: false,
        steps: 0,
        pscr: 0.0,
        stopped_early: false,
        decisions: Vec::new(),
        chunks: Vec::new(),
        executed: Vec::new(),
        executed_steps: Vec::new(),
        final_ell: None,
        error: None,
        wall_s: 0.0,
    };
    if plan.steps.is_empty() {
        out.error = Some("the plan has no steps".into());
        return out;
    }
    let mut world = match World::new(&task.scene, seed, SimConfig::default()) {
        Ok(w) => w,
        Err(d) => {
            out.error = Some(format!("{}: {}", d.code, d.message));
            return out;
        }
    };
    let mut ctrl = NsController::new(Arc::clone(policy)).with_rl(cfg.sampling);
    let mut rec = Recorder {
        plan,
        protos,
        patience: cfg.patience,
        min_progress: cfg.min_progress,
        conds: Vec::new(),
        ctx: None,
        pointer: Vec::new(),
        ell: Vec::new(),
        ell_left: Vec::new(),
        executed: Vec::new(),
        wanted_grip: Vec::new(),
        states: Vec::new(),
        first_hold: Vec::new(),
        best_phi: f64::NEG_INFINITY,
        idle: 0,
    };
    let r = run_episode(&mut world, plan, &mut ctrl, cfg.horizon, &mut rec);
    out.success = r.success;
    out.steps = r.steps;
    out.pscr = r.pscr;
    out.error = r.error.map(|d| format!("{}: {}", d.code, d.message));
    out.stopped_early = !r.success && r.steps < cfg.horizon && out.error.is_none();
    out.decisions = ctrl.take_rl_trace();
    // A decision whose chunk never ran (none should: every decision is followed by its
    // first action) is dropped with everything recorded for it.
    let ran = rec.executed.len();
    out.decisions.retain(|d| (d.step as usize) < ran);
    let h = policy.config.arch.horizon.max(1);
    let n = out.decisions.len();
    for j in 0..n {
        let d = &out.decisions[j];
        let start = d.step as usize;
        let end = out
            .decisions
            .get(j + 1)
            .map_or(ran, |e| e.step as usize)
            .min(ran);
        let actions = &rec.executed[start..end];
        let mut exec = policy.normalised_from_actions(actions);
        exec.resize(h * ACTION_DIM, 0.0);
        let m = d.pointer.m;
        let boundary_verified = d.pointer.boundary
            && rec
                .states
                .get(start)
                .is_some_and(|s| s.m == d.pointer.prev && s.holds);
        let sub_done = rec
            .first_hold
            .get(m)
            .copied()
            .flatten()
            .is_some_and(|s| s > start && s <= end);
        let (mut agree, mut asked) = (0f32, 0usize);
        for k in start..end {
            if let Some(w) = rec.wanted_grip[k] {
                let cmd = rec.executed[k][GRIPPER_DIM];
                agree += if cmd * w > 0.0 { 1.0 } else { -1.0 };
                asked += 1;
            }
        }
        out.chunks.push(ChunkFacts {
            m,
            boundary: d.pointer.boundary,
            boundary_verified,
            ell: rec.ell[start].clone(),
            ell_left: if d.pointer.boundary {
                rec.ell_left[start].clone()
            } else {
                None
            },
            sub_done,
            smooth: smoothness(start.checked_sub(1).map(|p| &rec.executed[p]), actions),
            grip: if asked > 0 { agree / asked as f32 } else { 0.0 },
        });
        out.executed.push(exec);
        out.executed_steps.push(end - start);
    }
    if out.success {
        if let Some(&m) = rec.pointer.last() {
            out.final_ell = Some((m, state_features(&world.observe(), &plan.steps[m])));
        }
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    out
}
