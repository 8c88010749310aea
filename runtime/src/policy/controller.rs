//! The learned-policy [`Controller`]: interprets a plan IR with the pointer classifier and
//! the chunked solver. At each decision it encodes the observation, updates the pointer
//! under the monotone mask (Eq. 5) and emits a chunk of `H` actions (Eq. 7).
//!
//! How chunks become actions is the controller's [`Execution`]: the paper's open-loop
//! chunks (`replan_every = H`), receding-horizon execution (a new decision every
//! `replan_every` control steps, the rest of the chunk dropped), or ACT-style temporal
//! ensembling of every chunk that covers the current step. The pointer is updated at most
//! every `pointer_every` control steps. `with_oracle_pointer` replaces the classifier by
//! the step's terminal condition (told by the episode runner): a diagnostic that splits
//! failures between the pointer and the solver.

use super::encode::Tokens;
use super::features::{StepFeatures, Variant};
use super::pointer::{PlanPointer, PointerStep};
use super::Policy;
use crate::control::{Controller, Decision};
use crate::obs::{Action, Observation, ACTION_DIM};
use nsvla_compiler::ir::Plan;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::collections::VecDeque;
use std::sync::Arc;

/// How decisions become actions. The default of a controller is the paper's open-loop
/// execution ([`Execution::open_loop`]); `eval --replan/--ensemble/--pointer-every` try
/// the others on a trained checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Execution {
    /// Control steps executed from each chunk before the next decision (clamped to
    /// `1..=H`; `H` = the paper's open-loop chunks).
    pub replan_every: usize,
    /// Temporal ensembling (ACT): the action of a step is the mean of every chunk's action
    /// for it, the `i`-th oldest chunk weighted `exp(-ensemble · i)`; `None`: the newest
    /// chunk only.
    pub ensemble: Option<f32>,
    /// Control steps between pointer updates (0: at every decision).
    pub pointer_every: usize,
}

impl Execution {
    /// The paper's execution: one decision (pointer and chunk) every `H` steps, open loop.
    pub fn open_loop(h: usize) -> Execution {
        Execution {
            replan_every: h,
            ensemble: None,
            pointer_every: 0,
        }
    }
}

/// Which signal moves the pointer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointerSource {
    /// The classifier g_φ (the policy).
    Classifier,
    /// The active step's terminal condition, evaluated in the simulator (a diagnostic).
    Oracle,
}

/// One decision, for traces and reward shaping.
#[derive(Clone, Debug, PartialEq)]
pub struct DecisionRecord {
    pub step: u32,
    pub pointer: PointerStep,
    /// The `[stay, advance]` logits, when the classifier ran.
    pub logits: Option<[f32; 2]>,
}

pub struct NsController {
    policy: Arc<Policy>,
    plan: Option<Plan>,
    pointer: PlanPointer,
    execution: Execution,
    source: PointerSource,
    /// Control steps since the episode started.
    t: usize,
    /// Chunks still covering future steps: (first control step, actions), oldest first.
    chunks: VecDeque<(usize, Vec<Action>)>,
    /// Control step of the last decision and of the last pointer update.
    last_decision: Option<usize>,
    last_pointer: Option<usize>,
    /// Whether each plan step's terminal condition holds (oracle pointer only).
    held: Vec<bool>,
    /// Sample chunks from the Gaussian (for RL) instead of taking the mean.
    sampler: Option<ChaCha8Rng>,
    pub trace: Vec<DecisionRecord>,
    name: String,
}

impl NsController {
    pub fn new(policy: Arc<Policy>) -> Self {
        let name = policy.variant().as_str().to_string();
        let execution = Execution::open_loop(policy.config.arch.horizon.max(1));
        NsController {
            policy,
            plan: None,
            pointer: PlanPointer::new(0),
            execution,
            source: PointerSource::Classifier,
            t: 0,
            chunks: VecDeque::new(),
            last_decision: None,
            last_pointer: None,
            held: Vec::new(),
            sampler: None,
            trace: Vec::new(),
            name,
        }
    }
    /// Sample chunks with this seed instead of executing the mean.
    pub fn with_sampling(mut self, seed: u64) -> Self {
        self.sampler = Some(ChaCha8Rng::seed_from_u64(seed));
        self
    }
    /// Execute with `execution` instead of the checkpoint's.
    pub fn with_execution(mut self, execution: Execution) -> Self {
        self.execution = execution;
        self
    }
    /// Advance the pointer on the terminal conditions instead of the classifier.
    pub fn with_oracle_pointer(mut self) -> Self {
        self.source = PointerSource::Oracle;
        self
    }
    pub fn pointer(&self) -> usize {
        self.pointer.get()
    }

