//! The scripted expert: closed-loop phase machines, one per plan primitive, recomputed from
//! the live observation every control step. It executes a compiled plan IR step by step
//! and reports the active step as its plan pointer.
//!
//! Primitives and their skills (`skills/`, one file each; every number they decide by is
//! named in `tuning/`):
//! - `pick(object)`: plan a grasp from the collision geometry ([`grasp`]), pre-grasp above
//!   it, descend, close until the fingers stop, lift and verify the object rose with the
//!   hand (else retry);
//! - `place_on`/`place_in`/`place_rel(object, support|container|target)`: transport at a
//!   safe height, descend until the object is ~1 cm above the support (or, into a
//!   container, as low as the gripper clears its walls, at a spot where the object as it
//!   hangs clears what is over the container's floor), release, retreat; into a cavity
//!   closed from above (a microwave) the object is slid in from the side
//!   (`skills/side_entry.rs`);
//! - `push_to(object, target)`: push along the table with closed fingers;
//! - `open`/`close(drawer region | entity)`: drawers are pinched at the handle with a
//!   horizontal hand and pulled, or pushed shut with a forward-pitched hand; hinged doors
//!   are pushed along the hinge arc; `turn_on`/`turn_off` push the knob's fin around its
//!   axis;
//! - `rotate(object, direction)`: grasp, turn a quarter turn, put down.
//!
//! Every phase has a timeout; a failed pick is retried; a dropped object is picked again
//! (twice at most); an impossible step (nothing to grasp) leaves the arm idle
//! ([`ExpertStatus::gave_up`]) so that the episode ends at its horizon.
//!
//! Contract: the expert reads the world only through the observation (the [`model::Model`]
//! of the scene's boxes at the observed poses), as a policy could; no skill is keyed on a
//! task or file name: targets come from the plan's arguments and the catalog's geometry.
//! Its trace ([`trace`]) is off unless asked for and never changes what it does.
//!
//! Steps the expert adds around the plan, from geometry only:
//! - before the hand picks an object that the next step puts into a drawer (a region on a
//!   slide joint) not pulled out as far as it goes, the drawer is pulled out fully first
//!   (not when it would then come over the object to be picked); plain `open` steps stop a
//!   margin past the threshold (`skills/articulate/prepare.rs`);
//! - before an `open` of a drawer that the next steps put an object into, an object the
//!   drawer pulled out would come over is moved aside first (the nearest free, reachable
//!   table spot clear of the drawer's swept footprint);
//! - before an object is slid into a side-entry cavity, its door is swung open most of the
//!   way;
//! - when the plan is done, an open/close/turn step whose threshold no longer holds (the
//!   arm brushed a pulled-out drawer while picking under it) is executed once more, hand
//!   empty.
//!
//! Known limits:
//! - a top-down grasp reaches ~0.80 m from the arm base (the default scenes keep objects
//!   within it);
//! - a pushed plate still rides over low objects now and then;
//! - side grasps exist only for handles (a mug's), so an object without a handle is not
//!   put into a microwave;
//! - the rim fit is pulled toward a handle as high as the rim (a frying pan's), so the pan
//!   is grasped on its handle, 13.6 cm from its centre, and tips out;
//! - the arm's links are not checked against fixtures (only the wrist's height over the
//!   table, for a handle grasp).

pub mod grasp;
pub mod model;
mod skills;
pub mod trace;
mod tuning;

use crate::control::{Controller, Decision};
use crate::obs::{Action, Observation};
use model::Model;
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::ir::{Plan, Step};
use nsvla_compiler::scene::model::Scene;
use skills::Skill;
use trace::{Event, Trace, TraceLevel};

/// What a plan step asks the expert to do, with resolved names.
#[derive(Clone, Debug, PartialEq)]
pub enum Task {
    Pick {
        object: String,
    },
    Place {
        object: String,
        target: String,
        inside: bool,
    },
    Push {
        object: String,
        target: String,
    },
    Open {
        target: String,
    },
    Close {
        target: String,
    },
    TurnOn {
        target: String,
    },
    TurnOff {
        target: String,
    },
    Rotate {
        object: String,
        left: bool,
    },
}

