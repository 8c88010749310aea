//! The learned-policy [`Controller`]: interprets a plan IR with the pointer classifier and
//! the chunked solver. At each decision it encodes the observation, updates the pointer
//! under the monotone mask (Eq. 5) and emits a chunk of `H` actions (Eq. 7).
//!
//! How chunks become actions is the controller's [`Execution`]: the paper's open-loop
//! chunks (`replan_every = H`, the default), receding-horizon execution (a new decision
//! every `replan_every` control steps, the rest of the chunk dropped), or ACT-style
//! temporal ensembling of every chunk that covers the current step. The pointer is updated
//! at most every `pointer_every` control steps. `with_oracle_pointer` replaces the
//! classifier by the step's terminal condition (told by the episode runner): a diagnostic
//! that splits failures between the pointer and the solver.
//!
//! Three sampling modes: the mean chunk and the argmax pointer (evaluation, the default);
//! [`NsController::with_sampling`] (Gaussian noise on every dimension, argmax pointer);
//! [`NsController::with_rl`] (the RL stage's collector: the pointer sampled from its masked
//! {stay, advance} softmax at a temperature, the solver from its Gaussian with a clamped
//! log-std and no noise on the gripper dimension, every decision recorded as an
//! [`RlDecision`] with the rows and log-probabilities the update needs).

use super::encode::Tokens;
use super::features::{StepFeatures, Variant};
use super::pointer::{PlanPointer, PointerStep};
use super::Policy;
use crate::control::{Controller, Decision};
use crate::obs::{Action, Observation, ACTION_DIM};
use nsvla_compiler::ir::Plan;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::sync::Arc;

/// How decisions become actions. A controller executes its checkpoint's `execution`
/// (the settings it was validated with, [`super::Policy::execution`]), the paper's
/// open-loop execution ([`Execution::open_loop`]) where the checkpoint names none;
/// `eval/run --replan/--ensemble/--pointer-every/--grip-close-above` override it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// A gripper command above this is executed as fully closed (+1): the expert closes
    /// with +1 only, and a regressed value short of it is a partial finger target. `None`:
    /// executed as regressed.
    pub grip_close_above: Option<f32>,
}

