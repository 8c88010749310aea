//! Robustness perturbations (`nsvlac eval --perturb KIND[=LEVEL]`), the LIBERO-Plus
//! analogue on our arm: evaluation only, never training. Five kinds, three levels each:
//!
//! | kind | level 1 | level 2 | level 3 | what changes |
//! |---|---|---|---|---|
//! | `robot` | ±0.05 rad | ±0.10 rad | ±0.20 rad | each arm joint of the home posture offset by `a·u`, `u` uniform in [-1, 1] |
//! | `layout` | 2 cm | 4 cm | 8 cm | every object standing on the table (with what it carries) moved by exactly this distance, in a random direction |
//! | `distractors` | 1 | 2 | 4 | objects of known categories absent from the scene, placed on the table by the simulator's own sampler, free of collisions |
//! | `noise` | σ 0.5 cm | σ 1 cm | σ 2 cm | Gaussian noise on every observed position, each step; orientations and arm joints 5σ rad/m, the gripper opening σ/10 |
//! | `language` | paraphrase level 1 | level 3 | level 5 | the instruction replaced by a rewrite of the paraphrase suite, compiled by the real compiler (see `rewrite`) |
//!
//! Contract:
//! - every draw comes from the perturbation stream of the episode, a ChaCha stream seeded by
//!   `fnv1a("perturb", episode seed, kind)`: the same seed gives the same perturbation, and
//!   the three levels of a kind share their draws (the same joint direction `u`, the same
//!   move directions, the same first distractors, the same standard-normal noise), only
//!   scaled, so levels differ in size only;
//! - the clean episode's initial state is shared where that is meaningful: the world is
//!   built from the episode's own seed first (distractors are placed after every scene
//!   object, `World::with_late_objects`), then changed;
//! - a move that would collide is not made: a layout group tries 16 directions and stays
//!   where it is when none is free, a robot offset 8 draws and stays at home when none is
//!   free (the episode's `perturbation` note says so); a distractor that the sampler cannot
//!   place fails the episode as a simulator error, as any scene would.
//! - the plan is the task's own (compiled from the clean scene) for every kind but
//!   `language`.

use crate::control::{Controller, Decision};
use crate::obs::Observation;
use crate::policy::controller::standard_normal;
use crate::sim::geometry::{Iso, Quat, V3};
use crate::sim::kinematics::{Joints, LIMITS};
use crate::sim::World;
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::ir::Plan;
use nsvla_compiler::scene::model::{Atom, Entity, EntityKind, Region, Scene};
use nsvla_support::hash::fnv1a;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::borrow::Cow;

/// The kinds, in report order.
pub const KINDS: [Kind; 5] = [
    Kind::Robot,
    Kind::Layout,
    Kind::Distractors,
    Kind::Noise,
    Kind::Language,
];
/// Levels per kind (1-based).
pub const LEVELS: u8 = 3;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    Robot,
    Layout,
    Distractors,
    Noise,
    Language,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Robot => "robot",
            Kind::Layout => "layout",
            Kind::Distractors => "distractors",
            Kind::Noise => "noise",
            Kind::Language => "language",
        }
    }
    fn parse(s: &str) -> Option<Kind> {
        KINDS.into_iter().find(|k| k.as_str() == s)
    }
}

/// One perturbation: a kind at a level (1..=3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Perturbation {
    pub kind: Kind,
    pub level: u8,
}

