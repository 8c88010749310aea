//! The expert's trace: what its skills planned and saw, as typed events recorded into the
//! [`Trace`] that [`super::ScriptedExpert`] owns, for `nsvlac run --trace-expert`.
//!
//! Contract:
//! - off by default ([`TraceLevel::Off`]), and costless then: an event is built only inside
//!   [`Trace::emit`]'s closure, which is not called when the trace is off;
//! - recording never changes what the expert does (events are built from values the skills
//!   computed anyway, or from pure queries of the model);
//! - every record carries the control step it was made at (counted from the episode's
//!   start, the expert's first `act` being step 0); [`TraceLevel::Objects`] adds the poses of
//!   every object at every step, a great many records;
//! - records print as one line of text each ([`std::fmt::Display`]) and serialize to JSON
//!   objects tagged by `event`.

use super::grasp::GraspKind;
use serde::Serialize;
use std::fmt;

/// A point or direction in world coordinates (m).
pub type P3 = [f64; 3];

/// How much the expert records.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TraceLevel {
    /// Nothing (the default).
    #[default]
    Off,
    /// Phase changes and what the skills plan.
    Skills,
    /// That, and every object's observed pose at every control step.
    Objects,
}

/// One thing the expert planned or saw.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// The active skill entered `phase`, working on plan step `plan_step` (0-based).
    Phase {
        plan_step: usize,
        phase: &'static str,
    },
    /// An object's observed pose (level [`TraceLevel::Objects`]), with the phase active
    /// before this step: its origin, its world box and its tilt from upright (rad).
    Object {
        phase: &'static str,
        name: String,
        pos: P3,
        lo: P3,
        hi: P3,
        tilt: f64,
    },
    /// A pick considered a grasp of the object's handle: TCP position, closing angle (rad)
    /// and the arm's reach cost there (taken only below 0.01).
    HandleGrasp { pos: P3, phi: f64, reach_cost: f64 },
    /// A pick's approach to the pre-grasp point (every step of the phase): step `t` of the
    /// phase, the grasp's kind, the pre-grasp point, the grasp point and closing angle, the
    /// TCP, the travel height.
    PickApproach {
        t: u32,
        kind: GraspKind,
        pre: P3,
        grasp: P3,
        phi: f64,
        tcp: P3,
        travel_z: f64,
    },
    /// A pick's descent to the grasp (every step of the phase): the grasp point, the TCP,
    /// the object's origin and the finger opening (m).
    PickDescend {
        t: u32,
        grasp: P3,
        tcp: P3,
        object: P3,
        gripper: f64,
    },
    /// A pick failed and backs off to try again: the TCP, the object's origin and the
    /// finger opening (m) at that moment.
    PickRetry { tcp: P3, object: P3, gripper: f64 },
    /// A place planned from above: the point the object's origin ends over, the TCP goal
    /// (its z the release height), the support's height, the gripper's floor there, how
    /// far the object hangs below the TCP, the hand's closing angle.
    PlacePlan {
        point: P3,
        goal: P3,
        support: f64,
        floor: f64,
        hang: f64,
        phi: f64,
    },
    /// A place into a side-entry region planned: the direction in (`d`, horizontal), the
    /// opening's and the back wall's positions along it, the goal's (`s_goal`), the
    /// object's reach in front of its origin (`fwd`) and its origin's offset from the TCP
    /// (`off_d`) along it; the lateral line chosen and the region's centre line; the TCP
    /// goal and the entry point; the ceiling's and the support's heights.
    SideEntryPlan {
        d: [f64; 2],
        open_s: f64,
        back_s: f64,
        s_goal: f64,
        fwd: f64,
        off_d: f64,
        lateral: f64,
        centre: f64,
        goal: P3,
        entry: P3,
        ceiling: f64,
        support: f64,
    },
    /// A place sliding the object into a cavity (every step of the phase): the TCP, the
    /// goal, the hand's turn still to go (rad) and the arm's joint angles.
    PlaceSlide {
        t: u32,
        tcp: P3,
        goal: P3,
        rot_err: f64,
        joints: Vec<f64>,
    },
    /// Where an object lowered into a region goes: the point it started from, the
    /// footprint of the object as it hangs (relative to its origin, xy), the most room
    /// found anywhere (m, negative: overlap) and the point chosen (xy), if any.
    OpenPoint {
        start: P3,
        foot_lo: [f64; 2],
        foot_hi: [f64; 2],
        most_room: f64,
        chosen: Option<[f64; 2]>,
    },
    /// A box within 2 cm of the footprint at the chosen open point: its entity and part,
    /// its world box and the gaps to it along x and y (m, negative: overlap).
    OpenPointNear {
        entity: String,
        part: usize,
        lo: P3,
        hi: P3,
        gap_x: f64,
        gap_y: f64,
    },
    /// A push (every step): the phase and its step `t`, the push direction's turn from the
    /// straight line (rad), the object's origin, the goal point, the TCP, and the target
    /// region's centre and half extents, if a region.
    Push {
        phase: &'static str,
        t: u32,
        turn: f64,
        object: P3,
        goal: P3,
        tcp: P3,
        region: Option<(P3, P3)>,
    },
    /// Before a drawer is opened for `object`: the joint value the drawer goes to, and
    /// whether the drawer there would come over the object.
    ClearFromUnder {
        object: String,
        drawer_goal: f64,
        over: bool,
    },
    /// The table spot `object` is moved to out of the drawer's way (`None`: no free spot).
    ClearSpot { object: String, spot: Option<P3> },
    /// A drawer being worked (every step): the phase and its step, the joint value and
    /// its goal, the handle's centre, the point where the hand engages it, the TCP.
    Drawer {
        phase: &'static str,
        t: u32,
        q: f64,
        goal: f64,
        handle: P3,
        engage: P3,
        tcp: P3,
    },
    /// A door or knob being worked (every step): the phase and its step, the joint value
    /// and its goal, the hinge's pivot, the lever's point farthest out, the contact point,
    /// the direction the contact moves in, the TCP's point behind the contact and the one
    /// before it, the TCP, the hand's turn still to go (rad), the arm's joint angles, the
    /// travel height.
    Hinge {
        phase: &'static str,
        t: u32,
        q: f64,
        goal: f64,
        pivot: P3,
        far: P3,
        contact: P3,
        v: P3,
        behind: P3,
        pre: P3,
        tcp: P3,
        rot_err: f64,
        joints: Vec<f64>,
        travel_z: f64,
    },
}

