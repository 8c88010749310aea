//! Simulator tests: determinism, physics sanity (grasp, drawer, long random episodes,
//! injected instability) and the goal predicates with LIBERO's semantics.
//!
//! Scenes are the LIBERO task files in the repository's `tests/libero/` (compiled through
//! the real driver), so the geometry is the one the benchmark uses.

use nalgebra::Vector3;
use nsvla_compiler::diag::Code;
use nsvla_compiler::ir::Plan;
use nsvla_runtime::control::{Controller, Decision};
use nsvla_runtime::expert::ScriptedExpert;
use nsvla_runtime::obs::{Action, Observation};
use nsvla_runtime::run::episode::{run_episode, NoObserver};
use nsvla_runtime::run::tasks::{self, Task};
use nsvla_runtime::sim::geometry::{Iso, V3};
use nsvla_runtime::sim::predicates::{self, PredContext, WorldRegion};
use nsvla_runtime::sim::{SimConfig, World};
use rand::{Rng, SeedableRng};
use std::path::PathBuf;

fn libero(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/libero")
        .join(rel)
}

/// The libero_goal kitchen: table, wooden cabinet (3 drawers), flat stove (knob), wine
/// rack, a bowl, a plate, cream cheese, a wine bottle.
const KITCHEN: &str = "libero_goal/put_the_bowl_on_the_plate.bddl";

fn task(rel: &str, instruction: Option<&str>) -> Task {
    match tasks::load(&libero(rel), instruction) {
        Ok(t) => t,
        Err((d, _)) => panic!(
            "{rel} does not compile: {:?}",
            d.iter().map(|d| d.message.clone()).collect::<Vec<_>>()
        ),
    }
}

fn world(t: &Task, seed: u64) -> World {
    World::new(&t.scene, seed, SimConfig::default())
        .unwrap_or_else(|d| panic!("world: {}", d.message))
}

fn idx(w: &World, name: &str) -> usize {
    w.entity_index(name)
        .unwrap_or_else(|| panic!("no entity `{name}`"))
}

fn holds(w: &World, atom: &str) -> bool {
    let ctx = PredContext::new(w);
    predicates::eval_str(w, atom, &ctx).unwrap_or_else(|e| panic!("`{atom}`: {}", e.0))
}

/// Seeded smooth random actions that keep the hand inside the workspace.
struct RandomActions {
    rng: rand_chacha::ChaCha8Rng,
    state: [f32; 6],
    k: u32,
}

impl RandomActions {
    fn new(seed: u64) -> RandomActions {
        RandomActions {
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(seed),
            state: [0.0; 6],
            k: 0,
        }
    }
    fn next(&mut self, w: &World) -> Action {
        for v in self.state.iter_mut() {
            *v = (0.85 * *v + 0.4 * self.rng.random_range(-1.0f32..1.0)).clamp(-1.0, 1.0);
        }
        self.k += 1;
        let s = self.state;
        let mut a = [
            s[0],
            s[1],
            s[2],
            0.5 * s[3],
            0.5 * s[4],
            0.5 * s[5],
            if (self.k / 20).is_multiple_of(2) {
                1.0
            } else {
                -1.0
            },
        ];
        // A weak pull toward a point over the table keeps the walk within reach; random
        // pushes into the table, the cabinet and the objects still happen.
        let tcp = w.tcp().translation.vector;
        let home = Vector3::new(
            w.arena_spec.robot_base.x + 0.5,
            0.0,
            w.arena_spec.surface_z + 0.12,
        );
        for i in 0..3 {
            a[i] = (a[i] + ((home[i] - tcp[i]) * 3.0) as f32).clamp(-1.0, 1.0);
        }
        a
    }
}

// ---- determinism -------------------------------------------------------------------------

fn hash_after(t: &Task, seed: u64, steps: u32) -> (u64, u64) {
    let mut w = world(t, seed);
    let h0 = w.state_hash();
    let mut r = RandomActions::new(7);
    for _ in 0..steps {
        let a = r.next(&w);
        w.step(&a).unwrap_or_else(|d| panic!("step: {}", d.message));
    }
    (h0, w.state_hash())
}

#[test]
fn same_seed_gives_the_same_pose_hash() {
    let t = task(KITCHEN, None);
    let a = hash_after(&t, 3, 40);
    let b = hash_after(&t, 3, 40);
    assert_eq!(a, b, "two runs with seed 3 diverged");
    // The hash covers the motion: it changes over the episode.
    assert_ne!(a.0, a.1, "40 random steps left the state hash unchanged");
}