    fn horizon(&self) -> usize {
        self.policy.config.arch.horizon.max(1)
    }

    /// Whether a decision is due at this control step.
    fn decision_due(&self) -> bool {
        let every = self.execution.replan_every.clamp(1, self.horizon());
        self.last_decision.is_none_or(|d| self.t >= d + every)
    }

    fn pointer_due(&self) -> bool {
        let every = self.execution.pointer_every;
        every == 0 || self.last_pointer.is_none_or(|p| self.t >= p + every)
    }

    /// Updates the pointer (when due) and returns the record of this decision.
    fn update_pointer(&mut self, tokens: &Tokens, obs: &Observation, steps: &[StepFeatures]) {
        let policy = Arc::clone(&self.policy);
        let mut logits = None;
        let due = self.pointer_due();
        if due {
            self.last_pointer = Some(self.t);
        }
        let m = self.pointer.get();
        let pstep = if !due || !policy.variant().uses_pointer() || !self.pointer.can_advance() {
            self.pointer.update([1.0, 0.0])
        } else if self.source == PointerSource::Oracle {
            let done = self.held.get(m).copied().unwrap_or(false);
            self.pointer
                .update(if done { [0.0, 1.0] } else { [1.0, 0.0] })
        } else {
            match policy.pointer_logits(tokens, obs, &steps[m], steps.get(m + 1)) {
                Ok(l) => {
                    logits = Some(l);
                    self.pointer.update(l)
                }
                Err(_) => self.pointer.update([1.0, 0.0]),
            }
        };
        self.trace.push(DecisionRecord {
            step: obs.step,
            pointer: pstep,
            logits,
        });
    }

    fn decide(&mut self, obs: &Observation) -> Vec<Action> {
        let policy = Arc::clone(&self.policy);
        let plan = self.plan.as_ref();
        let instruction = plan.map(|p| p.instruction.as_str()).unwrap_or("");
        let tokens: Tokens = policy.encoder.encode(obs, instruction);
        let f = policy.featurizer();
        let steps: Vec<StepFeatures> = match plan {
            Some(p) if policy.variant() != Variant::Flat => f.plan_steps(p, &tokens, obs),
            _ => Vec::new(),
        };
        self.update_pointer(&tokens, obs, &steps);
        let m = self.pointer.get();
        match policy.chunk_normalised(&tokens, obs, steps.get(m), m, self.pointer.len()) {
            Ok((mut mean, log_std)) => {
                if let Some(rng) = &mut self.sampler {
                    sample_in_place(&mut mean, &log_std, rng);
                }
                policy.actions_from_normalised(&mean)
            }
            // A failed forward pass holds still (zero motion, gripper unchanged is not
            // knowable here, so keep it open) for one chunk rather than panicking.
            Err(_) => vec![[0.0; ACTION_DIM]; self.horizon()],
        }
    }

    /// The action of the current step from the chunks that cover it.
    fn current_action(&mut self) -> Action {
        let t = self.t;
        self.chunks.retain(|(start, a)| t < start + a.len());
        let Some(k) = self.execution.ensemble else {
            let (start, a) = self.chunks.back().expect("a decision was taken");
            return a[t - start];
        };
        let covering: Vec<&Action> = self.chunks.iter().map(|(start, a)| &a[t - start]).collect();
        let w: Vec<f32> = (0..covering.len()).map(|i| (-k * i as f32).exp()).collect();
        let total: f32 = w.iter().sum();
        let mut out = [0f32; ACTION_DIM];
        for (a, wi) in covering.iter().zip(&w) {
            for (o, v) in out.iter_mut().zip(a.iter()) {
                *o += wi * v / total;
            }
        }
        out
    }
}