/// Joint offset bound per level (rad).
const ROBOT_RAD: [f64; 3] = [0.05, 0.10, 0.20];
/// Displacement per level (m).
const LAYOUT_M: [f64; 3] = [0.02, 0.04, 0.08];
/// Distractors per level.
const DISTRACTORS: [usize; 3] = [1, 2, 4];
/// Position noise per level (m).
const NOISE_M: [f64; 3] = [0.005, 0.01, 0.02];
/// Paraphrase-suite level per level.
const PARAPHRASE: [u8; 3] = [1, 3, 5];
/// Orientation and joint noise per metre of position noise (rad/m).
const NOISE_ROT_PER_M: f64 = 5.0;
/// Gripper-opening noise as a fraction of the position noise.
const NOISE_GRIP: f64 = 0.1;
/// Directions a layout group tries, draws a robot offset tries.
const LAYOUT_TRIES: usize = 16;
const ROBOT_TRIES: usize = 8;
/// A moved object's root stays in this box of the workspace frame (x0, y0, x1, y1; m):
/// the extent of the development scenes' object regions, in reach.
const TABLE_BOX: [f64; 4] = [-0.30, -0.35, 0.25, 0.35];
/// The perturbed home's TCP stays this high above the table (m).
const ROBOT_MIN_HEIGHT: f64 = 0.10;
/// Where distractors are sampled (workspace frame, m).
const DISTRACTOR_RANGE: [f64; 4] = [-0.20, -0.30, 0.20, 0.30];
/// Categories distractors are drawn from: the small objects of the development scenes.
pub const DISTRACTOR_CATEGORIES: [&str; 12] = [
    "alphabet_soup",
    "cream_cheese",
    "tomato_sauce",
    "ketchup",
    "orange_juice",
    "milk",
    "butter",
    "chocolate_pudding",
    "salad_dressing",
    "bbq_sauce",
    "cookies",
    "glazed_rim_porcelain_ramekin",
];

fn usage(msg: String) -> Diagnostic {
    Diagnostic::new(Code::EvalPerturb, msg).with_help(
        "`--perturb KIND[=LEVEL]`: KIND is robot, layout, distractors, noise or language (or \
         `all`), LEVEL 1, 2 or 3 (without one: all three)",
    )
}

/// The perturbations `--perturb` specs name, sorted, without repeats.
pub fn parse_specs(specs: &[String]) -> Result<Vec<Perturbation>, Diagnostic> {
    let mut out = Vec::new();
    for spec in specs {
        let (k, l) = match spec.split_once('=') {
            Some((k, l)) => (k.trim(), Some(l.trim())),
            None => (spec.trim(), None),
        };
        let kinds: Vec<Kind> = if k == "all" {
            KINDS.to_vec()
        } else {
            vec![Kind::parse(k)
                .ok_or_else(|| usage(format!("`--perturb {spec}`: unknown kind `{k}`")))?]
        };
        let levels: Vec<u8> = match l {
            None => (1..=LEVELS).collect(),
            Some(l) => match l.parse::<u8>() {
                Ok(n) if (1..=LEVELS).contains(&n) => vec![n],
                _ => {
                    return Err(usage(format!(
                        "`--perturb {spec}`: level `{l}` is not 1, 2 or 3"
                    )))
                }
            },
        };
        for kind in kinds {
            out.extend(levels.iter().map(|&level| Perturbation { kind, level }));
        }
    }
    out.sort();
    out.dedup();
    Ok(out)
}

impl Perturbation {
    fn ix(&self) -> usize {
        (self.level.clamp(1, LEVELS) - 1) as usize
    }
    /// `robot=2`.
    pub fn spec(&self) -> String {
        format!("{}={}", self.kind.as_str(), self.level)
    }
    /// What the level means, concretely.
    pub fn meaning(&self) -> String {
        let i = self.ix();
        match self.kind {
            Kind::Robot => format!("home joints offset uniformly in ±{} rad", ROBOT_RAD[i]),
            Kind::Layout => format!("table objects moved {} cm", LAYOUT_M[i] * 100.0),
            Kind::Distractors => format!("{} distractor object(s)", DISTRACTORS[i]),
            Kind::Noise => format!("observation noise σ {} cm", NOISE_M[i] * 100.0),
            Kind::Language => format!("paraphrase level {}", PARAPHRASE[i]),
        }
    }
    /// The paraphrase-suite level of a `language` perturbation.
    pub fn paraphrase_level(&self) -> u8 {
        PARAPHRASE[self.ix()]
    }
    /// The episode's perturbation stream (shared by the kind's levels).
    fn stream(&self, episode_seed: u64) -> ChaCha8Rng {
        let key = format!("perturb|{episode_seed}|{}", self.kind.as_str());
        ChaCha8Rng::seed_from_u64(fnv1a(key.as_bytes()))
    }