/// An event and the control step it was recorded at.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Record {
    pub step: u32,
    #[serde(flatten)]
    pub event: Event,
}

/// The expert's trace: its level and what it recorded in the current episode.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    level: TraceLevel,
    step: u32,
    records: Vec<Record>,
}

impl Trace {
    pub fn new(level: TraceLevel) -> Trace {
        Trace {
            level,
            step: 0,
            records: Vec::new(),
        }
    }

    pub fn level(&self) -> TraceLevel {
        self.level
    }

    /// Whether anything is recorded.
    pub fn on(&self) -> bool {
        self.level != TraceLevel::Off
    }

    /// Whether object poses are recorded.
    pub fn objects(&self) -> bool {
        self.level == TraceLevel::Objects
    }

    /// Record the event `event` builds, if the trace is on (`event` is not called if not).
    #[inline]
    pub fn emit(&mut self, event: impl FnOnce() -> Event) {
        if self.level != TraceLevel::Off {
            self.records.push(Record {
                step: self.step,
                event: event(),
            });
        }
    }

    /// What was recorded since the episode started.
    pub fn records(&self) -> &[Record] {
        &self.records
    }

    /// A new episode: nothing recorded, at step 0.
    pub(super) fn restart(&mut self) {
        self.step = 0;
        self.records.clear();
    }

    /// Records from now on are made at control step `step`.
    pub(super) fn at_step(&mut self, step: u32) {
        self.step = step;
    }
}

/// A vector at millimetre precision, as the old debug prints wrote them.
struct V<'a>(&'a [f64]);

impl fmt::Display for V<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.3?}", self.0)
    }
}

impl fmt::Display for Record {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "step {}: ", self.step)?;
        match &self.event {
            Event::Phase { plan_step, phase } => {
                write!(f, "phase {phase} (plan step {})", plan_step + 1)
            }
            Event::Object {
                phase,
                name,
                pos,
                lo,
                hi,
                tilt,
            } => write!(
                f,
                "obj {phase} {name} pos {} lo {} hi {} tilt {tilt:.3}",
                V(pos),
                V(lo),
                V(hi)
            ),
            e => fmt_pick(e, f)
                .or_else(|| fmt_place(e, f))
                .or_else(|| fmt_push_or_joint(e, f))
                .unwrap_or(Ok(())),
        }
    }
}