#[test]
fn different_seeds_give_different_states() {
    let t = task(KITCHEN, None);
    let a = hash_after(&t, 3, 10);
    let b = hash_after(&t, 4, 10);
    assert_ne!(a.0, b.0, "seeds 3 and 4 sampled the same initial state");
    assert_ne!(a.1, b.1, "seeds 3 and 4 reached the same state");
    // And the difference is physical: the sampled object positions differ.
    let (w3, w4) = (world(&t, 3), world(&t, 4));
    let i = idx(&w3, "akita_black_bowl_1");
    let d = (w3.pose(i).translation.vector - w4.pose(i).translation.vector).norm();
    assert!(
        d > 1e-4,
        "the bowl is at the same place for seeds 3 and 4 ({d} m apart)"
    );
}

#[test]
fn the_expert_episode_is_reproducible() {
    let t = task(KITCHEN, None);
    let run = || {
        let mut w = world(&t, 1);
        let mut ex = ScriptedExpert::new(&t.scene);
        let r = run_episode(&mut w, &t.plan, &mut ex, t.horizon, &mut NoObserver);
        (r.success, r.steps, w.state_hash())
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    assert!(a.0, "the expert failed put_the_bowl_on_the_plate seed 1");
}

#[test]
fn tracing_the_expert_changes_nothing_it_does_and_records_its_phases() {
    use nsvla_runtime::expert::trace::{Event, TraceLevel};
    let t = task(KITCHEN, None);
    let run = |level| {
        let mut w = world(&t, 1);
        let mut ex = ScriptedExpert::traced(&t.scene, level);
        let r = run_episode(&mut w, &t.plan, &mut ex, t.horizon, &mut NoObserver);
        (
            (r.success, r.steps, w.state_hash()),
            ex.trace().records().to_vec(),
        )
    };
    let (off, none) = run(TraceLevel::Off);
    let (skills, records) = run(TraceLevel::Skills);
    let (objects, with_objects) = run(TraceLevel::Objects);
    assert_eq!(off, skills);
    assert_eq!(off, objects);
    assert!(
        none.is_empty(),
        "an untraced expert recorded {} events",
        none.len()
    );
    let phases: Vec<&str> = records
        .iter()
        .filter_map(|r| match r.event {
            Event::Phase { phase, .. } => Some(phase),
            _ => None,
        })
        .collect();
    let first = |name: &str| phases.iter().position(|p| *p == name);
    assert!(
        first("pick:approach") < first("pick:lift") && first("pick:lift") < first("place:lower"),
        "{phases:?}"
    );
    assert!(first("place:lower").is_some(), "{phases:?}");
    assert!(records
        .iter()
        .any(|r| matches!(r.event, Event::PickApproach { .. })));
    assert!(records
        .iter()
        .any(|r| matches!(r.event, Event::PlacePlan { .. })));
    assert!(records.windows(2).all(|w| w[0].step <= w[1].step));
    let poses = with_objects
        .iter()
        .filter(|r| matches!(&r.event, Event::Object { name, .. } if name == "akita_black_bowl_1"))
        .count();
    assert_eq!(poses as u32, off.1, "one bowl pose per control step");
}

// ---- physics sanity ----------------------------------------------------------------------

/// Let the expert pick up `name` (a one-step `pick` plan) until it holds it 8 cm above where
/// it lay; returns the world and the object's index.
fn picked(file: &str, instruction: &str, name: &str) -> (World, usize) {
    let t = task(file, Some(instruction));
    assert_eq!(
        t.plan.steps[0].op,
        "pick",
        "{instruction}: {:?}",
        t.plan.steps.iter().map(|s| &s.op).collect::<Vec<_>>()
    );
    let mut w = world(&t, 0);
    let i = idx(&w, name);
    let z0 = w.pose(i).translation.vector.z;
    let mut ex = ScriptedExpert::new(&t.scene);
    ex.reset(&t.plan, &w.observe());
    for _ in 0..150 {
        if predicates::holding(&w, i) && w.pose(i).translation.vector.z > z0 + 0.08 {
            return (w, i);
        }
        let d = ex.act(&w.observe());
        w.step(&d.action)
            .unwrap_or_else(|d| panic!("{}", d.message));
    }
    panic!(
        "the expert did not pick up {name} (phase {})",
        ex.status.phase
    );
}

const OBJECT_SCENE: &str = "libero_object/pick_up_the_ketchup_and_place_it_in_the_basket.bddl";

#[test]
fn grasped_objects_do_not_slip_over_a_20cm_lift() {
    // Boxes, a bottle, a can: held by friction only.
    for (file, ins, name) in [
        (KITCHEN, "pick up the cream cheese", "cream_cheese_1"),
        (KITCHEN, "pick up the wine bottle", "wine_bottle_1"),
        (OBJECT_SCENE, "pick up the ketchup", "ketchup_1"),
        (OBJECT_SCENE, "pick up the milk", "milk_1"),
        (OBJECT_SCENE, "pick up the alphabet soup", "alphabet_soup_1"),
        (
            "libero_object/pick_up_the_butter_and_place_it_in_the_basket.bddl",
            "pick up the butter",
            "butter_1",
        ),
    ] {
        let (mut w, i) = picked(file, ins, name);
        let rel0 = w.pose(i).translation.vector - w.tcp().translation.vector;
        let (z_obj0, z_tcp0) = (w.pose(i).translation.vector.z, w.tcp().translation.vector.z);
        // 20 cm up at 2 cm per step with the gripper closed, then hold for 2 s. (Measured:
        // 1-2.4 mm at the default dt 1/200 x 2 iterations x 16 PGS sweeps; with 1 iteration
        // x 4 sweeps at dt 1/400 the cream cheese creeps out of the hand during the hold.)
        let mut slip: f64 = 0.0;
        for _ in 0..60 {
            let up = if w.tcp().translation.vector.z < z_tcp0 + 0.20 {
                0.4
            } else {
                0.0
            };
            w.step(&[0.0, 0.0, up, 0.0, 0.0, 0.0, 1.0])
                .unwrap_or_else(|d| panic!("{}", d.message));
            slip =
                slip.max((w.pose(i).translation.vector - w.tcp().translation.vector - rel0).norm());
        }
        let lifted = w.tcp().translation.vector.z - z_tcp0;
        assert!(lifted > 0.19, "{name}: the hand rose only {lifted:.3} m");
        assert!(slip < 0.015, "{name}: slipped {slip:.4} m in the hand");
        assert!(
            w.pose(i).translation.vector.z - z_obj0 > 0.18,
            "{name}: did not rise with the hand"
        );
        assert!(
            predicates::holding(&w, i),
            "{name}: no longer held after the lift"
        );
    }
}

#[test]
fn an_open_gripper_drops_the_object() {
    // The counterpart of the grasp test: nothing holds the object but friction.
    let (mut w, i) = picked(KITCHEN, "pick up the cream cheese", "cream_cheese_1");
    let z_tcp0 = w.tcp().translation.vector.z;
    for _ in 0..30 {
        let up = if w.tcp().translation.vector.z < z_tcp0 + 0.15 {
            0.8
        } else {
            0.0
        };
        w.step(&[0.0, 0.0, up, 0.0, 0.0, 0.0, -1.0])
            .unwrap_or_else(|d| panic!("{}", d.message));
    }
    assert!(!predicates::holding(&w, i));
    let gap = w.tcp().translation.vector.z - w.pose(i).translation.vector.z;
    assert!(
        gap > 0.10,
        "the object followed an open hand ({gap:.3} m below it)"
    );
}

#[test]
fn a_pulled_drawer_opens_past_its_threshold() {
    let t = task(
        "libero_goal/open_the_middle_drawer_of_the_cabinet.bddl",
        None,
    );
    let mut w = world(&t, 0);
    let c = idx(&w, "wooden_cabinet_1");
    let q0 = w.joint_values(c);
    assert!(q0[1] > -0.01, "the middle drawer starts open ({})", q0[1]);
    assert!(!holds(&w, "Open(wooden_cabinet_1_middle_region)"));
    let mut ex = ScriptedExpert::new(&t.scene);
    let r = run_episode(&mut w, &t.plan, &mut ex, t.horizon, &mut NoObserver);
    let q = w.joint_values(c);
    assert!(r.success, "the expert did not open the drawer (q = {q:?})");
    assert!(
        q[1] < -0.14,
        "the middle drawer is at {} m, threshold -0.14",
        q[1]
    );
    // Its joint limit holds, and the other drawers did not move along.
    assert!(
        q[1] >= -0.16 - 0.005,
        "the drawer went past its limit: {}",
        q[1]
    );
    assert!(
        (q[0] - q0[0]).abs() < 0.02 && (q[2] - q0[2]).abs() < 0.02,
        "other drawers moved: {q0:?} -> {q:?}"
    );
}

#[test]
fn a_drawer_knocked_shut_after_the_plan_is_opened_again() {
    let t = task(
        "libero_goal/open_the_middle_drawer_of_the_cabinet.bddl",
        None,
    );
    let mut w = world(&t, 0);
    let c = idx(&w, "wooden_cabinet_1");
    let mut ex = ScriptedExpert::new(&t.scene);
    let mut obs = w.observe();
    ex.reset(&t.plan, &obs);
    let open = "Open(wooden_cabinet_1_middle_region)";
    let step = |w: &mut World, obs: &mut Observation, ex: &mut ScriptedExpert| {
        let d = ex.act(obs);
        w.step(&d.action).unwrap();
        *obs = w.observe();
    };
    let mut n = 0;
    while !holds(&w, open) && n < 200 {
        step(&mut w, &mut obs, &mut ex);
        n += 1;
    }
    assert!(holds(&w, open), "not opened in {n} steps");
    // Let the skill finish (back off, up), then shut the drawer behind the expert's back.
    for _ in 0..40 {
        step(&mut w, &mut obs, &mut ex);
    }
    w.set_joint_value(c, 1, 0.0);
    w.settle(5).unwrap();
    obs = w.observe();
    assert!(!holds(&w, open));
    let mut m = 0;
    while !holds(&w, open) && m < 200 {
        step(&mut w, &mut obs, &mut ex);
        m += 1;
    }
    assert!(
        holds(&w, open),
        "the expert left the drawer shut ({m} steps)"
    );
    // Only once: shut again, it stays shut.
    for _ in 0..40 {
        step(&mut w, &mut obs, &mut ex);
    }
    w.set_joint_value(c, 1, 0.0);
    w.settle(5).unwrap();
    obs = w.observe();
    for _ in 0..100 {
        step(&mut w, &mut obs, &mut ex);
    }
    assert!(!holds(&w, open), "a step is redone at most once");
}

#[test]
fn a_drawer_resists_and_stays_where_it_is_left() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let c = idx(&w, "wooden_cabinet_1");
    w.set_joint_value(c, 0, -0.08);
    w.settle(200).unwrap();
    let q = w.joint_values(c)[0];
    assert!(
        (q + 0.08).abs() < 0.005,
        "a half-open drawer drifted to {q}"
    );
    // Values past the limits are clamped to them.
    w.set_joint_value(c, 0, -1.0);
    assert!((w.joint_values(c)[0] + 0.16).abs() < 1e-3);
}