    /// The scene the episode's world is built from and how many objects were appended to
    /// it (distractors; the others: the scene itself, 0).
    pub fn scene<'a>(&self, scene: &'a Scene, episode_seed: u64) -> (Cow<'a, Scene>, usize) {
        if self.kind != Kind::Distractors {
            return (Cow::Borrowed(scene), 0);
        }
        let mut rng = self.stream(episode_seed);
        let mut pool: Vec<&str> = DISTRACTOR_CATEGORIES
            .into_iter()
            .filter(|c| !scene.objects.iter().any(|o| o.category == *c))
            .collect();
        let Some(arena) = arena_of(scene) else {
            return (Cow::Borrowed(scene), 0);
        };
        let mut s = scene.clone();
        let n = DISTRACTORS[self.ix()].min(pool.len());
        let region = format!("{arena}_robustness_distractor_region");
        s.regions.push(Region {
            name: region.clone(),
            local: "robustness_distractor_region".into(),
            target: arena.to_string(),
            ranges: vec![DISTRACTOR_RANGE],
            yaw: Some([-std::f64::consts::PI, std::f64::consts::PI]),
            span: None,
        });
        for k in 0..n {
            let category = pool.remove(rng.random_range(0..pool.len())).to_string();
            let name = format!("robustness_distractor_{}", k + 1);
            s.init.push(Atom::new("On", [name.clone(), region.clone()]));
            s.objects.push(Entity {
                name,
                category,
                kind: EntityKind::Object,
                span: None,
            });
        }
        (Cow::Owned(s), n)
    }

    /// Changes the built world (robot, layout; the others: nothing) and says what was done.
    pub fn apply(&self, world: &mut World, episode_seed: u64) -> Result<String, Diagnostic> {
        let mut rng = self.stream(episode_seed);
        let note = match self.kind {
            Kind::Robot => offset_home(world, &mut rng, ROBOT_RAD[self.ix()]),
            Kind::Layout => move_layout(world, &mut rng, LAYOUT_M[self.ix()]),
            Kind::Distractors => {
                let names: Vec<String> = world
                    .entities
                    .iter()
                    .filter(|e| e.name.starts_with("robustness_distractor_"))
                    .map(|e| e.category.clone())
                    .collect();
                return Ok(format!("distractors: {}", names.join(", ")));
            }
            Kind::Noise => return Ok(self.meaning()),
            Kind::Language => return Ok(String::new()),
        };
        world.settle(world.cfg.settle_steps)?;
        Ok(note)
    }

    /// The controller the episode runs: `noise` sees noisy observations, the others `ctrl`.
    pub fn wrap(&self, ctrl: Box<dyn Controller>, episode_seed: u64) -> Box<dyn Controller> {
        match self.kind {
            Kind::Noise => Box::new(Noisy {
                inner: ctrl,
                rng: self.stream(episode_seed),
                sigma: NOISE_M[self.ix()],
            }),
            _ => ctrl,
        }
    }
}

/// The name of the scene's table or floor.
fn arena_of(scene: &Scene) -> Option<&str> {
    let catalog = crate::sim::catalog::Catalog::get();
    scene
        .fixtures
        .iter()
        .find(|e| catalog.category(&e.category).is_some_and(|c| c.is_arena()))
        .map(|e| e.name.as_str())
}

/// Which entities the arm (links or fingers) touches.
fn arm_contacts(world: &World) -> Vec<bool> {
    (0..world.entities.len())
        .map(|i| world.arm_touches(i) || world.finger_contacts(i).iter().any(|&c| c))
        .collect()
}

