//! Training rows from demonstrations (raw, before standardisation).
//!
//! - **Solver**: every selected control step gives one row (teacher-forced pointer: the
//!   demonstration's own primitive index) with the next `H` clean expert actions as target;
//!   steps past the end repeat the last action and are masked out of the loss.
//! - **Classifier** (*segment-end window supervision*): with the pointer at step `m`, the
//!   first `w·H` control steps after segment `m` ends are `advance`, the steps of segment
//!   `m` are `stay` (all of them by default, or only its last `w·H` with
//!   `negatives = "window"`). With `pointer_corrective`, displaced `stay` copies of the
//!   `advance` rows of finished `pick` steps (see [`super::corrective`]). [`class_weights`] makes every (primitive, label) pair weigh
//!   the same in the loss.
//! - **Gripper** (with `arch.gripper_head`): per chunk step, whether the expert commands
//!   the gripper closed (above [`CLOSE_THRESHOLD`]; its "close" is +1); the regressed
//!   gripper value is then only fit where it does not (the opening it commands).

use super::augment::LayoutMotion;
use super::config::{Negatives, TrainConfig};
use super::corrective::{self, Correction};
use super::split::{block_key, StepSelection};
use crate::learn::demo::{DemoStep, Episode};
use crate::obs::{Action, Observation, ACTION_DIM};
use crate::policy::encode::Tokens;
use crate::policy::features::{Featurizer, StepFeatures, Variant};
use std::collections::BTreeMap;

/// A gripper command above this closes the gripper (the expert's "close" is +1).
pub const CLOSE_THRESHOLD: f32 = 0.75;

/// Raw (unnormalised) rows.
#[derive(Default)]
pub struct Rows {
    pub solver_x: Vec<f32>,
    pub solver_y: Vec<f32>,
    pub solver_mask: Vec<f32>,
    pub cls_x: Vec<f32>,
    /// 1 = advance, 0 = stay.
    pub cls_y: Vec<u8>,
    /// Primitive index of the pointer context (for class weights).
    pub cls_op: Vec<usize>,
    /// With a gripper head: per chunk step, 1 where the gripper is commanded closed, and
    /// the mask of the steps inside the episode.
    pub solver_close: Vec<f32>,
    pub solver_close_mask: Vec<f32>,
}

impl Rows {
    fn extend(&mut self, o: Rows) {
        self.solver_x.extend(o.solver_x);
        self.solver_y.extend(o.solver_y);
        self.solver_mask.extend(o.solver_mask);
        self.cls_x.extend(o.cls_x);
        self.cls_y.extend(o.cls_y);
        self.cls_op.extend(o.cls_op);
        self.solver_close.extend(o.solver_close);
        self.solver_close_mask.extend(o.solver_close_mask);
    }

    /// Appends the chunk target of step `t`: the next `h` actions, masked past the end
    /// (the last action repeated), with the gripper labels when `gripper_head`; chunk step
    /// `j`'s action `a` is given as `map(j, a)` (the moved scene's, the corrected one).
    fn push_chunk_target(
        &mut self,
        steps: &[DemoStep],
        t: usize,
        h: usize,
        gripper_head: bool,
        map: impl Fn(usize, Action) -> Action,
    ) {
        for j in 0..h {
            let (a, m) = match steps.get(t + j) {
                Some(n) => (n.action, 1.0),
                None => (steps[steps.len() - 1].action, 0.0),
            };
            let a = &map(j, a);
            self.solver_y.extend_from_slice(a);
            self.solver_mask
                .extend(std::iter::repeat_n(m, ACTION_DIM - 1));
            if gripper_head {
                // The regression only fits the opening; the head decides closing.
                let close = a[ACTION_DIM - 1] > CLOSE_THRESHOLD;
                self.solver_mask.push(if close { 0.0 } else { m });
                self.solver_close.push(if close { 1.0 } else { 0.0 });
                self.solver_close_mask.push(m);
            } else {
                self.solver_mask.push(m);
            }
        }
    }

    fn push_classifier(&mut self, row: Vec<f32>, advance: bool, op: usize) {
        self.cls_x.extend(row);
        self.cls_y.push(advance as u8);
        self.cls_op.push(op);
    }
}

/// First control step of each plan step's segment (`len + 1` entries, the last = T).
fn segment_starts(ep: &Episode, m: usize) -> Vec<usize> {
    let t_len = ep.steps.len();
    (0..=m)
        .map(|k| {
            if k == m {
                t_len
            } else {
                ep.steps
                    .iter()
                    .position(|s| s.primitive >= k)
                    .unwrap_or(t_len)
            }
        })
        .collect()
}