/// A pick's event as a line (`None` for other events).
fn fmt_pick(e: &Event, f: &mut fmt::Formatter<'_>) -> Option<fmt::Result> {
    match e {
        Event::HandleGrasp {
            pos,
            phi,
            reach_cost,
        } => Some(write!(
            f,
            "pick handle {} phi {phi:.2} reach cost {reach_cost:.4}",
            V(pos)
        )),
        Event::PickApproach {
            t,
            kind,
            pre,
            grasp,
            phi,
            tcp,
            travel_z,
        } => Some(write!(
            f,
            "pick approach t {t} {kind:?} pre {} grasp {} phi {phi:.2} tcp {} zt {travel_z:.3}",
            V(pre),
            V(grasp),
            V(tcp)
        )),
        Event::PickDescend {
            t,
            grasp,
            tcp,
            object,
            gripper,
        } => Some(write!(
            f,
            "pick descend t {t} grasp {} tcp {} obj {} grip {gripper:.4}",
            V(grasp),
            V(tcp),
            V(object)
        )),
        Event::PickRetry {
            tcp,
            object,
            gripper,
        } => Some(write!(
            f,
            "pick retry: tcp {} obj {} grip {gripper:.4}",
            V(tcp),
            V(object)
        )),
        _ => None,
    }
}

/// A place's event as a line (`None` for other events).
fn fmt_place(e: &Event, f: &mut fmt::Formatter<'_>) -> Option<fmt::Result> {
    match e {
        Event::PlacePlan {
            point,
            goal,
            support,
            floor,
            hang,
            phi,
        } => Some(write!(
            f,
            "place plan point {} goal {} support {support:.3} floor {floor:.3} hang {hang:.3} phi {phi:.2}",
            V(point),
            V(goal)
        )),
        Event::SideEntryPlan {
            d,
            open_s,
            back_s,
            s_goal,
            fwd,
            off_d,
            lateral,
            centre,
            goal,
            entry,
            ceiling,
            support,
        } => Some(write!(
            f,
            "place side d {d:.2?} open {open_s:.3} back {back_s:.3} s_goal {s_goal:.3} fwd {fwd:.3} off_d {off_d:.3} l {lateral:.3} (centre {centre:.3}) goal {} entry {} ceiling {ceiling:.3} support {support:.3}",
            V(goal),
            V(entry)
        )),
        Event::PlaceSlide {
            t,
            tcp,
            goal,
            rot_err,
            joints,
        } => Some(write!(
            f,
            "place slide t {t} tcp {} goal {} rot_err {rot_err:.3} q {joints:.2?}",
            V(tcp),
            V(goal)
        )),
        Event::OpenPoint {
            start,
            foot_lo,
            foot_hi,
            most_room,
            chosen,
        } => Some(write!(
            f,
            "open_point start {} foot {}..{} most room {most_room:.4} -> {chosen:?}",
            V(start),
            V(foot_lo),
            V(foot_hi)
        )),
        Event::OpenPointNear {
            entity,
            part,
            lo,
            hi,
            gap_x,
            gap_y,
        } => Some(write!(
            f,
            "  near {entity} part {part} lo {} hi {} sx {gap_x:.3} sy {gap_y:.3}",
            V(lo),
            V(hi)
        )),
        _ => None,
    }
}

/// A push's, a drawer's or a hinge's event as a line (`None` for other events).
fn fmt_push_or_joint(e: &Event, f: &mut fmt::Formatter<'_>) -> Option<fmt::Result> {
    match e {
        Event::Push {
            phase,
            t,
            turn,
            object,
            goal,
            tcp,
            region,
        } => Some(write!(
            f,
            "push {phase} t {t} turn {turn:.2} obj {} goal {} tcp {} region {region:?}",
            V(object),
            V(goal),
            V(tcp)
        )),
        Event::ClearFromUnder {
            object,
            drawer_goal,
            over,
        } => Some(write!(
            f,
            "clear_from_under {object}: drawer goal {drawer_goal:.3} over {over}"
        )),
        Event::ClearSpot { object, spot } => {
            Some(write!(f, "clear_from_under {object}: spot {spot:.3?}"))
        }
        Event::Drawer {
            phase,
            t,
            q,
            goal,
            handle,
            engage,
            tcp,
        } => Some(write!(
            f,
            "drawer {phase} t {t} q {q:.3} goal {goal:.3} hc {} engage {} tcp {}",
            V(handle),
            V(engage),
            V(tcp)
        )),
        Event::Hinge {
            phase,
            t,
            q,
            goal,
            pivot,
            far,
            contact,
            v,
            behind,
            pre,
            tcp,
            rot_err,
            joints,
            travel_z,
        } => Some(write!(
            f,
            "hinge {phase} t {t} q {q:.3} goal {goal:.3} pivot {} far {} contact {} v {} behind {} pre {} tcp {} rot_err {rot_err:.3} q {joints:.2?} zt {travel_z:.3}",
            V(pivot),
            V(far),
            V(contact),
            V(v),
            V(behind),
            V(pre),
            V(tcp),
        )),
        _ => None,
    }
}