#[test]
fn a_long_random_episode_stays_finite() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 2);
    let mut r = RandomActions::new(11);
    let (lo, hi) = (w.arena_spec.surface_z - 0.5, w.arena_spec.surface_z + 1.5);
    for k in 0..600 {
        let a = r.next(&w);
        if let Err(d) = w.step(&a) {
            panic!("random step {k}: {}", d.message);
        }
        if k % 50 == 0 {
            for (i, e) in w.entities.iter().enumerate().filter(|(_, e)| !e.fixture) {
                let p = w.pose(i).translation.vector;
                assert!(p.iter().all(|x| x.is_finite()), "{} at {p:?}", e.name);
                assert!(p.z > lo && p.z < hi, "{} left the scene: {p:?}", e.name);
            }
            let o = w.observe();
            assert!(o
                .proprio
                .joints
                .iter()
                .chain(o.proprio.ee_pos.iter())
                .all(|x| x.is_finite()));
        }
    }
    // No object fell through the table.
    for (i, e) in w.entities.iter().enumerate().filter(|(_, e)| !e.fixture) {
        let z = w.aabb_tight(i).0.z;
        assert!(
            z > w.arena_spec.surface_z - 0.01,
            "{} sank into the table (bottom at {z:.3})",
            e.name
        );
    }
}