/// The home posture offset by `a·u` (u uniform in [-1, 1] per joint, within the limits),
/// redrawn while the arm would touch something it does not touch at home (its base stands
/// on some arenas) or the TCP come within 10 cm of the table.
fn offset_home(world: &mut World, rng: &mut ChaCha8Rng, a: f64) -> String {
    let home: Joints = world.arm.home;
    let at_home = arm_contacts(world);
    for _ in 0..ROBOT_TRIES {
        let mut q = home;
        for (i, (lo, hi)) in LIMITS.iter().enumerate() {
            let u: f64 = rng.random_range(-1.0..1.0);
            q[i] = (q[i] + a * u).clamp(lo + 1e-3, hi - 1e-3);
        }
        world.set_arm_configuration(&q);
        let low = world.tcp().translation.vector.z < world.arena_spec.surface_z + ROBOT_MIN_HEIGHT;
        let touches = arm_contacts(world)
            .iter()
            .zip(&at_home)
            .any(|(now, before)| *now && !*before);
        if !low && !touches {
            let d = (q - home).abs().max();
            return format!("home joints offset, largest {d:.3} rad");
        }
    }
    world.set_arm_configuration(&home);
    format!("no free offset in {ROBOT_TRIES} draws: the arm starts at home")
}

/// The object entity that `i` stands on or in, by its placing atom (`None`: a fixture or
/// region owner that is not an object, or no atom).
fn support(world: &World, i: usize) -> Option<usize> {
    let scene = &world.scene;
    let name = &world.entities[i].name;
    let a = scene.init.iter().find(|a| {
        (a.pred.eq_ignore_ascii_case("On") || a.pred.eq_ignore_ascii_case("In"))
            && a.args.len() == 2
            && &a.args[0] == name
    })?;
    let owner = scene.owner_of(&a.args[1])?;
    world.entity_index(&owner.name)
}

/// Objects standing on the table, each with the objects it carries (transitively).
fn table_groups(world: &World) -> Vec<Vec<usize>> {
    let n = world.entities.len();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let root_of = |mut i: usize| -> Option<usize> {
        for _ in 0..n {
            let s = support(world, i)?;
            if s == world.arena {
                return Some(i);
            }
            if world.entities[s].fixture {
                return None;
            }
            i = s;
        }
        None
    };
    for i in (0..n).filter(|&i| !world.entities[i].fixture && i != world.arena) {
        let Some(r) = root_of(i) else { continue };
        match groups.iter_mut().find(|g| g[0] == r) {
            Some(g) if r != i => g.push(i),
            Some(_) => {}
            None if r == i => groups.push(vec![i]),
            None => groups.push(vec![r, i]),
        }
    }
    groups.sort();
    groups
}

/// Moves each table group by exactly `r` in a random direction, keeping its root in
/// [`TABLE_BOX`] and touching nothing it did not touch before (the table excepted).
fn move_layout(world: &mut World, rng: &mut ChaCha8Rng, r: f64) -> String {
    let groups = table_groups(world);
    let ws = world.arena_spec.workspace_frame();
    let mut moved = 0;
    for g in &groups {
        let others: Vec<usize> = (0..world.entities.len())
            .filter(|j| !g.contains(j) && *j != world.arena)
            .collect();
        let touching = |w: &World| -> Vec<(usize, usize)> {
            g.iter()
                .flat_map(|&i| others.iter().map(move |&j| (i, j)))
                .filter(|&(i, j)| w.in_contact(i, j))
                .collect()
        };
        let before = touching(world);
        let start: Vec<Iso> = g.iter().map(|&i| world.pose(i)).collect();
        let arm_clear = |w: &World| g.iter().all(|&i| !w.arm_touches(i));
        for _ in 0..LAYOUT_TRIES {
            let theta: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let d = V3::new(r * theta.cos(), r * theta.sin(), 0.0);
            let root = ws.inverse_transform_vector(
                &(start[0].translation.vector - ws.translation.vector + d),
            );
            let inside = (TABLE_BOX[0]..=TABLE_BOX[2]).contains(&root.x)
                && (TABLE_BOX[1]..=TABLE_BOX[3]).contains(&root.y);
            if !inside {
                continue;
            }
            for (k, &i) in g.iter().enumerate() {
                world.set_entity_pose(i, &(Translation3::from(d) * start[k]));
            }
            let new: Vec<(usize, usize)> = touching(world);
            if new.iter().all(|p| before.contains(p)) && arm_clear(world) {
                moved += 1;
                break;
            }
            for (k, &i) in g.iter().enumerate() {
                world.set_entity_pose(i, &start[k]);
            }
        }
    }
    format!(
        "moved {moved} of {} table group(s) by {} cm",
        groups.len(),
        r * 100.0
    )
}

