//! The RL stage's rewards (Eq. rewards of the paper), with the boundary loophole closed,
//! and the prototype potentials behind the progress term.
//!
//! - **High level**: `R^h = r_task + λ_seg Σ_t b_t·ok_t`, where `ok_t` says that the step the
//!   pointer left had its terminal condition (the compiler's effects, evaluated in the
//!   simulator, `run::episode::terminal_condition`) holding at the decision. The paper's
//!   `Σ b_t` pays for advancing whatever the world looks like, so a pointer that advances
//!   at once collects `λ_seg (M-1)`: free reward. A step with no evaluable condition never
//!   pays a boundary.
//! - **Low level**, per chunk `t`: `r^l_t = r_task·1[t last] + λ_prog (γ Φ_{t+1} − Φ_t) +
//!   λ_sub r_sub + λ_sm r_sm + λ_gr r_gr`. The terminal success is the unshaped reward the
//!   shaping argument of Proposition 3 is about; `r_sub` is 1 in the chunk where the active
//!   step's condition first holds; `r_sm` is minus the mean L1 change between consecutive
//!   executed actions (continuous dimensions); `r_gr` in [-1, 1] is the agreement of the
//!   gripper command with what the active step needs where that is clear (close near the
//!   object of a step that ends `Holding(x)`, open once the scene atoms of a step that ends
//!   `HandEmpty()` hold).
//! - **Potential**: `Φ(s, m) = −min_c ‖ℓ(s, m) − μ_{task,m,c}‖₂` over the prototypes of plan
//!   step `m` of the task, `ℓ` the state feature vector of [`state_features`] (hand to the
//!   step's object, object to its target, gripper opening, the object's first joint), `Φ = 0`
//!   at the terminal state (absorbing) and where a step has no prototype yet. The state is
//!   the segment-augmented `(s_t, m_t)`: from the solver's side the pointer is part of the
//!   environment. Prototypes are **segment ends**: the state where a step's condition held
//!   when the pointer left it (or where the episode succeeded). The paper's Algorithm 1
//!   stores the mean of a segment's latents, which is the middle of the motion, not its goal,
//!   so the distance to it does not measure progress. Buffers are seeded from the
//!   demonstrations, refreshed from successful segments of rollouts between iterations
//!   (never within one: a potential that changes inside an episode is no longer a potential),
//!   FIFO-bounded, and are data, not parameters (stop-gradient by construction).
//!
//! Potential-based shaping leaves the ranking of policies unchanged (Ng et al. 1999); the
//! property test below checks it on random small MDPs with this module's [`shaping`].

use crate::obs::{Action, Observation, ACTION_DIM};
use nsvla_compiler::ir::Step;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};

/// The reward weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    pub gamma: f64,
    pub lambda_seg: f64,
    pub lambda_prog: f64,
    pub lambda_sub: f64,
    pub lambda_sm: f64,
    pub lambda_gr: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            gamma: 0.99,
            lambda_seg: 0.5,
            lambda_prog: 2.0,
            lambda_sub: 0.5,
            lambda_sm: 0.05,
            lambda_gr: 0.05,
        }
    }
}

/// What the collector records per decision (chunk) for the rewards.
#[derive(Clone, Debug, PartialEq)]
pub struct ChunkFacts {
    /// The pointer after the decision, and whether it moved.
    pub m: usize,
    pub boundary: bool,
    /// The step the pointer left had its terminal condition holding at the decision.
    pub boundary_verified: bool,
    /// `ℓ(s_t, m_t)` at the decision's observation.
    pub ell: Vec<f32>,
    /// `ℓ(s_t, m_{t-1})` when the pointer moved (a segment end, for the prototypes).
    pub ell_left: Option<Vec<f32>>,
    /// The active step's condition first held during this chunk.
    pub sub_done: bool,
    /// Mean L1 change between consecutive executed actions (continuous dimensions).
    pub smooth: f32,
    /// Gripper agreement in [-1, 1] (0 where nothing is asked of the gripper).
    pub grip: f32,
}

/// The rewards of one rollout.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Scored {
    pub r_high: f64,
    pub r_task: f64,
    pub boundaries_paid: usize,
    pub boundaries_unpaid: usize,
    /// `r^l_t` per chunk and its discounted reward-to-go.
    pub r_low: Vec<f64>,
    pub low_return: Vec<f64>,
    /// Sums of each weighted term over the rollout.
    pub prog: f64,
    pub sub: f64,
    pub sm: f64,
    pub gr: f64,
}