#[test]
fn a_non_finite_action_is_an_error_not_a_panic() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let e = w
        .step(&[f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .expect_err("a NaN action was accepted");
    assert_eq!(e.code, Code::SimUnstable);
    let e = w
        .step(&[0.0, 0.0, 0.0, f32::INFINITY, 0.0, 0.0, 0.0])
        .expect_err("an infinite action was accepted");
    assert_eq!(e.code, Code::SimUnstable);
    // The world is untouched and steps on.
    w.step(&[0.0; 7])
        .expect("a valid action after a rejected one");
}

#[test]
fn injected_nan_state_ends_the_step_with_a_diagnostic() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let i = idx(&w, "plate_1");
    w.set_entity_velocity(i, V3::new(f64::NAN, 0.0, 0.0), V3::zeros());
    let e = w
        .step(&[0.0; 7])
        .expect_err("a NaN velocity went unnoticed");
    assert_eq!(e.code, Code::SimUnstable);
    assert!(
        e.message.contains("plate_1") || e.message.contains("physics engine"),
        "unclear message: {}",
        e.message
    );
}

#[test]
fn a_runaway_body_ends_the_step_with_a_diagnostic() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let i = idx(&w, "wine_bottle_1");
    w.set_entity_velocity(i, V3::new(0.0, 0.0, 500.0), V3::zeros());
    let e = w
        .step(&[0.0; 7])
        .expect_err("a body at 500 m/s went unnoticed");
    assert_eq!(e.code, Code::SimUnstable);
    assert!(
        e.message.contains("wine_bottle_1"),
        "the message does not name the body: {}",
        e.message
    );
}