impl Execution {
    /// The paper's execution: one decision (pointer and chunk) every `H` steps, open loop.
    pub fn open_loop(h: usize) -> Execution {
        Execution {
            replan_every: h,
            ensemble: None,
            pointer_every: 0,
            grip_close_above: None,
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

/// How the RL stage samples decisions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RlSampling {
    pub seed: u64,
    /// Temperature of the pointer's masked {stay, advance} softmax.
    pub pointer_temperature: f32,
    /// The solver's log-std is clamped to `[log_std_min, log_std_max]` when sampling.
    pub log_std_min: f32,
    pub log_std_max: f32,
}

/// The index of the gripper in an action: executed as decided, never perturbed.
pub const GRIPPER_DIM: usize = ACTION_DIM - 1;

/// One decision sampled in RL mode, with what the update needs.
#[derive(Clone, Debug, PartialEq)]
pub struct RlDecision {
    pub step: u32,
    pub pointer: PointerStep,
    /// The standardised classifier row, when the pointer had a choice (`K(m)` has two
    /// slots); `None` otherwise (no probability to learn).
    pub cls_row: Option<Vec<f32>>,
    /// `log π^h(decision)` under the sampling temperature (0 without a choice).
    pub logp_pointer: f32,
    /// The standardised solver row.
    pub solver_row: Vec<f32>,
    /// The sampled chunk in normalised action space (before the action box clip); the
    /// gripper dimensions are the mean.
    pub sample: Vec<f32>,
    /// The clamped log-std the chunk was sampled with.
    pub log_std: Vec<f32>,
    /// `log π^l(sample)` over the non-gripper dimensions.
    pub logp_chunk: f32,
}

struct RlState {
    cfg: RlSampling,
    rng: ChaCha8Rng,
    trace: Vec<RlDecision>,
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
    rl: Option<RlState>,
    pub trace: Vec<DecisionRecord>,
    name: String,
}

impl NsController {
    pub fn new(policy: Arc<Policy>) -> Self {
        let name = policy.variant().as_str().to_string();
        let execution = policy.execution();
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
            rl: None,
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
    /// The RL stage's sampling mode (see the module docs); decisions are recorded.
    /// RL mode executes the paper's open-loop chunks whatever the checkpoint's execution:
    /// every executed action is then the sampled chunk's, as the update's
    /// log-probabilities assume.
    pub fn with_rl(mut self, cfg: RlSampling) -> Self {
        self.execution = Execution::open_loop(self.horizon());
        self.rl = Some(RlState {
            cfg,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            trace: Vec::new(),
        });
        self
    }
    /// The decisions recorded in RL mode since the last reset, taken out.
    pub fn take_rl_trace(&mut self) -> Vec<RlDecision> {
        self.rl
            .as_mut()
            .map(|r| std::mem::take(&mut r.trace))
            .unwrap_or_default()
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

    /// Updates the pointer (when due), records the decision, and returns the pointer step
    /// with (in RL mode, where the classifier had a choice) its standardised row and the
    /// log-probability of the sampled move.
    fn update_pointer(
        &mut self,
        tokens: &Tokens,
        obs: &Observation,
        steps: &[StepFeatures],
    ) -> (PointerStep, Option<Vec<f32>>, f32) {
        let policy = Arc::clone(&self.policy);
        let mut logits = None;
        let mut cls_row = None;
        let mut logp_pointer = 0f32;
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
            let row = policy.classifier_input(tokens, obs, &steps[m], steps.get(m + 1));
            match policy.logits_of_row(&row) {
                Ok(l) => {
                    logits = Some(l);
                    match &mut self.rl {
                        // Sample from the masked softmax; the pointer still moves only
                        // through `update`, fed the sampled one-hot.
                        Some(rl) => {
                            let p = advance_probability(l, rl.cfg.pointer_temperature);
                            let advance = rl.rng.random_range(0.0f32..1.0) < p;
                            logp_pointer = if advance { p.ln() } else { (1.0 - p).ln() };
                            cls_row = Some(row);
                            self.pointer
                                .update(if advance { [0.0, 1.0] } else { [1.0, 0.0] })
                        }
                        None => self.pointer.update(l),
                    }
                }
                Err(_) => self.pointer.update([1.0, 0.0]),
            }
        };
        self.trace.push(DecisionRecord {
            step: obs.step,
            pointer: pstep,
            logits,
        });
        (pstep, cls_row, logp_pointer)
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
        let (pstep, cls_row, logp_pointer) = self.update_pointer(&tokens, obs, &steps);
        let m = self.pointer.get();
        let row = policy.solver_input(&tokens, obs, steps.get(m), m, self.pointer.len());
        match policy.chunk_of_row(&row) {
            Ok((mut mean, log_std)) => {
                if let Some(rl) = &mut self.rl {
                    let (sample, ls, logp) = sample_chunk(&mean, &log_std, &rl.cfg, &mut rl.rng);
                    rl.trace.push(RlDecision {
                        step: obs.step,
                        pointer: pstep,
                        cls_row,
                        logp_pointer,
                        solver_row: row,
                        sample: sample.clone(),
                        log_std: ls,
                        logp_chunk: logp,
                    });
                    mean = sample;
                } else if let Some(rng) = &mut self.sampler {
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

/// `P(advance)` of the masked {stay, advance} softmax at `temperature`.
pub fn advance_probability(logits: [f32; 2], temperature: f32) -> f32 {
    let t = temperature.max(1e-6);
    let d = (logits[1] - logits[0]) / t;
    if !d.is_finite() {
        return if d > 0.0 { 1.0 } else { 0.0 };
    }
    // Kept away from 0 and 1 so that the recorded log-probability is finite.
    (1.0 / (1.0 + (-d).exp())).clamp(1e-6, 1.0 - 1e-6)
}

/// One standard normal draw (Box-Muller on the ChaCha stream).
pub(crate) fn standard_normal(rng: &mut ChaCha8Rng) -> f32 {
    let u1: f32 = rng.random_range(f32::EPSILON..1.0);
    let u2: f32 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f32::consts::PI * u2).cos()
}

/// Samples a chunk from `N(mean, exp(clamp(log_std))²)` with the gripper dimensions left
/// at the mean; returns the sample, the clamped log-std and the log-density of the sample
/// over the non-gripper dimensions.
fn sample_chunk(
    mean: &[f32],
    log_std: &[f32],
    cfg: &RlSampling,
    rng: &mut ChaCha8Rng,
) -> (Vec<f32>, Vec<f32>, f32) {
    let half_log_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    let mut sample = mean.to_vec();
    let mut ls = Vec::with_capacity(mean.len());
    let mut logp = 0f32;
    for (i, v) in sample.iter_mut().enumerate() {
        let l = log_std
            .get(i)
            .copied()
            .unwrap_or(0.0)
            .clamp(cfg.log_std_min, cfg.log_std_max);
        ls.push(l);
        if i % ACTION_DIM == GRIPPER_DIM {
            continue;
        }
        let z = standard_normal(rng);
        *v += l.exp() * z;
        logp += -0.5 * z * z - l - half_log_2pi;
    }
    (sample, ls, logp)
}

/// Adds Gaussian noise `exp(log_std) * z` (Box-Muller on the ChaCha stream).
pub fn sample_in_place(mean: &mut [f32], log_std: &[f32], rng: &mut ChaCha8Rng) {
    for (i, v) in mean.iter_mut().enumerate() {
        *v += log_std.get(i).copied().unwrap_or(0.0).exp() * standard_normal(rng);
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
        if let Some(rl) = &mut self.rl {
            rl.trace.clear();
        }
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
        let mut action = self.current_action();
        if let Some(th) = self.execution.grip_close_above {
            if action[GRIPPER_DIM] > th {
                action[GRIPPER_DIM] = 1.0;
            }
        }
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
        Arc::new(untrained(seed))
    }

    fn untrained(seed: u64) -> Policy {
        let arch = ArchConfig {
            horizon: 3,
            d_embed: 32,
            solver_hidden: 32,
            solver_blocks: 1,
            cls_hidden: 16,
            ..Default::default()
        };
        Policy::untrained(arch, OpVocab::new(["pick", "place_on", "open"]), seed)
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
            let exec = Execution { replan_every: replan, ensemble, pointer_every: every, grip_close_above: None };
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
    fn a_gripper_command_above_the_threshold_is_executed_fully_closed() {
        let p = policy(6);
        let plan = toy::plan();
        let snap = Execution {
            grip_close_above: Some(0.0),
            ..Execution::open_loop(3)
        };
        let mut plain = NsController::new(p.clone());
        let mut snapped = NsController::new(p).with_execution(snap);
        let obs = toy::ToyWorld::new(5).observe();
        plain.reset(&plan, &obs);
        snapped.reset(&plan, &obs);
        for t in 0..12 {
            let mut o = obs.clone();
            o.step = t;
            o.proprio.ee_pos[0] += 0.01 * t as f32;
            let (a, b) = (plain.act(&o).action, snapped.act(&o).action);
            assert_eq!(a[..GRIPPER_DIM], b[..GRIPPER_DIM]);
            let want = if a[GRIPPER_DIM] > 0.0 {
                1.0
            } else {
                a[GRIPPER_DIM]
            };
            assert_eq!(b[GRIPPER_DIM], want, "step {t}");
        }
    }

    #[test]
    fn a_checkpoint_names_the_execution_its_controller_runs_and_rl_mode_runs_open_loop() {
        let base = policy(8);
        let ensembled = Execution {
            replan_every: 1,
            ensemble: Some(0.1),
            ..Execution::open_loop(3)
        };
        let mut with = untrained(8);
        with.config.execution = Some(ensembled.clone());
        let with = Arc::new(with);
        let plan = toy::plan();
        let obs = toy::ToyWorld::new(2).observe();
        let run = |mut c: NsController| -> Vec<Action> {
            c.reset(&plan, &obs);
            (0..9)
                .map(|t| {
                    let mut o = obs.clone();
                    o.step = t;
                    o.proprio.ee_pos[1] += 0.02 * t as f32;
                    c.act(&o).action
                })
                .collect()
        };
        assert_eq!(with.execution(), ensembled);
        assert_eq!(base.execution(), Execution::open_loop(3));
        let default = run(NsController::new(with.clone()));
        let explicit = run(NsController::new(base.clone()).with_execution(ensembled));
        let open = run(NsController::new(base.clone()));
        assert_eq!(
            default, explicit,
            "the checkpoint's execution is the default"
        );
        assert_ne!(default, open, "ensembling changes the executed actions");
        let rl = RlSampling {
            seed: 3,
            pointer_temperature: 1.0,
            log_std_min: -20.0,
            log_std_max: -19.0,
        };
        let rl_with = run(NsController::new(with).with_rl(rl));
        let rl_base = run(NsController::new(base).with_rl(rl));
        assert_eq!(rl_with, rl_base, "RL mode executes open-loop chunks");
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

    #[test]
    fn rl_mode_samples_the_pointer_and_the_solver_but_not_the_gripper() {
        let p = policy(2);
        let cfg = RlSampling {
            seed: 9,
            pointer_temperature: 1.0,
            log_std_min: -2.0,
            log_std_max: -1.0,
        };
        let run = || {
            let mut c = NsController::new(p.clone()).with_rl(cfg);
            let _ = toy::rollout(&mut c, 5, 24);
            c.take_rl_trace()
        };
        let trace = run();
        assert_eq!(trace, run(), "seeded");
        assert!(!trace.is_empty());
        for d in &trace {
            let (mean, log_std) = p.chunk_of_row(&d.solver_row).unwrap();
            let mut logp = 0f32;
            for (i, (s, m)) in d.sample.iter().zip(&mean).enumerate() {
                let l = log_std[i].clamp(-2.0, -1.0);
                assert_eq!(d.log_std[i], l);
                if i % ACTION_DIM == GRIPPER_DIM {
                    assert_eq!(s, m, "the gripper is executed as decided");
                } else {
                    let z = (s - m) / l.exp();
                    logp += -0.5 * z * z - l - 0.5 * (2.0 * std::f32::consts::PI).ln();
                }
            }
            assert!((logp - d.logp_chunk).abs() < 1e-2 * logp.abs().max(1.0));
            match &d.cls_row {
                Some(row) => {
                    let pa = advance_probability(p.logits_of_row(row).unwrap(), 1.0);
                    let want = if d.pointer.boundary {
                        pa.ln()
                    } else {
                        (1.0 - pa).ln()
                    };
                    assert!((want - d.logp_pointer).abs() < 1e-4);
                }
                None => assert_eq!(d.logp_pointer, 0.0),
            }
        }
        assert!(trace.iter().any(|d| d.cls_row.is_some()));
    }
}