/// Turn an IR step into a task, or say why not.
pub fn task_of(step: &Step) -> Result<Task, Diagnostic> {
    let arg = |k: &str| {
        step.arg(k).map(str::to_string).ok_or_else(|| {
            Diagnostic::new(
                Code::SimPlanStep,
                format!("step `{}` has no `{k}` argument", step.op),
            )
            .with_help("the runtime executes plans emitted by `nsvlac compile`")
        })
    };
    let target_arg = || {
        arg("support")
            .or_else(|_| arg("container"))
            .or_else(|_| arg("target"))
    };
    Ok(match step.op.as_str() {
        "pick" => Task::Pick { object: arg("object")? },
        "place_on" | "place_rel" => Task::Place { object: arg("object")?, target: target_arg()?, inside: false },
        "place_in" => Task::Place { object: arg("object")?, target: target_arg()?, inside: true },
        "push_to" => Task::Push { object: arg("object")?, target: target_arg()? },
        "open" => Task::Open { target: arg("object")? },
        "close" => Task::Close { target: arg("object")? },
        "turn_on" => Task::TurnOn { target: arg("object")? },
        "turn_off" => Task::TurnOff { target: arg("object")? },
        "rotate" => {
            let d = arg("direction")?;
            Task::Rotate { object: arg("object")?, left: d != "right" }
        }
        other => {
            return Err(Diagnostic::new(Code::SimPlanStep, format!("the runtime has no skill for primitive `{other}`"))
                .with_note("known primitives: pick, place_on, place_in, place_rel, push_to, open, close, turn_on, turn_off, rotate"))
        }
    })
}

/// Per-step status of the expert, for reports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExpertStatus {
    /// The active skill's phase name.
    pub phase: &'static str,
    pub retries: u32,
    /// The step the expert gave up on, if any.
    pub gave_up: Option<usize>,
}

/// The scripted expert.
pub struct ScriptedExpert {
    scene: Scene,
    tasks: Vec<Result<Task, Diagnostic>>,
    pointer: usize,
    skill: Option<Skill>,
    /// The object the hand holds (set by picks, cleared by places).
    held: Option<String>,
    pub status: ExpertStatus,
    last: Action,
    /// The step for which a drawer was last considered for widening.
    widened: Option<usize>,
    /// The active skill is such a preparation (not the step itself).
    prep: bool,
    /// Articulation steps redone after the plan finished.
    redone: Vec<usize>,
    /// Control steps since the episode started.
    steps: u32,
    /// What the skills planned and saw (off unless asked for).
    trace: Trace,
}

impl ScriptedExpert {
    pub fn new(scene: &Scene) -> ScriptedExpert {
        ScriptedExpert::traced(scene, TraceLevel::Off)
    }

    /// An expert that records its trace at `level` (see [`trace`]).
    pub fn traced(scene: &Scene, level: TraceLevel) -> ScriptedExpert {
        ScriptedExpert {
            scene: scene.clone(),
            tasks: Vec::new(),
            pointer: 0,
            skill: None,
            held: None,
            status: ExpertStatus::default(),
            last: [0.0; 7],
            widened: None,
            prep: false,
            redone: Vec::new(),
            steps: 0,
            trace: Trace::new(level),
        }
    }

    /// The trace of the current (or last) episode.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// Which of the plan's places onto the same target step `k` is, and how many there are.
    fn slot_of(&self, k: usize) -> (usize, usize) {
        let target = |t: &Result<Task, Diagnostic>| match t {
            Ok(Task::Place { target, .. }) => Some(target.clone()),
            _ => None,
        };
        let Some(mine) = target(&self.tasks[k]) else {
            return (0, 1);
        };
        let same: Vec<usize> = (0..self.tasks.len())
            .filter(|&j| target(&self.tasks[j]).as_deref() == Some(mine.as_str()))
            .collect();
        (
            same.iter().position(|&j| j == k).unwrap_or(0),
            same.len().max(1),
        )
    }

    /// Limit how fast the commanded motion changes (a smooth acceleration profile: light
    /// objects held by friction do not like jerks).
    fn smooth(&self, mut a: Action) -> Action {
        // Only speeding up is limited; slowing down is immediate (no overshoot).
        use tuning::motion::MAX_ACTION_DELTA as MAX_DELTA;
        for k in 0..6 {
            let prev = self.last[k];
            let want = a[k];
            let same_sign = prev * want > 0.0;
            let base = if same_sign { prev } else { 0.0 };
            if want.abs() > base.abs() + MAX_DELTA {
                a[k] = base + MAX_DELTA * want.signum();
            }
        }
        a
    }