/// A controller that emits a NaN action at step 5.
struct Faulty(u32);
impl Controller for Faulty {
    fn reset(&mut self, _plan: &Plan, _obs: &Observation) {
        self.0 = 0;
    }
    fn act(&mut self, _obs: &Observation) -> Decision {
        self.0 += 1;
        let x = if self.0 == 5 { f32::NAN } else { 0.0 };
        Decision {
            action: [x, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            pointer: 0,
        }
    }
    fn name(&self) -> &str {
        "faulty"
    }
}

#[test]
fn an_episode_with_a_fault_stops_with_the_error() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let r = run_episode(&mut w, &t.plan, &mut Faulty(0), t.horizon, &mut NoObserver);
    assert!(!r.success);
    assert_eq!(r.steps, 4, "the episode went on past the fault");
    assert_eq!(r.error.as_ref().map(|d| d.code), Some(Code::SimUnstable));
}

// ---- predicates --------------------------------------------------------------------------

/// Put object `i` with its bottom `lift` above `z` at (x, y), upright, and let it settle.
fn drop_at(w: &mut World, i: usize, x: f64, y: f64, z: f64, settle: bool) {
    let (lo, _) = w.aabb(i);
    let p = w.pose(i);
    let dz = p.translation.vector.z - lo.z;
    let pose = Iso::translation(x, y, z + dz + 0.002);
    w.set_entity_pose(i, &pose);
    if settle {
        w.settle(150).unwrap_or_else(|d| panic!("{}", d.message));
    }
}

#[test]
fn on_object_needs_contact_support_and_3cm() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let (bowl, plate) = (idx(&w, "akita_black_bowl_1"), idx(&w, "plate_1"));
    assert!(
        !holds(&w, "On(akita_black_bowl_1, plate_1)"),
        "the bowl starts on the plate"
    );
    let pp = w.pose(plate).translation.vector;
    let top = w.aabb(plate).1.z;
    drop_at(&mut w, bowl, pp.x + 0.01, pp.y, top, true);
    assert!(
        holds(&w, "On(akita_black_bowl_1, plate_1)"),
        "a bowl resting 1 cm off the plate's centre is not on it"
    );
    // Reverse roles: the plate is not on the bowl (support must be below).
    assert!(!holds(&w, "On(plate_1, akita_black_bowl_1)"));
    // Lifted 3 cm: no contact.
    let b = w.pose(bowl).translation.vector;
    w.set_entity_pose(bowl, &Iso::translation(b.x, b.y, b.z + 0.03));
    assert!(
        !holds(&w, "On(akita_black_bowl_1, plate_1)"),
        "a bowl floating 3 cm above the plate is on it"
    );
    // Touching the plate's rim but 4+ cm off centre: not on it.
    let (plo, phi) = w.aabb(plate);
    let half = (phi.x - plo.x) / 2.0;
    let sz = w.arena_spec.surface_z;
    drop_at(&mut w, bowl, pp.x + half.max(0.045), pp.y, sz, true);
    assert!(
        !holds(&w, "On(akita_black_bowl_1, plate_1)"),
        "a bowl beside the plate is on it"
    );
}