/// The potential-based shaping increment `γ Φ(s') − Φ(s)`.
pub fn shaping(gamma: f64, phi: f64, phi_next: f64) -> f64 {
    gamma * phi_next - phi
}

/// Discounted reward-to-go `G_t = Σ_{k≥t} γ^{k−t} r_k`.
pub fn rewards_to_go(r: &[f64], gamma: f64) -> Vec<f64> {
    let mut out = vec![0.0; r.len()];
    let mut acc = 0.0;
    for t in (0..r.len()).rev() {
        acc = r[t] + gamma * acc;
        out[t] = acc;
    }
    out
}

/// Scores a rollout. `phi[t]` is `Φ(s_t, m_t)` at chunk `t`'s decision; the state after the
/// last chunk is terminal (`Φ = 0`).
pub fn score(cfg: &RewardConfig, success: bool, chunks: &[ChunkFacts], phi: &[f64]) -> Scored {
    let r_task = if success { 1.0 } else { 0.0 };
    let paid = chunks
        .iter()
        .filter(|c| c.boundary && c.boundary_verified)
        .count();
    let unpaid = chunks
        .iter()
        .filter(|c| c.boundary && !c.boundary_verified)
        .count();
    let mut s = Scored {
        r_high: r_task + cfg.lambda_seg * paid as f64,
        r_task,
        boundaries_paid: paid,
        boundaries_unpaid: unpaid,
        ..Scored::default()
    };
    let n = chunks.len();
    for (t, c) in chunks.iter().enumerate() {
        let phi_next = if t + 1 < n { phi[t + 1] } else { 0.0 };
        let prog = cfg.lambda_prog * shaping(cfg.gamma, phi[t], phi_next);
        let sub = cfg.lambda_sub * if c.sub_done { 1.0 } else { 0.0 };
        let sm = -cfg.lambda_sm * c.smooth as f64;
        let gr = cfg.lambda_gr * c.grip as f64;
        let task = if t + 1 == n { r_task } else { 0.0 };
        s.prog += prog;
        s.sub += sub;
        s.sm += sm;
        s.gr += gr;
        s.r_low.push(task + prog + sub + sm + gr);
    }
    s.low_return = rewards_to_go(&s.r_low, cfg.gamma);
    s
}

/// Width of [`state_features`].
pub const FEATURE_DIM: usize = 8;

/// The object of a step's argument in `obs`: the entity of that name, else the longest
/// entity name the argument starts with (a region `wooden_cabinet_1_top_region`).
fn resolve<'a>(obs: &'a Observation, arg: &str) -> Option<&'a crate::obs::ObjectObs> {
    obs.object(arg).or_else(|| {
        obs.objects
            .iter()
            .filter(|o| arg.starts_with(&o.name))
            .max_by_key(|o| o.name.len())
    })
}

/// `ℓ(s, step)`: the hand relative to the step's first object (3), the second argument
/// relative to the first (3; zeros without one), the gripper opening (1) and the first
/// joint value of the first argument that has joints (1; drawers, doors, knobs). Metres.
pub fn state_features(obs: &Observation, step: &Step) -> Vec<f32> {
    let args: Vec<&crate::obs::ObjectObs> = step
        .args
        .values()
        .filter_map(|v| v.as_str())
        .filter_map(|a| resolve(obs, a))
        .collect();
    let ee = obs.proprio.ee_pos;
    let mut f = vec![0f32; FEATURE_DIM];
    if let Some(a) = args.first() {
        for i in 0..3 {
            f[i] = ee[i] - a.pos[i];
        }
        if let Some(b) = args.get(1) {
            for i in 0..3 {
                f[3 + i] = b.pos[i] - a.pos[i];
            }
        }
    }
    f[6] = obs.proprio.gripper;
    f[7] = args
        .iter()
        .find_map(|a| a.joints.first().copied())
        .unwrap_or(0.0);
    for v in &mut f {
        if !v.is_finite() {
            *v = 0.0;
        }
    }
    f
}