/// A controller that sees noisy observations (the `noise` kind).
struct Noisy {
    inner: Box<dyn Controller>,
    rng: ChaCha8Rng,
    /// Position noise (m).
    sigma: f64,
}

impl Noisy {
    fn n(&mut self) -> f64 {
        standard_normal(&mut self.rng) as f64
    }
    fn v(&mut self, s: f64) -> V3 {
        V3::new(self.n() * s, self.n() * s, self.n() * s)
    }
    fn pose(&mut self, pos: [f32; 3], quat: [f32; 4]) -> Iso {
        let s = self.sigma;
        let q = UnitQuaternion::from_quaternion(Quaternion::new(
            quat[3] as f64,
            quat[0] as f64,
            quat[1] as f64,
            quat[2] as f64,
        ));
        let dr: Quat = UnitQuaternion::from_scaled_axis(self.v(s * NOISE_ROT_PER_M));
        let p = V3::new(pos[0] as f64, pos[1] as f64, pos[2] as f64) + self.v(s);
        Iso::from_parts(Translation3::from(p), dr * q)
    }
    /// `obs` with every position, orientation, arm joint and the gripper opening noisy;
    /// the hand-relative poses are recomputed from the noisy poses.
    fn noisy(&mut self, obs: &Observation) -> Observation {
        let mut o = obs.clone();
        let s = self.sigma;
        let tcp = self.pose(obs.proprio.ee_pos, obs.proprio.ee_quat);
        o.proprio.ee_pos = f3(&tcp.translation.vector);
        o.proprio.ee_quat = q4(&tcp.rotation);
        for j in o.proprio.joints.iter_mut() {
            *j += (self.n() * s * NOISE_ROT_PER_M) as f32;
        }
        o.proprio.gripper += (self.n() * s * NOISE_GRIP) as f32;
        for ob in o.objects.iter_mut() {
            let p = self.pose(ob.pos, ob.quat);
            let rel = tcp.inverse() * p;
            ob.pos = f3(&p.translation.vector);
            ob.quat = q4(&p.rotation);
            ob.rel_pos = f3(&rel.translation.vector);
            ob.rel_quat = q4(&rel.rotation);
        }
        o
    }
}

fn f3(v: &V3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}
fn q4(q: &Quat) -> [f32; 4] {
    let c = q.quaternion().coords;
    [c.x as f32, c.y as f32, c.z as f32, c.w as f32]
}

