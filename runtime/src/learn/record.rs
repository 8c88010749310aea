//! Recording demonstrations: run the scripted expert on a task for successive seeds,
//! optionally perturbing the executed actions with Gaussian noise (DART) while recording
//! the clean expert action, and keep the successful episodes.
//!
//! Deterministic: episode `seed` uses world seed `seed` and a noise stream seeded from
//! `(seed, task id)`, so the same arguments give the same files bit for bit, whatever the
//! thread schedule.

use crate::control::Decision;
use crate::expert::ScriptedExpert;
use crate::learn::demo::{DemoStep, Episode};
use crate::obs::{Action, Observation};
use crate::run::episode::{run_episode, EpisodeResult, Observer};
use crate::run::tasks::Task;
use crate::sim::{SimConfig, World};
use nsvla_compiler::diag::Diagnostic;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Records every step; perturbs executed actions with noise of standard deviation `sigma`
/// on the six motion components.
pub struct Recorder {
    pub sigma: f64,
    rng: ChaCha8Rng,
    pub steps: Vec<DemoStep>,
}

impl Recorder {
    pub fn new(sigma: f64, seed: u64) -> Recorder {
        Recorder {
            sigma,
            rng: ChaCha8Rng::seed_from_u64(seed),
            steps: Vec::new(),
        }
    }
}

/// A standard normal sample (Box-Muller on two uniforms of the stream).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    use rand::Rng;
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl Observer for Recorder {
    fn execute(&mut self, _obs: &Observation, d: &Decision) -> Action {
        let mut a = d.action;
        if self.sigma > 0.0 {
            for v in a.iter_mut().take(6) {
                *v = (*v as f64 + self.sigma * normal(&mut self.rng)).clamp(-1.0, 1.0) as f32;
            }
        }
        a
    }
    fn record(&mut self, obs: &Observation, d: &Decision, executed: &Action) {
        self.steps.push(DemoStep {
            obs: obs.clone(),
            action: d.action,
            executed: *executed,
            primitive: d.pointer,
        });
    }
}

/// The noise stream's seed for an episode.
pub fn noise_seed(task: &str, seed: u64) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    for b in task.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

/// Record one episode of `task` with `seed`.
pub fn record_episode(
    task: &Task,
    seed: u64,
    sigma: f64,
    cfg: SimConfig,
) -> Result<(Episode, EpisodeResult), Diagnostic> {
    let mut world = World::new(&task.scene, seed, cfg)?;
    let mut expert = ScriptedExpert::new(&task.scene);
    let mut rec = Recorder::new(sigma, noise_seed(&task.scene.id, seed));
    let result = run_episode(&mut world, &task.plan, &mut expert, task.horizon, &mut rec);
    if let Some(e) = &result.error {
        return Err(e.clone());
    }
    let ep = Episode {
        suite: task.suite.clone(),
        task: task.scene.id.clone(),
        instruction: task.plan.instruction.clone(),
        plan: task.plan.clone(),
        seed,
        success: result.success,
        steps: rec.steps,
    };
    Ok((ep, result))
}