#[test]
fn on_region_is_inside_the_box_and_touching_its_parent() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    // Initial placements hold after settling.
    assert!(holds(&w, "On(plate_1, main_table_plate_region)"));
    assert!(holds(
        &w,
        "On(cream_cheese_1, main_table_cream_cheese_region)"
    ));
    assert!(!holds(
        &w,
        "On(akita_black_bowl_1, main_table_plate_region)"
    ));
    // On the stove's cook region.
    let bowl = idx(&w, "akita_black_bowl_1");
    let Some(WorldRegion::Site { site, .. }) = predicates::region(&w, "flat_stove_1_cook_region")
    else {
        panic!("no cook region")
    };
    assert!(!holds(
        &w,
        "On(akita_black_bowl_1, flat_stove_1_cook_region)"
    ));
    let c = site.center();
    drop_at(&mut w, bowl, c.x, c.y, site.top_z(), true);
    assert!(
        holds(&w, "On(akita_black_bowl_1, flat_stove_1_cook_region)"),
        "a bowl on the burner is not on the cook region"
    );
    // Raised 12 cm: above the region's 10 cm band, and out of contact.
    let b = w.pose(bowl).translation.vector;
    w.set_entity_pose(bowl, &Iso::translation(b.x, b.y, b.z + 0.12));
    assert!(!holds(
        &w,
        "On(akita_black_bowl_1, flat_stove_1_cook_region)"
    ));
}

#[test]
fn in_region_is_the_origin_inside_the_moving_drawer_box() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let cheese = idx(&w, "cream_cheese_1");
    let c = idx(&w, "wooden_cabinet_1");
    assert!(!holds(
        &w,
        "In(cream_cheese_1, wooden_cabinet_1_top_region)"
    ));
    w.set_joint_value(c, 0, -0.15);
    let Some(WorldRegion::Site { test, .. }) =
        predicates::region(&w, "wooden_cabinet_1_top_region")
    else {
        panic!("no top region")
    };
    let p = test.center();
    w.set_entity_pose(cheese, &Iso::translation(p.x, p.y, p.z));
    assert!(holds(&w, "In(cream_cheese_1, wooden_cabinet_1_top_region)"));
    assert!(!holds(
        &w,
        "In(cream_cheese_1, wooden_cabinet_1_middle_region)"
    ));
    // The region moves with its drawer: closing the drawer takes the box away.
    w.set_joint_value(c, 0, 0.0);
    assert!(
        !holds(&w, "In(cream_cheese_1, wooden_cabinet_1_top_region)"),
        "the region did not move with the drawer"
    );
    // Above the box: not in it.
    w.set_joint_value(c, 0, -0.15);
    let top = test.center().z + test.aabb_half().z;
    w.set_entity_pose(cheese, &Iso::translation(p.x, p.y, top + 0.02));
    assert!(!holds(
        &w,
        "In(cream_cheese_1, wooden_cabinet_1_top_region)"
    ));
}

#[test]
fn in_a_basket_after_the_expert_puts_it_there() {
    let t = task(
        "libero_object/pick_up_the_ketchup_and_place_it_in_the_basket.bddl",
        None,
    );
    let mut w = world(&t, 0);
    assert!(!holds(&w, "In(ketchup_1, basket_1_contain_region)"));
    let mut ex = ScriptedExpert::new(&t.scene);
    let r = run_episode(&mut w, &t.plan, &mut ex, t.horizon, &mut NoObserver);
    assert!(r.success, "{:?}", r.goal);
    // The episode stops when the goal holds, before the release: the place still counts.
    assert_eq!(r.pscr, 1.0, "{:?}", r.primitives);
    assert!(holds(&w, "In(ketchup_1, basket_1_contain_region)"));
    // Taken out and put on the table next to the basket, it is no longer in.
    let k = idx(&w, "ketchup_1");
    let b = w.pose(idx(&w, "basket_1")).translation.vector;
    let sz = w.arena_spec.surface_z;
    drop_at(&mut w, k, b.x, b.y + 0.2, sz, false);
    assert!(!holds(&w, "In(ketchup_1, basket_1_contain_region)"));
}

#[test]
fn a_bowl_goes_into_a_partly_open_bottom_drawer_which_is_then_pushed_shut() {
    // Seed 5 starts the drawer barely past its open threshold: too little room for the bowl
    // under the drawer above, so the expert pulls it out fully first, and pushes it shut
    // with a pitched hand (a vertical wrist meets the middle drawer's handle).
    let t = task(
        "libero_10/KITCHEN_SCENE4_put_the_black_bowl_in_the_bottom_drawer_of_the_cabinet_and_close_it.bddl",
        None,
    );
    let mut w = world(&t, 5);
    let cab = idx(&w, "white_cabinet_1");
    let q0 = w.joint_values(cab)[2];
    assert!(q0 > -0.15, "seed 5 starts the drawer at {q0}");
    let mut ex = ScriptedExpert::new(&t.scene);
    let r = run_episode(&mut w, &t.plan, &mut ex, t.horizon, &mut NoObserver);
    assert!(r.success, "{:?} {:?}", r.goal, r.primitives);
    assert_eq!(r.pscr, 1.0);
}

