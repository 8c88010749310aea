//! A synthetic kinematic world for testing the learning code without the physics
//! simulator: a point hand moves a cube onto a plate (plan `pick(cube) ; place_on(cube,
//! plate)`). It produces [`Episode`]s and [`Observation`]s shaped exactly like the
//! simulator's contracts, with a scripted expert, so that training, the pointer and the
//! learned controller can be tested end to end in seconds. It is a test fixture: it has no
//! physics, no arm and no LIBERO scene, and no reported figure comes from it.

use crate::control::Controller;
use crate::learn::demo::{DemoStep, Episode};
use crate::obs::{Action, ObjectObs, Observation, Proprio};
use nsvla_compiler::ir::{Plan, Step};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Metres per unit of position action (LIBERO's 5 cm).
pub const STEP_M: f32 = 0.05;
const REACH: f32 = 0.012;
/// The expert moves at most this fraction of the action range per step (1.5 cm).
const MAX_SPEED: f32 = 0.3;
const CARRY_Z: f32 = 0.05;

#[derive(Clone, Debug)]
pub struct ToyWorld {
    pub ee: [f32; 3],
    pub gripper_closed: bool,
    pub held: bool,
    pub cube: [f32; 3],
    pub plate: [f32; 3],
    pub bowl: [f32; 3],
    pub step: u32,
    /// The expert's phase counter (closing / opening dwell).
    dwell: u32,
}

fn step_args(pairs: &[(&str, &str)]) -> serde_json::Map<String, serde_json::Value> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), serde_json::Value::String(v.to_string())))
        .collect()
}