    /// The container of an inside-place that the step at the pointer starts with the hand
    /// empty: a pick whose next step puts the object in, or such a place of an object
    /// not in the hand.
    fn drawer_target_ahead(&self) -> Option<(String, String)> {
        let place_in = |k: usize| match self.tasks.get(k) {
            Some(Ok(Task::Place {
                object,
                target,
                inside: true,
            })) => Some((object.clone(), target.clone())),
            _ => None,
        };
        match self.tasks.get(self.pointer) {
            Some(Ok(Task::Pick { object })) => match place_in(self.pointer + 1) {
                Some((o, t)) if &o == object && self.held.is_none() => Some((o, t)),
                _ => None,
            },
            Some(Ok(Task::Place { object, .. })) if self.held.as_deref() != Some(object) => {
                place_in(self.pointer)
            }
            _ => None,
        }
    }

    /// Before an open step of a drawer that the next steps put an object in: the move of
    /// that object out from under the drawer's way, if it is needed.
    fn clear_ahead(&mut self, model: &Model) -> Option<skills::PickPlace> {
        let Some(Ok(Task::Open { target })) = self.tasks.get(self.pointer) else {
            return None;
        };
        if self.held.is_some() {
            return None;
        }
        let object = match self.tasks.get(self.pointer + 1) {
            Some(Ok(Task::Pick { object })) => object,
            Some(Ok(Task::Place { object, .. })) => object,
            _ => return None,
        };
        // Only for an object the plan then puts into this drawer (a region on the same
        // joint as the one opened).
        let drawer = skills::joint_target(&self.scene, model, target);
        let into = drawer.is_some()
            && self.tasks[self.pointer + 1..].iter().any(|t| {
                matches!(t, Ok(Task::Place { object: o, target: r, inside: true })
                    if o == object && skills::joint_target(&self.scene, model, r) == drawer)
            });
        if !into {
            return None;
        }
        skills::Articulate::clear_from_under(&self.scene, model, target, object, &mut self.trace)
    }

    /// The first open/close/turn step whose threshold no longer holds and that has not been
    /// redone yet (only with the hand empty).
    fn undone_articulation(&self, model: &Model) -> Option<usize> {
        if self.held.is_some() {
            return None;
        }
        (0..self.tasks.len()).find(|&k| {
            if self.redone.contains(&k) {
                return false;
            }
            let Ok(task) = &self.tasks[k] else {
                return false;
            };
            let art = match task {
                Task::Open { target } => skills::Articulate::new(target.clone(), true, "open"),
                Task::Close { target } => skills::Articulate::new(target.clone(), false, "close"),
                Task::TurnOn { target } => skills::Articulate::new(target.clone(), true, "turnon"),
                Task::TurnOff { target } => {
                    skills::Articulate::new(target.clone(), false, "turnoff")
                }
                _ => return false,
            };
            art.holds_now(&self.scene, model) == Some(false)
        })
    }

    /// Holding still with the gripper as it is, the plan pointer at `pointer`.
    fn hold(&self, pointer: usize) -> Decision {
        let mut a = [0.0; 7];
        a[6] = self.last[6];
        Decision { action: a, pointer }
    }