/// Records, every control step, the TCP's approach axis and the poses of named entities
/// and their joint values.
struct Track {
    names: Vec<&'static str>,
    /// Per step: the approach axis's vertical component, and per name (pos, joints).
    steps: Vec<(f32, Vec<([f32; 3], Vec<f32>)>)>,
}

impl nsvla_runtime::run::episode::Observer for Track {
    fn record(&mut self, obs: &Observation, _d: &Decision, _a: &Action) {
        let q = obs.proprio.ee_quat;
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[3], q[0], q[1], q[2],
        ));
        let approach = q * Vector3::z();
        let per = self
            .names
            .iter()
            .map(|n| {
                let o = obs.object(n).unwrap_or_else(|| panic!("no `{n}` observed"));
                (o.pos, o.joints.clone())
            })
            .collect();
        self.steps.push((approach.z, per));
    }
}

#[test]
fn a_mug_is_slid_into_the_microwave_by_its_handle_and_the_door_closed() {
    // The cavity has a ceiling: a hand over the mug cannot reach in. The expert pinches
    // the handle with the hand horizontal, slides the mug in along the floor with the hand
    // outside, and then closes the door.
    let t = task(
        "libero_10/KITCHEN_SCENE6_put_the_yellow_and_white_mug_in_the_microwave_and_close_it.bddl",
        None,
    );
    let mut w = world(&t, 1);
    let mut ex = ScriptedExpert::new(&t.scene);
    let mut track = Track {
        names: vec!["white_yellow_mug_1"],
        steps: Vec::new(),
    };
    let r = run_episode(&mut w, &t.plan, &mut ex, t.horizon, &mut track);
    assert!(r.success, "{:?} {:?}", r.goal, r.primitives);
    assert_eq!(r.pscr, 1.0);
    // The hand was horizontal while the mug was off the table.
    let z0 = track.steps[0].1[0].0[2];
    let horizontal_lift = track
        .steps
        .iter()
        .any(|(az, per)| az.abs() < 0.3 && per[0].0[2] > z0 + 0.03);
    assert!(
        horizontal_lift,
        "the mug was never carried with the hand horizontal"
    );
    // It stands upright in the cavity.
    let mug = w.pose(idx(&w, "white_yellow_mug_1"));
    let up = mug.rotation * Vector3::z();
    assert!(up.z > 0.95, "the mug is tilted: up = {up:?}");
}

#[test]
fn a_bowl_under_the_drawer_is_moved_aside_before_the_drawer_is_opened() {
    // The top drawer pulled out comes over the bowl: seed 1 left no room for the hand to
    // get down to the bowl once it was open. The bowl is moved first, then the drawer
    // opened, then the bowl put in.
    let t = task(
        "libero_goal/open_the_top_drawer_and_put_the_bowl_inside.bddl",
        None,
    );
    let mut w = world(&t, 1);
    let mut ex = ScriptedExpert::new(&t.scene);
    let mut track = Track {
        names: vec!["akita_black_bowl_1", "wooden_cabinet_1"],
        steps: Vec::new(),
    };
    let r = run_episode(&mut w, &t.plan, &mut ex, t.horizon, &mut track);
    assert!(r.success, "{:?} {:?}", r.goal, r.primitives);
    assert_eq!(r.pscr, 1.0);
    let first = &track.steps[0].1;
    let moved =
        |p: [f32; 3]| ((p[0] - first[0].0[0]).powi(2) + (p[1] - first[0].0[1]).powi(2)).sqrt();
    let drawer_moves = track
        .steps
        .iter()
        .position(|(_, per)| {
            per[1]
                .1
                .iter()
                .zip(&first[1].1)
                .any(|(q, q0)| (q - q0).abs() > 0.01)
        })
        .expect("the drawer was opened");
    let bowl_then = track.steps[drawer_moves].1[0].0;
    assert!(
        moved(bowl_then) > 0.08,
        "the bowl had moved {:.3} m when the drawer started to open",
        moved(bowl_then)
    );
}