/// Mean L1 change between consecutive actions over the continuous dimensions; `prev` is
/// the action executed before the first one, if any.
pub fn smoothness(prev: Option<&Action>, actions: &[Action]) -> f32 {
    let mut sum = 0f32;
    let mut n = 0usize;
    let mut last = prev;
    for a in actions {
        if let Some(p) = last {
            sum += (0..ACTION_DIM - 1)
                .map(|i| (a[i] - p[i]).abs())
                .sum::<f32>()
                / (ACTION_DIM - 1) as f32;
            n += 1;
        }
        last = Some(a);
    }
    if n == 0 {
        0.0
    } else {
        sum / n as f32
    }
}

/// Per (task, plan step) FIFO buffers of segment-end features.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Prototypes {
    pub cap: usize,
    /// Keyed `(task key, step index)`.
    pub buffers: BTreeMap<(String, usize), VecDeque<Vec<f32>>>,
}

impl Prototypes {
    pub fn new(cap: usize) -> Self {
        Prototypes {
            cap: cap.max(1),
            buffers: BTreeMap::new(),
        }
    }
    /// Adds a segment end (the oldest one leaves a full buffer).
    pub fn push(&mut self, task: &str, m: usize, ell: Vec<f32>) {
        let b = self.buffers.entry((task.to_string(), m)).or_default();
        b.push_back(ell);
        while b.len() > self.cap {
            b.pop_front();
        }
    }
    /// `Φ(ℓ, m) = −min_c ‖ℓ − μ_c‖₂`, 0 without prototypes.
    pub fn potential(&self, task: &str, m: usize, ell: &[f32]) -> f64 {
        self.buffers
            .get(&(task.to_string(), m))
            .map_or(0.0, |b| nearest_potential(b.iter(), ell))
    }
    /// The buffers of one task, by step, as plain vectors (a snapshot for a rollout).
    pub fn of_task(&self, task: &str) -> BTreeMap<usize, Vec<Vec<f32>>> {
        self.buffers
            .iter()
            .filter(|((t, _), _)| t == task)
            .map(|((_, m), b)| (*m, b.iter().cloned().collect()))
            .collect()
    }
    pub fn len(&self) -> usize {
        self.buffers.values().map(|b| b.len()).sum()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// `Φ` over a task's snapshot (the same rule as [`Prototypes::potential`]).
pub fn potential_in(snapshot: &BTreeMap<usize, Vec<Vec<f32>>>, m: usize, ell: &[f32]) -> f64 {
    snapshot
        .get(&m)
        .map_or(0.0, |b| nearest_potential(b.iter(), ell))
}

/// `−min_c ‖ℓ − μ_c‖₂` (0 for no prototype).
fn nearest_potential<'a>(protos: impl Iterator<Item = &'a Vec<f32>>, ell: &[f32]) -> f64 {
    protos
        .map(|p| {
            p.iter()
                .zip(ell)
                .map(|(a, b)| ((a - b) as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .min_by(|a, b| a.total_cmp(b))
        .map_or(0.0, |d| -d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A finite-horizon MDP: `p[s][a]` is the next-state distribution, `r[s][a]` the reward,
    /// `horizon` decisions; states after the last decision are terminal.
    struct Mdp {
        p: Vec<Vec<Vec<f64>>>,
        r: Vec<Vec<f64>>,
        start: Vec<f64>,
        horizon: usize,
    }

    /// Expected discounted return of the deterministic time-dependent policy `pi[t][s]`,
    /// with the reward of a transition `(t, s, a, s')` given by `reward`.
    fn value(
        mdp: &Mdp,
        pi: &[Vec<usize>],
        gamma: f64,
        reward: &dyn Fn(usize, usize, usize, usize) -> f64,
    ) -> f64 {
        let n = mdp.start.len();
        let mut dist = mdp.start.clone();
        let mut total = 0.0;
        for t in 0..mdp.horizon {
            let mut next = vec![0.0; n];
            for s in 0..n {
                let a = pi[t][s];
                for (s2, &q) in mdp.p[s][a].iter().enumerate() {
                    total += gamma.powi(t as i32) * dist[s] * q * reward(t, s, a, s2);
                    next[s2] += dist[s] * q;
                }
            }
            dist = next;
        }
        total
    }

    fn policies(states: usize, actions: usize, horizon: usize) -> Vec<Vec<Vec<usize>>> {
        let cells = states * horizon;
        let count = actions.pow(cells as u32);
        (0..count)
            .map(|mut code| {
                (0..horizon)
                    .map(|_| {
                        (0..states)
                            .map(|_| {
                                let a = code % actions;
                                code /= actions;
                                a
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect()
    }

    fn mdp_from(vals: &[f64], states: usize, actions: usize, horizon: usize) -> Mdp {
        let mut it = vals.iter().cycle().copied();
        let mut p = vec![vec![vec![0.0; states]; actions]; states];
        let mut r = vec![vec![0.0; actions]; states];
        for s in 0..states {
            for a in 0..actions {
                let w: Vec<f64> = (0..states).map(|_| it.next().unwrap() + 0.05).collect();
                let z: f64 = w.iter().sum();
                for s2 in 0..states {
                    p[s][a][s2] = w[s2] / z;
                }
                r[s][a] = it.next().unwrap() * 2.0 - 1.0;
            }
        }
        let w: Vec<f64> = (0..states).map(|_| it.next().unwrap() + 0.05).collect();
        let z: f64 = w.iter().sum();
        Mdp {
            p,
            r,
            start: w.iter().map(|x| x / z).collect(),
            horizon,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        /// Potential-based shaping (Ng, Harada & Russell 1999) with Φ = 0 at the terminal
        /// states shifts every policy's return by the same constant −E[Φ(s_0)], so the
        /// ranking of all deterministic policies of a random MDP is unchanged.
        #[test]
        fn the_potential_term_leaves_the_ranking_of_policies_unchanged(
            vals in prop::collection::vec(0.0f64..1.0, 40..80),
            phi in prop::collection::vec(-3.0f64..3.0, 3),
            gamma in 0.5f64..1.0,
            lambda in 0.1f64..5.0,
        ) {
            let (states, actions, horizon) = (3, 2, 3);
            let mdp = mdp_from(&vals, states, actions, horizon);
            let pot = |t: usize, s: usize| if t >= mdp.horizon { 0.0 } else { phi[s] };
            let base = |_t: usize, s: usize, a: usize, _s2: usize| mdp.r[s][a];
            let shaped = |t: usize, s: usize, a: usize, s2: usize| {
                mdp.r[s][a] + lambda * shaping(gamma, pot(t, s), pot(t + 1, s2))
            };
            let shift = -lambda * mdp.start.iter().zip(&phi).map(|(p, f)| p * f).sum::<f64>();
            let all = policies(states, actions, horizon);
            let j: Vec<f64> = all.iter().map(|pi| value(&mdp, pi, gamma, &base)).collect();
            let js: Vec<f64> = all.iter().map(|pi| value(&mdp, pi, gamma, &shaped)).collect();
            for (a, b) in j.iter().zip(&js) {
                prop_assert!((b - a - shift).abs() < 1e-9, "{b} - {a} != {shift}");
            }
            for x in 0..all.len() {
                for y in 0..all.len() {
                    if j[x] > j[y] + 1e-9 {
                        prop_assert!(js[x] > js[y]);
                    }
                }
            }
        }
    }

    /// The same check does catch a shaping term that depends on the action: the test above
    /// is not vacuous.
    #[test]
    fn an_action_dependent_bonus_does_change_the_ranking() {
        let vals: Vec<f64> = (0..60).map(|i| ((i * 37) % 17) as f64 / 17.0).collect();
        let mdp = mdp_from(&vals, 3, 2, 3);
        let base = |_t: usize, s: usize, a: usize, _s2: usize| mdp.r[s][a];
        let biased = |_t: usize, s: usize, a: usize, _s2: usize| mdp.r[s][a] + 3.0 * a as f64;
        let all = policies(3, 2, 3);
        let best = |f: &dyn Fn(usize, usize, usize, usize) -> f64| {
            (0..all.len())
                .max_by(|&x, &y| {
                    value(&mdp, &all[x], 0.9, f).total_cmp(&value(&mdp, &all[y], 0.9, f))
                })
                .unwrap()
        };
        assert_ne!(best(&base), best(&biased));
    }

    fn chunk(m: usize, boundary: bool, verified: bool) -> ChunkFacts {
        ChunkFacts {
            m,
            boundary,
            boundary_verified: verified,
            ell: vec![0.0; FEATURE_DIM],
            ell_left: None,
            sub_done: false,
            smooth: 0.0,
            grip: 0.0,
        }
    }

    #[test]
    fn advancing_the_pointer_without_the_condition_pays_nothing() {
        let cfg = RewardConfig::default();
        // A pointer that jumps through a three-step plan at once, conditions unmet.
        let cheat = [
            chunk(1, true, false),
            chunk(2, true, false),
            chunk(2, false, false),
        ];
        let s = score(&cfg, false, &cheat, &[0.0; 3]);
        assert_eq!(s.r_high, 0.0);
        assert_eq!((s.boundaries_paid, s.boundaries_unpaid), (0, 2));
        // The same boundaries with the conditions holding pay λ_seg each.
        let honest = [
            chunk(1, true, true),
            chunk(2, true, true),
            chunk(2, false, false),
        ];
        let s = score(&cfg, true, &honest, &[0.0; 3]);
        assert!((s.r_high - (1.0 + 2.0 * cfg.lambda_seg)).abs() < 1e-12);
    }

    #[test]
    fn the_progress_term_telescopes_to_minus_the_first_potential() {
        let cfg = RewardConfig {
            gamma: 1.0,
            lambda_sm: 0.0,
            lambda_gr: 0.0,
            lambda_sub: 0.0,
            ..RewardConfig::default()
        };
        let chunks: Vec<ChunkFacts> = (0..5).map(|_| chunk(0, false, false)).collect();
        let phi = [-0.4, -0.3, -0.1, -0.2, -0.05];
        let s = score(&cfg, false, &chunks, &phi);
        assert!((s.prog - cfg.lambda_prog * 0.4).abs() < 1e-12, "{}", s.prog);
        assert!((s.low_return[0] - s.r_low.iter().sum::<f64>()).abs() < 1e-12);
        // Success arrives in the last chunk's reward only.
        let s = score(&cfg, true, &chunks, &phi);
        assert!((s.r_low[4] - (1.0 + cfg.lambda_prog * 0.05)).abs() < 1e-12);
    }

    #[test]
    fn rewards_to_go_discount() {
        let g = rewards_to_go(&[1.0, 0.0, 2.0], 0.5);
        assert_eq!(g, vec![1.5, 1.0, 2.0]);
    }

    #[test]
    fn smoothness_and_sub_goal_terms_have_their_sign() {
        let a = [0.0f32; ACTION_DIM];
        let mut b = a;
        b[0] = 0.6;
        assert!((smoothness(None, &[a, b]) - 0.1).abs() < 1e-6);
        assert_eq!(smoothness(Some(&b), &[b]), 0.0);
        let cfg = RewardConfig::default();
        let mut c = chunk(0, false, false);
        c.smooth = 1.0;
        c.sub_done = true;
        c.grip = -1.0;
        let s = score(&cfg, false, &[c], &[0.0]);
        assert!(
            (s.r_low[0] - (cfg.lambda_sub - cfg.lambda_sm - cfg.lambda_gr)).abs() < 1e-12,
            "{:?}",
            s.r_low
        );
    }

    #[test]
    fn prototypes_are_bounded_and_give_minus_the_nearest_distance() {
        let mut p = Prototypes::new(2);
        assert_eq!(p.potential("t", 0, &[0.0, 0.0]), 0.0);
        p.push("t", 0, vec![3.0, 4.0]);
        p.push("t", 0, vec![1.0, 0.0]);
        assert!((p.potential("t", 0, &[0.0, 0.0]) + 1.0).abs() < 1e-12);
        p.push("t", 0, vec![10.0, 0.0]);
        assert_eq!(p.len(), 2, "FIFO cap");
        assert!((p.potential("t", 0, &[0.0, 0.0]) + 1.0).abs() < 1e-12);
        p.push("t", 0, vec![20.0, 0.0]);
        assert!((p.potential("t", 0, &[0.0, 0.0]) + 10.0).abs() < 1e-12);
        let snap = p.of_task("t");
        assert_eq!(
            potential_in(&snap, 0, &[0.0, 0.0]),
            p.potential("t", 0, &[0.0, 0.0])
        );
        assert_eq!(potential_in(&snap, 1, &[0.0, 0.0]), 0.0);
    }
}
