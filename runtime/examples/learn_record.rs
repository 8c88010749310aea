//! Stop-gap demonstration recorder for the `learn` engineer's experiments until
//! `nsvlac demos` (owned by `sim`) lands: runs the scripted expert on every task of a suite
//! with DART-style noise on the executed arm motion and writes one `Episode` JSON per
//! successful run to OUT/<suite>/<task>/seed_<k>.json.
//!
//! cargo run --release -p nsvla-runtime --example learn_record -- SUITE_DIR OUT PER_TASK NOISE
use nsvla_runtime::control::Decision;
use nsvla_runtime::demo::{DemoStep, Episode};
use nsvla_runtime::episode::{horizon_for_suite, run_episode, Observer};
use nsvla_runtime::eval::load_suite;
use nsvla_runtime::expert::ScriptedExpert;
use nsvla_runtime::obs::{Action, Observation};
use nsvla_runtime::sim::{SimConfig, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Rec {
    steps: Vec<DemoStep>,
    rng: ChaCha8Rng,
    noise: f32,
}
impl Observer for Rec {
    fn execute(&mut self, _obs: &Observation, d: &Decision) -> Action {
        let mut a = d.action;
        for x in &mut a[..6] {
            let u1: f32 = self.rng.random_range(f32::EPSILON..1.0);
            let u2: f32 = self.rng.random_range(0.0..1.0);
            *x = (*x + self.noise * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f32::consts::PI * u2).cos()).clamp(-1.0, 1.0);
        }
        a
    }
    fn record(&mut self, obs: &Observation, d: &Decision, executed: &Action) {
        self.steps.push(DemoStep { obs: obs.clone(), action: d.action, executed: *executed, primitive: d.pointer });
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let suite = std::path::PathBuf::from(&a[1]);
    let out = std::path::PathBuf::from(&a[2]);
    let per_task: u64 = a[3].parse().unwrap();
    let noise: f32 = a[4].parse().unwrap();
    let tasks = load_suite(&suite).unwrap();
    let jobs: Vec<(usize, u64)> = (0..tasks.len()).flat_map(|t| (0..per_task * 3).map(move |k| (t, k))).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let got: std::sync::Mutex<std::collections::BTreeMap<usize, u64>> = Default::default();
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let Some(&(t, k)) = jobs.get(i) else { break };
                if *got.lock().unwrap().get(&t).unwrap_or(&0) >= per_task {
                    continue;
                }
                let spec = &tasks[t];
                let Ok(plan) = &spec.plan else { continue };
                let Ok(mut w) = World::new(&spec.scene, k, SimConfig::default()) else { continue };
                let mut ex = ScriptedExpert::new(&spec.scene);
                let mut rec = Rec { steps: Vec::new(), rng: ChaCha8Rng::seed_from_u64(k ^ 0xda27), noise };
                let r = run_episode(&mut w, plan, &mut ex, horizon_for_suite(&spec.suite), &mut rec);
                if !r.success {
                    eprintln!("fail {} seed {k}", spec.task);
                    continue;
                }
                {
                    let mut g = got.lock().unwrap();
                    let n = g.entry(t).or_insert(0);
                    if *n >= per_task {
                        continue;
                    }
                    *n += 1;
                }
                let ep = Episode { suite: spec.suite.clone(), task: spec.task.clone(), instruction: spec.instruction.clone(), plan: plan.clone(), seed: k, success: true, steps: rec.steps };
                let dir = out.join(&spec.suite).join(&spec.task);
                std::fs::create_dir_all(&dir).unwrap();
                std::fs::write(dir.join(format!("seed_{k}.json")), serde_json::to_string(&ep).unwrap()).unwrap();
            });
        }
    });
    let g = got.into_inner().unwrap();
    for (t, spec) in tasks.iter().enumerate() {
        println!("{:<80} {}", spec.task, g.get(&t).copied().unwrap_or(0));
    }
}