    /// With no skill active: start the one that comes next (a step redone after the plan,
    /// a preparation of the step at the pointer, or that step itself), or hold still when
    /// the plan is done or its step cannot be executed.
    fn start_skill(&mut self, model: &Model) -> Option<Decision> {
        if self.pointer >= self.tasks.len() {
            // Plan finished: a drawer, door or knob that a later step knocked back past
            // its threshold (the arm brushing a pulled-out drawer) is set again, once.
            if let Some(k) = self.undone_articulation(model) {
                self.redone.push(k);
                self.skill = Some(Skill::new(
                    self.tasks[k].clone().expect("checked"),
                    &self.scene,
                    model,
                    self.held.clone(),
                    (0, 1),
                    None,
                ));
                self.prep = true;
                return None;
            }
            // Plan finished: hold still, keep the gripper as it is.
            return Some(self.hold(self.tasks.len().saturating_sub(1)));
        }
        if self.widened != Some(self.pointer) {
            // An object about to be put into a drawer that is only partly pulled out:
            // pull it out fully first (with the hand still free); likewise a door
            // only just open in front of a cavity the object is slid into.
            self.widened = Some(self.pointer);
            if let Some(pp) = self.clear_ahead(model) {
                self.skill = Some(Skill::PickPlace(Box::new(pp)));
                self.prep = true;
                return None;
            }
            if let Some((object, target)) = self.drawer_target_ahead() {
                if let Some(art) =
                    skills::Articulate::widen_drawer(&self.scene, model, &target, &object)
                        .or_else(|| skills::Articulate::widen_door(&self.scene, model, &target))
                {
                    self.skill = Some(Skill::Articulate(art));
                    self.prep = true;
                    return None;
                }
            }
        }
        match &self.tasks[self.pointer] {
            Ok(task) => {
                let slot = self.slot_of(self.pointer);
                let next = self
                    .tasks
                    .get(self.pointer + 1)
                    .and_then(|t| t.as_ref().ok());
                self.skill = Some(Skill::new(
                    task.clone(),
                    &self.scene,
                    model,
                    self.held.clone(),
                    slot,
                    next,
                ));
                None
            }
            Err(_) => {
                self.status.gave_up = Some(self.pointer);
                Some(self.hold(self.pointer))
            }
        }
    }

    /// Record every object's observed pose.
    fn trace_objects(&mut self, model: &Model) {
        for (k, e) in model.entities.iter().enumerate() {
            if !e.fixture {
                let (lo, hi) = model.aabb(k);
                self.trace.emit(|| Event::Object {
                    phase: self.status.phase,
                    name: e.name.clone(),
                    pos: model.poses[k].translation.vector.into(),
                    lo: lo.into(),
                    hi: hi.into(),
                    tilt: (model.poses[k].rotation * nalgebra::Vector3::z()).z.acos(),
                });
            }
        }
    }

    /// Diagnostics for plan steps the expert cannot execute.
    pub fn plan_errors(&self) -> Vec<Diagnostic> {
        self.tasks
            .iter()
            .filter_map(|t| t.as_ref().err().cloned())
            .collect()
    }
}

impl Controller for ScriptedExpert {
    fn reset(&mut self, plan: &Plan, _obs: &Observation) {
        self.tasks = plan.steps.iter().map(task_of).collect();
        self.pointer = 0;
        self.skill = None;
        self.held = None;
        self.status = ExpertStatus::default();
        self.last = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0];
        self.widened = None;
        self.prep = false;
        self.redone.clear();
        self.steps = 0;
        self.trace.restart();
    }

    fn act(&mut self, obs: &Observation) -> Decision {
        let model = Model::new(&self.scene, obs);
        self.trace.at_step(self.steps);
        self.steps += 1;
        if self.trace.objects() {
            self.trace_objects(&model);
        }
        loop {
            if self.skill.is_none() {
                if let Some(hold) = self.start_skill(&model) {
                    return hold;
                }
            }
            let skill = self.skill.as_mut().expect("set above");
            let out = skill.step(&self.scene, &model, &mut self.trace);
            let phase = skill.phase_name();
            if self.trace.on() && phase != self.status.phase {
                let plan_step = self.pointer;
                self.trace.emit(|| Event::Phase { plan_step, phase });
            }
            self.status.phase = phase;
            self.status.retries = skill.retries();
            match out {
                skills::Out::Act(a) => {
                    let a = self.smooth(a);
                    self.last = a;
                    return Decision {
                        action: a,
                        pointer: self.pointer.min(self.tasks.len().saturating_sub(1)),
                    };
                }
                skills::Out::Done { .. } if self.prep => {
                    self.prep = false;
                    self.skill = None;
                }
                skills::Out::Done { held } => {
                    self.held = held;
                    self.skill = None;
                    self.pointer += 1;
                }
                skills::Out::GiveUp if self.prep => {
                    // Could not widen it: go on with what room there is.
                    self.prep = false;
                    self.skill = None;
                }
                skills::Out::Dropped | skills::Out::GiveUp => {
                    self.status.gave_up = Some(self.pointer);
                    return self.hold(self.pointer);
                }
            }
        }
    }

    fn name(&self) -> &str {
        "scripted"
    }
}