/// The toy task's plan.
pub fn plan() -> Plan {
    let step = |op: &str, args: &[(&str, &str)]| Step {
        op: op.into(),
        args: step_args(args),
        span: None,
        pre: vec![],
        effects: vec![],
        inserted: None,
    };
    Plan {
        version: nsvla_compiler::ir::VERSION.into(),
        instruction: "put the cube on the plate".into(),
        scene: "toy".into(),
        steps: vec![
            step("pick", &[("object", "cube_1")]),
            step("place_on", &[("object", "cube_1"), ("support", "plate_1")]),
        ],
        goal: vec!["On(cube_1, plate_1)".into()],
        goal_from_scene: vec![],
        diagnostics: vec![],
    }
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f32; 3]) -> f32 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl ToyWorld {
    pub fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut p = || {
            [
                rng.random_range(-0.2f32..0.2),
                rng.random_range(-0.2f32..0.2),
                0.0,
            ]
        };
        let cube = p();
        let mut plate = p();
        while norm(sub(plate, cube)) < 0.1 {
            plate = p();
        }
        let bowl = p();
        ToyWorld {
            ee: [0.0, 0.0, 0.3],
            gripper_closed: false,
            held: false,
            cube,
            plate,
            bowl,
            step: 0,
            dwell: 0,
        }
    }

    pub fn observe(&self) -> Observation {
        let obj = |name: &str, cat: &str, fixture: bool, pos: [f32; 3]| ObjectObs {
            name: name.into(),
            category: cat.into(),
            fixture,
            pos,
            quat: [0.0, 0.0, 0.0, 1.0],
            rel_pos: sub(pos, self.ee),
            rel_quat: [0.0, 0.0, 0.0, 1.0],
            joints: vec![],
        };
        Observation {
            step: self.step,
            proprio: Proprio {
                ee_pos: self.ee,
                ee_quat: [0.0, 0.0, 0.0, 1.0],
                gripper: if self.gripper_closed { 0.0 } else { 0.08 },
                joints: [0.0; 7],
            },
            objects: vec![
                obj("table_1", "table", true, [0.0, 0.0, -0.01]),
                obj("cube_1", "cube", false, self.cube),
                obj("plate_1", "plate", false, self.plate),
                obj("bowl_1", "bowl", false, self.bowl),
            ],
        }
    }

    /// The task's goal: the cube released on the plate.
    pub fn success(&self) -> bool {
        !self.held
            && norm(sub(
                [self.cube[0], self.cube[1], 0.0],
                [self.plate[0], self.plate[1], 0.0],
            )) < 0.03
            && self.cube[2] < 0.01
    }

    /// Applies one action.
    pub fn apply(&mut self, a: &Action) {
        for (i, e) in self.ee.iter_mut().enumerate() {
            *e += a[i].clamp(-1.0, 1.0) * STEP_M;
        }
        self.ee[2] = self.ee[2].max(0.0);
        let close = a[6] > 0.0;
        if close && !self.gripper_closed && norm(sub(self.cube, self.ee)) < 0.02 {
            self.held = true;
        }
        if !close {
            self.held = false;
        }
        self.gripper_closed = close;
        if self.held {
            self.cube = self.ee;
        } else if self.cube[2] > 0.0 {
            self.cube[2] = 0.0; // dropped
        }
        self.step += 1;
    }

    /// The expert: returns `(action, primitive index)`, or `None` once done.
    pub fn expert(&mut self) -> Option<(Action, usize)> {
        let toward = |from: [f32; 3], to: [f32; 3]| {
            let d = sub(to, from);
            [
                (d[0] / STEP_M).clamp(-MAX_SPEED, MAX_SPEED),
                (d[1] / STEP_M).clamp(-MAX_SPEED, MAX_SPEED),
                (d[2] / STEP_M).clamp(-MAX_SPEED, MAX_SPEED),
            ]
        };
        let mk = |p: [f32; 3], g: f32| [p[0], p[1], p[2], 0.0, 0.0, 0.0, g];
        if !self.held && !self.success() {
            if norm(sub(self.cube, self.ee)) > REACH {
                return Some((mk(toward(self.ee, self.cube), -1.0), 0));
            }
            return Some((mk([0.0; 3], 1.0), 0));
        }
        if self.held {
            let target = [self.plate[0], self.plate[1], CARRY_Z];
            if norm(sub(target, self.ee)) > REACH {
                return Some((mk(toward(self.ee, target), 1.0), 1));
            }
            // Lower onto the plate, then release.
            return Some((mk([0.0, 0.0, -MAX_SPEED], -1.0), 1));
        }
        if self.dwell < 4 {
            self.dwell += 1;
            return Some((mk([0.0, 0.0, MAX_SPEED], -1.0), 1));
        }
        None
    }

    /// Records one expert episode; `noise` (DART-style) perturbs the executed position
    /// actions uniformly by up to that much, while the clean expert action is recorded.
    pub fn demo_noisy(seed: u64, max_steps: usize, noise: f32) -> Episode {
        let mut w = ToyWorld::new(seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xda27);
        let mut steps = Vec::new();
        let mut last_prim = 0;
        while steps.len() < max_steps {
            let obs = w.observe();
            let Some((a, prim)) = w.expert() else { break };
            last_prim = last_prim.max(prim);
            let mut executed = a;
            if noise > 0.0 {
                for x in &mut executed[..3] {
                    *x = (*x + rng.random_range(-noise..=noise)).clamp(-1.0, 1.0);
                }
            }
            steps.push(DemoStep {
                obs,
                action: a,
                executed,
                primitive: last_prim,
            });
            w.apply(&executed);
        }
        Episode {
            suite: "toy".into(),
            task: "cube_on_plate".into(),
            instruction: plan().instruction,
            plan: plan(),
            seed,
            success: w.success(),
            steps,
        }
    }

    /// A noise-free expert episode.
    pub fn demo(seed: u64, max_steps: usize) -> Episode {
        Self::demo_noisy(seed, max_steps, 0.0)
    }
}

/// Runs a controller in the toy world; returns (success, steps, pointer trace).
pub fn rollout(
    ctrl: &mut dyn Controller,
    seed: u64,
    max_steps: usize,
) -> (bool, usize, Vec<usize>) {
    let mut w = ToyWorld::new(seed);
    let p = plan();
    ctrl.reset(&p, &w.observe());
    let mut trace = Vec::new();
    for t in 0..max_steps {
        let d = ctrl.act(&w.observe());
        trace.push(d.pointer);
        w.apply(&d.action);
        if w.success() {
            return (true, t + 1, trace);
        }
    }
    (false, max_steps, trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_expert_solves_the_toy_task_with_two_segments() {
        for seed in 0..20 {
            let ep = ToyWorld::demo(seed, 200);
            assert!(ep.success, "seed {seed}");
            let prims: Vec<usize> = ep.steps.iter().map(|s| s.primitive).collect();
            assert_eq!(prims[0], 0);
            assert_eq!(*prims.last().unwrap(), 1);
            assert!(prims.windows(2).all(|w| w[1] >= w[0]));
        }
    }
}