/// The rows of one episode (never augmented: the held-out rows and the tests).
pub fn episode_rows(
    f: &Featurizer,
    cfg: &TrainConfig,
    ep: &Episode,
    selection: StepSelection,
) -> Rows {
    rows_of_episode(f, cfg, ep, selection, false)
}

/// The rows of one episode; with `augment`, `cfg.augment.copies` rows per selected step
/// (see [`super::augment`]) and `cfg.corrective.copies` more solver rows per selected step
/// before its segment's first gripper change (see [`super::corrective`]).
fn rows_of_episode(
    f: &Featurizer,
    cfg: &TrainConfig,
    ep: &Episode,
    selection: StepSelection,
    augment: bool,
) -> Rows {
    let h = cfg.arch.horizon;
    let m_len = ep.plan.steps.len();
    let starts = segment_starts(ep, m_len);
    let variant = cfg.arch.variant;
    let mut rows = Rows::default();
    let key = block_key(ep);
    let copies = if augment && !cfg.augment.is_off() {
        cfg.augment.copies
    } else {
        1
    };
    let correct = augment && !cfg.corrective.is_off() && variant != Variant::Flat;
    let point = augment && !cfg.pointer_corrective.is_off() && variant.uses_pointer();
    let eligible = corrective::before_grip_change(
        &ep.steps.iter().map(|s| s.primitive).collect::<Vec<_>>(),
        &ep.steps
            .iter()
            .map(|s| s.action[ACTION_DIM - 1])
            .collect::<Vec<_>>(),
        CLOSE_THRESHOLD,
    );
    for (t, s) in ep.steps.iter().enumerate() {
        if !selection.takes(t, h, key) {
            continue;
        }
        for copy in 0..copies {
            let motion =
                LayoutMotion::draw(&cfg.augment, cfg.seed, key, t, copy, s.obs.proprio.ee_pos);
            let moved = motion.map(|m| m.observation(&s.obs));
            let obs = moved.as_ref().unwrap_or(&s.obs);
            let tokens = f.encoder.encode(obs, &ep.plan.instruction);
            let steps: Vec<StepFeatures> = if variant == Variant::Flat {
                Vec::new()
            } else {
                f.plan_steps(&ep.plan, &tokens, obs)
            };
            let p = s.primitive;
            rows.solver_x
                .extend(f.solver_row(&tokens, obs, steps.get(p), p, m_len));
            rows.push_chunk_target(&ep.steps, t, h, cfg.arch.gripper_head, |_, a| {
                motion.map_or(a, |mo| mo.action(&a))
            });
            if variant.uses_pointer() && m_len >= 2 {
                let at = WindowStep {
                    t,
                    primitive: p,
                    obs,
                    tokens: &tokens,
                    steps: &steps,
                    starts: &starts,
                };
                at.push_classifier_rows(f, cfg, &mut rows);
            }
        }
        if correct && eligible[t] {
            rows.push_corrective(f, cfg, ep, t, key);
        }
        if point && m_len >= 2 {
            rows.push_pointer_corrective(f, cfg, ep, t, key, &starts);
        }
    }
    rows
}

impl Rows {
    /// The corrective solver rows of recorded step `t` (see [`super::corrective`]).
    fn push_corrective(
        &mut self,
        f: &Featurizer,
        cfg: &TrainConfig,
        ep: &Episode,
        t: usize,
        key: u64,
    ) {
        let s = &ep.steps[t];
        let m_len = ep.plan.steps.len();
        let p = s.primitive;
        let tokens = f.encoder.encode(&s.obs, &ep.plan.instruction);
        let Some(step) = ep.plan.steps.get(p).map(|st| f.step(st, &tokens, &s.obs)) else {
            return;
        };
        let goal = corrective::goal_entity(&step, &tokens);
        let closed = s.action[ACTION_DIM - 1] > CLOSE_THRESHOLD;
        let held = corrective::held_entity(&step, &tokens, closed);
        for copy in 1..=cfg.corrective.copies {
            let c = Correction::draw(&cfg.corrective, cfg.seed, key, t, copy);
            let Some(obs) = c.observation(&s.obs, goal, held) else {
                return;
            };
            let tokens = f.encoder.encode(&obs, &ep.plan.instruction);
            let steps = f.plan_steps(&ep.plan, &tokens, &obs);
            self.solver_x
                .extend(f.solver_row(&tokens, &obs, steps.get(p), p, m_len));
            self.push_chunk_target(
                &ep.steps,
                t,
                cfg.arch.horizon,
                cfg.arch.gripper_head,
                |j, a| c.action(j, &a),
            );
        }
    }
}

