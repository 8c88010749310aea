//! Which tasks an iteration trains on, and every seed of a run.
//!
//! **Seeds**: every random stream of a run is derived from `(seed, iteration, task,
//! rollout)` by FNV-1a over a tagged string, so a run has no hidden RNG state to save: the
//! checkpoint's seed and iteration counter are its RNG state, and a resumed run draws
//! exactly what the uninterrupted one would. Rollout world seeds are tagged `finetune|`,
//! disjoint from evaluation's `eval|` seeds (validation 7, test 100) and from the small
//! consecutive seeds `nsvlac demos` records (tested).
//!
//! **Task sampling**: a group whose `G` returns are all equal carries no signal. With a
//! task's success rate `p` (an estimate, see [`TaskStats`]), the chance that `G` binary
//! outcomes are not all equal is `1 − p^G − (1−p)^G`; tasks are drawn without replacement
//! with weight `floor + 1 − p^G − (1−p)^G` (Efraimidis-Spirakis keys), so tasks with
//! `0 < SR < 1` come up most, and the floor (default 0.05) keeps solved and hopeless tasks
//! in view. Unvisited tasks start at `p = 0.5` (the highest weight).

use nsvla_support::hash::fnv1a;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// World seed of rollout `i` of `task` in `iteration`.
pub fn rollout_seed(seed: u64, iteration: usize, task: &str, i: usize) -> u64 {
    fnv1a(format!("finetune|rollout|{seed}|{iteration}|{task}|{i}").as_bytes())
}

/// Seed of the sampling stream (pointer and solver noise) of the same rollout.
pub fn sampler_seed(seed: u64, iteration: usize, task: &str, i: usize) -> u64 {
    fnv1a(format!("finetune|sample|{seed}|{iteration}|{task}|{i}").as_bytes())
}

/// Per-task success-rate estimates for the task sampler.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskStats {
    /// Exponential moving average of each task's rollout success rate (0.5 before any
    /// visit), and the number of visits.
    pub sr: Vec<f64>,
    pub visits: Vec<u32>,
    pub floor: f64,
}

impl TaskStats {
    pub fn new(tasks: usize, floor: f64) -> Self {
        TaskStats {
            sr: vec![0.5; tasks],
            visits: vec![0; tasks],
            floor,
        }
    }
    /// The sampling weight of task `t` for groups of `g` rollouts.
    pub fn weight(&self, t: usize, g: usize) -> f64 {
        let p = self.sr[t].clamp(0.0, 1.0);
        let g = g as i32;
        self.floor + (1.0 - p.powi(g) - (1.0 - p).powi(g)).max(0.0)
    }
    /// `k` distinct tasks for `iteration` (all of them, in order, when `k >= n`), sorted.
    pub fn choose(&self, seed: u64, iteration: usize, k: usize, g: usize) -> Vec<usize> {
        let n = self.sr.len();
        if k >= n {
            return (0..n).collect();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(fnv1a(
            format!("finetune|tasks|{seed}|{iteration}").as_bytes(),
        ));
        let mut keys: Vec<(f64, usize)> = (0..n)
            .map(|t| {
                let u: f64 = rng.random_range(f64::EPSILON..1.0);
                (u.ln() / self.weight(t, g), t)
            })
            .collect();
        keys.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut chosen: Vec<usize> = keys.into_iter().take(k).map(|(_, t)| t).collect();
        chosen.sort_unstable();
        chosen
    }
    /// Records a group's outcome.
    pub fn observe(&mut self, t: usize, successes: usize, g: usize) {
        let rate = successes as f64 / g.max(1) as f64;
        self.sr[t] = if self.visits[t] == 0 {
            rate
        } else {
            0.5 * self.sr[t] + 0.5 * rate
        };
        self.visits[t] += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::eval::episode_seed;

    #[test]
    fn rollout_seeds_are_disjoint_from_evaluation_and_demonstration_seeds() {
        let tasks = ["libero_goal/turn_on_the_stove", "libero_10/KITCHEN_SCENE3"];
        let mut eval = std::collections::BTreeSet::new();
        for t in tasks {
            for s in [7, 100] {
                for j in 0..50 {
                    eval.insert(episode_seed(s, t, j));
                }
            }
        }
        for seed in [0, 7, 100] {
            for it in 0..30 {
                for t in tasks {
                    for i in 0..8 {
                        let r = rollout_seed(seed, it, t, i);
                        assert!(!eval.contains(&r), "collides with an evaluation seed");
                        assert!(r >= 1_000_000, "a demonstration seed");
                        assert_ne!(r, sampler_seed(seed, it, t, i));
                    }
                }
            }
        }
    }

    #[test]
    fn tasks_with_mixed_outcomes_are_chosen_most_often() {
        let mut s = TaskStats::new(3, 0.05);
        s.observe(0, 0, 8); // hopeless
        s.observe(1, 4, 8); // mixed
        s.observe(2, 8, 8); // solved
        assert!(s.weight(1, 8) > 10.0 * s.weight(0, 8));
        let mut count = [0usize; 3];
        for it in 0..200 {
            for t in s.choose(0, it, 1, 8) {
                count[t] += 1;
            }
        }
        assert!(count[1] > 150, "{count:?}");
        assert_eq!(s.choose(0, 5, 1, 8), s.choose(0, 5, 1, 8), "seeded");
        assert_eq!(s.choose(0, 5, 3, 8), vec![0, 1, 2]);
    }
}