/// Adds Gaussian noise `exp(log_std) * z` (Box-Muller on the ChaCha stream).
pub fn sample_in_place(mean: &mut [f32], log_std: &[f32], rng: &mut ChaCha8Rng) {
    use rand::Rng;
    for (i, v) in mean.iter_mut().enumerate() {
        let u1: f32 = rng.random_range(f32::EPSILON..1.0);
        let u2: f32 = rng.random_range(0.0..1.0);
        let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f32::consts::PI * u2).cos();
        *v += log_std.get(i).copied().unwrap_or(0.0).exp() * z;
    }
}

impl Controller for NsController {
    fn reset(&mut self, plan: &Plan, _obs: &Observation) {
        self.plan = Some(plan.clone());
        let len = if self.policy.variant() == Variant::Flat {
            0
        } else {
            plan.steps.len()
        };
        self.pointer = PlanPointer::new(len);
        self.t = 0;
        self.chunks.clear();
        self.last_decision = None;
        self.last_pointer = None;
        self.held.clear();
        self.trace.clear();
    }
    fn act(&mut self, obs: &Observation) -> Decision {
        if self.decision_due() {
            let chunk = self.decide(obs);
            self.last_decision = Some(self.t);
            if self.execution.ensemble.is_none() {
                self.chunks.clear();
            }
            self.chunks.push_back((self.t, chunk));
        }
        let action = self.current_action();
        self.t += 1;
        Decision {
            action,
            pointer: self.pointer.get(),
        }
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn conditions(&mut self, held: &[bool]) {
        self.held.clear();
        self.held.extend_from_slice(held);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obs::{ObjectObs, Proprio};
    use crate::policy::features::{ArchConfig, OpVocab};
    use crate::policy::toy;
    use proptest::prelude::*;

    fn policy(seed: u64) -> Arc<Policy> {
        let arch = ArchConfig {
            horizon: 3,
            d_embed: 32,
            solver_hidden: 32,
            solver_blocks: 1,
            cls_hidden: 16,
            ..Default::default()
        };
        Arc::new(Policy::untrained(
            arch,
            OpVocab::new(["pick", "place_on", "open"]),
            seed,
        ))
    }

    fn obs_from(vals: &[f32], step: u32) -> Observation {
        let v = |i: usize| vals[i % vals.len()];
        let o = |name: &str, cat: &str, k: usize| ObjectObs {
            name: name.into(),
            category: cat.into(),
            pos: [v(k), v(k + 1), v(k + 2)],
            rel_pos: [v(k + 3), v(k + 4), v(k + 5)],
            quat: [0.0, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        Observation {
            step,
            proprio: Proprio {
                ee_pos: [v(0), v(1), v(2)],
                gripper: v(3),
                ..Default::default()
            },
            objects: vec![
                o("cube_1", "cube", 1),
                o("plate_1", "plate", 7),
                o("bowl_1", "bowl", 13),
            ],
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        /// Proposition 1 through the real classifier and controller: on any observation
        /// stream the pointer is monotone, moves at most one slot per decision, only at
        /// decision steps, and yields at most M segments.
        #[test]
        fn prop1_learned_pointer_is_monotone(seed in 0u64..1000, vals in prop::collection::vec(-3.0f32..3.0, 19..40), steps in 1usize..60) {
            let mut plan = toy::plan();
            plan.steps.push(plan.steps[0].clone());
            plan.steps.push(plan.steps[1].clone());
            let mut c = NsController::new(policy(seed));
            c.reset(&plan, &obs_from(&vals, 0));
            let mut prev = 0;
            let mut segments = 1;
            for t in 0..steps {
                let mut shifted = vals.clone();
                shifted.rotate_left(t % vals.len());
                let d = c.act(&obs_from(&shifted, t as u32));
                prop_assert!(d.pointer >= prev && d.pointer - prev <= 1);
                if d.pointer != prev {
                    prop_assert_eq!(t % 3, 0, "moves only at a decision");
                    segments += 1;
                }
                prev = d.pointer;
            }
            prop_assert!(segments <= plan.steps.len());
            prop_assert!(c.trace.iter().all(|r| r.pointer.boundary == (r.pointer.m != r.pointer.prev)));
        }

        /// Proposition 2: with M = 1 the pointer never moves, the symbolic stream is
        /// constant, and the actions are exactly those of the bare solver conditioned on
        /// that one primitive (the controller's trajectory distribution is recovered).
        #[test]
        fn prop2_single_step_plan_is_the_bare_solver(seed in 0u64..1000, vals in prop::collection::vec(-3.0f32..3.0, 19..40), steps in 1usize..30) {
            let mut plan = toy::plan();
            plan.steps.truncate(1);
            let p = policy(seed);
            let mut c = NsController::new(p.clone());
            c.reset(&plan, &obs_from(&vals, 0));
            let f = p.featurizer();
            let mut expected: VecDeque<Action> = VecDeque::new();
            let mut symbolic = None;
            for t in 0..steps {
                let mut shifted = vals.clone();
                shifted.rotate_left(t % vals.len());
                let obs = obs_from(&shifted, t as u32);
                if expected.is_empty() {
                    let tokens = p.encoder.encode(&obs, &plan.instruction);
                    let step = f.step(&plan.steps[0], &tokens, &obs);
                    let sym = (step.op, step.arg_symbols.clone());
                    if let Some(s) = &symbolic { prop_assert_eq!(s, &sym); }
                    symbolic = Some(sym);
                    let (mean, _) = p.chunk_normalised(&tokens, &obs, Some(&step), 0, 1).unwrap();
                    expected.extend(p.actions_from_normalised(&mean));
                }
                let d = c.act(&obs);
                prop_assert_eq!(d.pointer, 0);
                prop_assert_eq!(d.action, expected.pop_front().unwrap());
            }
            prop_assert!(c.trace.iter().all(|r| !r.pointer.boundary && r.logits.is_none()));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

        /// Receding-horizon and ensembled execution keep Proposition 1: the pointer moves
        /// at most one slot, only at pointer updates, never back.
        #[test]
        fn closed_loop_execution_keeps_the_pointer_monotone(seed in 0u64..1000, replan in 1usize..4, ensemble in prop::option::of(0.0f32..1.0), every in 0usize..7, vals in prop::collection::vec(-3.0f32..3.0, 19..40)) {
            let mut plan = toy::plan();
            plan.steps.push(plan.steps[0].clone());
            let exec = Execution { replan_every: replan, ensemble, pointer_every: every };
            let mut c = NsController::new(policy(seed)).with_execution(exec);
            c.reset(&plan, &obs_from(&vals, 0));
            let mut prev = 0;
            for t in 0..40 {
                let mut shifted = vals.clone();
                shifted.rotate_left(t % vals.len());
                let d = c.act(&obs_from(&shifted, t as u32));
                prop_assert!(d.pointer >= prev && d.pointer - prev <= 1);
                prop_assert!(d.action.iter().all(|a| a.is_finite() && a.abs() <= 1.0));
                prev = d.pointer;
            }
            prop_assert!(c.trace.windows(2).all(|w| w[1].step > w[0].step));
        }
    }

    #[test]
    fn the_oracle_pointer_advances_exactly_when_the_condition_holds() {
        let plan = toy::plan();
        let p = policy(4);
        let mut c = NsController::new(p).with_oracle_pointer();
        let obs = toy::ToyWorld::new(5).observe();
        c.reset(&plan, &obs);
        for t in 0..9 {
            c.conditions(&[t >= 4, false]);
            let d = c.act(&obs);
            // Decisions at 0, 3, 6: the condition holds from 4 on, so the pointer moves at 6.
            assert_eq!(d.pointer, usize::from(t >= 6), "step {t}");
        }
    }

    #[test]
    fn sampling_is_seeded() {
        let p = policy(1);
        let run = |seed| {
            let mut c = NsController::new(p.clone()).with_sampling(seed);
            let _ = toy::rollout(&mut c, 5, 12);
            let mut c = NsController::new(p.clone()).with_sampling(seed);
            let obs = toy::ToyWorld::new(5).observe();
            c.reset(&toy::plan(), &obs);
            c.act(&obs).action
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        let mut mean = NsController::new(p.clone());
        let obs = toy::ToyWorld::new(5).observe();
        mean.reset(&toy::plan(), &obs);
        assert_ne!(mean.act(&obs).action, run(3));
    }
}