impl Rows {
    /// The pointer classifier's corrective rows of recorded step `t`: for every finished
    /// step `m` of a primitive in `pointer_corrective.ops` that the recorded step gives an
    /// `advance` row (within `w·H` steps of its segment's end), displaced copies with the
    /// label `stay` (see [`super::corrective`]).
    fn push_pointer_corrective(
        &mut self,
        f: &Featurizer,
        cfg: &TrainConfig,
        ep: &Episode,
        t: usize,
        key: u64,
        starts: &[usize],
    ) {
        let pc = &cfg.pointer_corrective;
        let s = &ep.steps[t];
        let win = cfg.window * cfg.arch.horizon;
        let tokens = f.encoder.encode(&s.obs, &ep.plan.instruction);
        let steps = f.plan_steps(&ep.plan, &tokens, &s.obs);
        for m in (0..s.primitive.min(steps.len())).rev() {
            if t >= starts[m + 1] + win {
                break;
            }
            let op = steps[m].op;
            if !f.vocab.ops.get(op).is_some_and(|o| pc.ops.contains(o)) {
                continue;
            }
            let goal = corrective::goal_entity(&steps[m], &tokens);
            for copy in 1..=pc.copies {
                let c = pc.draw(cfg.seed, key, t, m, copy);
                let Some(obs) = c.observation(&s.obs, goal, None) else {
                    break;
                };
                let tokens = f.encoder.encode(&obs, &ep.plan.instruction);
                let moved = f.plan_steps(&ep.plan, &tokens, &obs);
                let row = f.classifier_row(&tokens, &obs, &moved[m], moved.get(m + 1));
                self.push_classifier(row, false, op);
            }
        }
    }
}

/// One control step seen by the segment-end window supervision.
struct WindowStep<'a> {
    t: usize,
    primitive: usize,
    obs: &'a Observation,
    tokens: &'a Tokens,
    steps: &'a [StepFeatures],
    starts: &'a [usize],
}

impl WindowStep<'_> {
    fn push_classifier_rows(&self, f: &Featurizer, cfg: &TrainConfig, rows: &mut Rows) {
        let (t, p, steps) = (self.t, self.primitive, self.steps);
        let win = cfg.window * cfg.arch.horizon;
        let row = |m: usize| f.classifier_row(self.tokens, self.obs, &steps[m], steps.get(m + 1));
        // Stay: the pointer at the active step p (which can still advance).
        if p + 1 < steps.len() {
            let in_window = t + win >= self.starts[p + 1];
            if cfg.negatives == Negatives::All || in_window {
                rows.push_classifier(row(p), false, steps[p].op);
            }
        }
        // Advance: a stale pointer at m < p within w·H steps of the end of segment m.
        for m in (0..p).rev() {
            if t >= self.starts[m + 1] + win {
                break;
            }
            rows.push_classifier(row(m), true, steps[m].op);
        }
    }
}

/// Rows of many episodes, built on `threads` threads, concatenated in episode order;
/// augmented as `cfg.augment` says when `augment` (the training rows).
pub fn build_rows(
    f: &Featurizer,
    cfg: &TrainConfig,
    eps: &[&Episode],
    selection: StepSelection,
    threads: usize,
    augment: bool,
) -> Rows {
    let threads = threads.max(1).min(eps.len().max(1));
    let chunk = eps.len().div_ceil(threads).max(1);
    let parts: Vec<Rows> = std::thread::scope(|sc| {
        let handles: Vec<_> = eps
            .chunks(chunk)
            .map(|part| {
                sc.spawn(move || {
                    let mut r = Rows::default();
                    for ep in part {
                        r.extend(rows_of_episode(f, cfg, ep, selection, augment));
                    }
                    r
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("row building does not panic"))
            .collect()
    });
    let mut out = Rows::default();
    for p in parts {
        out.extend(p);
    }
    out
}

/// Inverse-frequency weights per (primitive, label) pair, mean 1 over the rows.
pub fn class_weights(ops: &[usize], labels: &[u8]) -> Vec<f32> {
    let mut counts: BTreeMap<(usize, u8), usize> = BTreeMap::new();
    for (o, l) in ops.iter().zip(labels) {
        *counts.entry((*o, *l)).or_default() += 1;
    }
    let n = ops.len() as f64;
    let k = counts.len() as f64;
    ops.iter()
        .zip(labels)
        .map(|(o, l)| (n / (k * counts[&(*o, *l)] as f64)) as f32)
        .collect()
}