#[test]
fn open_and_close_follow_the_drawer_thresholds() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let c = idx(&w, "wooden_cabinet_1");
    let r = "wooden_cabinet_1_bottom_region";
    // LIBERO: open below -0.14 m, closed above 0.0 m; in between neither.
    for (q, open, close) in [
        (0.004, false, true),
        (-0.07, false, false),
        (-0.139, false, false),
        (-0.15, true, false),
    ] {
        w.set_joint_value(c, 2, q);
        assert_eq!(holds(&w, &format!("Open({r})")), open, "Open at q = {q}");
        assert_eq!(holds(&w, &format!("Close({r})")), close, "Close at q = {q}");
        assert_eq!(holds(&w, &format!("!Open({r})")), !open);
    }
    // Only the named drawer's joint counts.
    w.set_joint_value(c, 2, -0.15);
    w.set_joint_value(c, 0, 0.002);
    assert!(holds(&w, "Close(wooden_cabinet_1_top_region)"));
    assert!(holds(&w, "Open(wooden_cabinet_1_bottom_region)"));
}

#[test]
fn turnon_and_turnoff_follow_the_knob_angle() {
    let t = task(KITCHEN, None);
    let mut w = world(&t, 0);
    let s = idx(&w, "flat_stove_1");
    assert!(holds(&w, "Turnoff(flat_stove_1)"), "the stove starts on");
    // LIBERO: on at >= 0.5 rad, off below 0.
    for (q, on, off) in [
        (-0.003, false, true),
        (0.2, false, false),
        (0.49, false, false),
        (0.6, true, false),
        (1.5, true, false),
    ] {
        w.set_joint_value(s, 0, q);
        assert_eq!(holds(&w, "Turnon(flat_stove_1)"), on, "Turnon at {q}");
        assert_eq!(holds(&w, "Turnoff(flat_stove_1)"), off, "Turnoff at {q}");
    }
}

#[test]
fn the_microwave_door_thresholds() {
    let t = task(
        "libero_10/KITCHEN_SCENE6_put_the_yellow_and_white_mug_in_the_microwave_and_close_it.bddl",
        None,
    );
    let mut w = world(&t, 0);
    let m = w
        .entities
        .iter()
        .position(|e| e.category == "microwave")
        .expect("a microwave");
    let name = w.entities[m].name.clone();
    for (q, open, close) in [
        (0.0, false, true),
        (-0.5, false, false),
        (-1.4, true, false),
    ] {
        w.set_joint_value(m, 0, q);
        assert_eq!(holds(&w, &format!("Open({name})")), open, "Open at {q}");
        assert_eq!(holds(&w, &format!("Close({name})")), close, "Close at {q}");
    }
}

#[test]
fn unknown_predicates_and_names_are_reported() {
    let t = task(KITCHEN, None);
    let w = world(&t, 0);
    let ctx = PredContext::new(&w);
    assert!(predicates::eval_str(&w, "Levitating(plate_1)", &ctx).is_err());
    assert!(predicates::eval_str(&w, "On(unicorn_1, plate_1)", &ctx).is_err());
    assert!(
        predicates::eval_str(&w, "Open(plate_1)", &ctx).is_err(),
        "a plate has no joint to open"
    );
    assert!(
        predicates::eval_str(&w, "On(plate_1)", &ctx).is_err(),
        "wrong arity accepted"
    );
}

// ---- demonstrations ----------------------------------------------------------------------

#[test]
fn a_recorded_demo_reads_back_and_replays_to_success() {
    let t = task(KITCHEN, None);
    // DART noise makes some episodes fail; the first successful one of a few seeds.
    let (seed, ep, r) = (0..6)
        .map(|s| {
            let (ep, r) =
                nsvla_runtime::learn::record::record_episode(&t, s, 0.05, SimConfig::default())
                    .expect("record");
            (s, ep, r)
        })
        .find(|(_, ep, r)| ep.success && r.success)
        .expect("no noisy episode succeeded in 6 seeds");
    assert_eq!(ep.steps.len() as u32, r.steps);
    let dir = std::env::temp_dir().join(format!("nsvla_demo_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = nsvla_runtime::learn::demo::write(&dir, &ep).expect("write");
    let back = nsvla_runtime::learn::demo::read(&path).expect("read");
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(back.steps.len(), ep.steps.len());
    assert_eq!(back.steps[5].obs.proprio, ep.steps[5].obs.proprio);
    assert_eq!(
        back.steps.last().unwrap().primitive,
        ep.steps.last().unwrap().primitive
    );
    // Noise was injected into the executed actions, not the recorded targets.
    assert!(back.steps.iter().any(|s| s.action != s.executed));
    // Replaying the executed actions in a fresh world of the same seed reaches the goal.
    let mut w = world(&t, seed);
    for s in &back.steps {
        w.step(&s.executed).unwrap();
    }
    assert!(
        holds(&w, "On(akita_black_bowl_1, plate_1)"),
        "the replayed demo does not reach the goal"
    );
}