impl Controller for Noisy {
    fn reset(&mut self, plan: &Plan, obs: &Observation) {
        let o = self.noisy(obs);
        self.inner.reset(plan, &o);
    }
    fn act(&mut self, obs: &Observation) -> Decision {
        let o = self.noisy(obs);
        self.inner.act(&o)
    }
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn conditions(&mut self, held: &[bool]) {
        self.inner.conditions(held);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimConfig;

    fn scene() -> Scene {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(
            "../tests/libero/libero_spatial/pick_up_the_black_bowl_from_table_center_and_place_it_on_the_plate.bddl",
        );
        crate::run::tasks::load_suite(&path)
            .unwrap()
            .remove(0)
            .scene
    }

    fn specs(s: &[&str]) -> Result<Vec<Perturbation>, Diagnostic> {
        parse_specs(&s.iter().map(|x| x.to_string()).collect::<Vec<_>>())
    }

    #[test]
    fn a_kind_without_a_level_means_its_three_levels_and_all_means_every_kind() {
        let p = specs(&["noise"]).unwrap();
        assert_eq!(
            p.iter().map(|p| p.spec()).collect::<Vec<_>>(),
            ["noise=1", "noise=2", "noise=3"]
        );
        assert_eq!(specs(&["all", "robot=2"]).unwrap().len(), 15);
    }

    #[test]
    fn an_unknown_kind_or_a_bad_level_is_refused_with_its_code() {
        for bad in ["wind", "robot=0", "robot=4", "layout=x", "=1"] {
            let d = specs(&[bad]).unwrap_err();
            assert_eq!(d.code, Code::EvalPerturb, "{bad}");
        }
    }

    #[test]
    fn distractors_leave_every_scene_object_where_the_clean_world_puts_it() {
        let s = scene();
        let seed = 11;
        let clean = World::new(&s, seed, SimConfig::default()).unwrap();
        let p = Perturbation {
            kind: Kind::Distractors,
            level: 3,
        };
        let (ps, added) = p.scene(&s, seed);
        assert_eq!(added, 4);
        let w = World::with_late_objects(&ps, seed, SimConfig::default(), added).unwrap();
        assert_eq!(w.entities.len(), clean.entities.len() + 4);
        for i in 0..clean.entities.len() {
            let d = (w.pose(i).translation.vector - clean.pose(i).translation.vector).norm();
            assert!(d < 2e-3, "{} moved {d} m", clean.entities[i].name);
        }
        // Known categories, none already in the scene, none twice.
        let cats: Vec<&str> = ps.objects[s.objects.len()..]
            .iter()
            .map(|e| e.category.as_str())
            .collect();
        for c in &cats {
            assert!(DISTRACTOR_CATEGORIES.contains(c));
            assert!(!s.objects.iter().any(|o| o.category == *c));
        }
        let mut u = cats.clone();
        u.dedup();
        assert_eq!(u.len(), cats.len());
        // Level 1's distractor is level 3's first.
        let (p1, _) = Perturbation { level: 1, ..p }.scene(&s, seed);
        assert_eq!(p1.objects.last().unwrap().category, cats[0]);
    }

    #[test]
    fn a_layout_move_has_the_level_size_and_the_same_seed_gives_the_same_world() {
        let s = scene();
        let p = Perturbation {
            kind: Kind::Layout,
            level: 2,
        };
        let build = || {
            let mut w = World::new(&s, 5, SimConfig::default()).unwrap();
            let note = p.apply(&mut w, 5).unwrap();
            (w, note)
        };
        let clean = World::new(&s, 5, SimConfig::default()).unwrap();
        let (a, note) = build();
        let (b, _) = build();
        assert_eq!(a.state_hash(), b.state_hash());
        assert!(note.starts_with("moved "), "{note}");
        let bowl = a.entity_index("akita_black_bowl_1").unwrap();
        let d = a.pose(bowl).translation.vector - clean.pose(bowl).translation.vector;
        let planar = (d.x * d.x + d.y * d.y).sqrt();
        assert!(
            (planar - 0.04).abs() < 0.01 || note.contains("moved 0"),
            "{planar} ({note})"
        );
    }

    #[test]
    fn a_robot_offset_is_made_on_the_floor_where_the_base_touches_the_arena_too() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(
            "../tests/libero/libero_object/pick_up_the_tomato_sauce_and_place_it_in_the_basket.bddl",
        );
        let s = crate::run::tasks::load_suite(&path)
            .unwrap()
            .remove(0)
            .scene;
        let mut w = World::new(&s, 5, SimConfig::default()).unwrap();
        let p = Perturbation {
            kind: Kind::Robot,
            level: 1,
        };
        let note = p.apply(&mut w, 5).unwrap();
        assert!(note.starts_with("home joints offset"), "{note}");
    }

    #[test]
    fn a_robot_offset_stays_within_its_bound_and_clear_of_the_table() {
        let s = scene();
        let mut w = World::new(&s, 5, SimConfig::default()).unwrap();
        let home = w.arm_joints();
        let p = Perturbation {
            kind: Kind::Robot,
            level: 3,
        };
        let note = p.apply(&mut w, 5).unwrap();
        let d = (w.arm_joints() - home).abs().max();
        assert!(d <= 0.2 + 0.02, "{d} ({note})");
        assert!(d > 0.01, "the arm moved ({note})");
        assert!(w.tcp().translation.vector.z > w.arena_spec.surface_z + ROBOT_MIN_HEIGHT - 0.02);
    }
}
