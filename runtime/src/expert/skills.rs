//! The expert's skills: one phase machine per primitive kind.

use super::grasp::{self, Grasp};
use super::model::{self, down_with_closing, horizontal_up, Model};
use super::Task;
use crate::obs::Action;
use crate::sim::arm::{FINGER_HALF, FINGER_TRAVEL};
use crate::sim::catalog::Threshold;
use crate::sim::geometry::{self, Obb, Quat, RegionFrame, V3};
use crate::sim::{MAX_DPOS, MAX_DROT};
use nalgebra::{Point3, UnitQuaternion, Vector3};
use nsvla_compiler::scene::model::Scene;

/// What a skill does this step.
pub enum Out {
    Act(Action),
    Done {
        held: Option<String>,
    },
    /// The held object left the hand before it was released.
    Dropped,
    GiveUp,
}

/// Finger tip below the TCP (m).
const TIP: f64 = 0.0086;
/// Pitch of the hand when pushing: a drawer shut (finger tips leading) or an object along
/// the table (finger tips trailing) (rad).
const PUSH_PITCH: f64 = 0.6;
/// Gripper command for a finger opening `s` (m per finger).
fn grip_for(s: f64) -> f64 {
    (1.0 - 2.0 * s / FINGER_TRAVEL).clamp(-1.0, 1.0)
}
const CLOSE: f64 = 1.0;
const OPEN: f64 = -1.0;

/// Servo the TCP toward `p` with orientation `q`, at most `vmax` m/s.
fn servo(m: &Model, p: &V3, q: &Quat, grip: f64, vmax: f64) -> Action {
    let tcp = m.tcp.translation.vector;
    let e = p - tcp;
    let step = (vmax / crate::sim::CONTROL_HZ).min(MAX_DPOS);
    // Proportional near the goal, capped far from it.
    let mut d = e * 0.7;
    if d.norm() > step {
        d *= step / d.norm();
    }
    let r = (q * m.tcp.rotation.inverse()).scaled_axis() * 0.6;
    let rmax = MAX_DROT * 0.6;
    let r = if r.norm() > rmax {
        r * (rmax / r.norm())
    } else {
        r
    };
    [
        (d.x / MAX_DPOS) as f32,
        (d.y / MAX_DPOS) as f32,
        (d.z / MAX_DPOS) as f32,
        (r.x / MAX_DROT) as f32,
        (r.y / MAX_DROT) as f32,
        (r.z / MAX_DROT) as f32,
        grip as f32,
    ]
}

fn dist(m: &Model, p: &V3) -> f64 {
    (m.tcp.translation.vector - p).norm()
}

fn rot_err(m: &Model, q: &Quat) -> f64 {
    (q * m.tcp.rotation.inverse()).angle()
}

/// Highest obstacle along the straight path from `a` to `b` (xy), inflated by `pad`,
/// skipping `skip`.
fn path_top(m: &Model, a: &V3, b: &V3, pad: f64, skip: &[usize]) -> f64 {
    let lo = [a.x.min(b.x) - pad, a.y.min(b.y) - pad];
    let hi = [a.x.max(b.x) + pad, a.y.max(b.y) + pad];
    // Sample the segment in short pieces so a diagonal path is not inflated to its box.
    let n = (((b - a).xy().norm()) / 0.05).ceil().max(1.0) as usize;
    let mut z = m.surface_z;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let p = a + (b - a) * t;
        let l = [p.x - pad, p.y - pad];
        let h = [p.x + pad, p.y + pad];
        let l = [l[0].max(lo[0]), l[1].max(lo[1])];
        let h = [h[0].min(hi[0]), h[1].min(hi[1])];
        z = z.max(m.height_under(l, h, skip));
    }
    z
}

/// The next waypoint toward `goal` travelling at height `zt`: up, across, down.
fn travel(m: &Model, goal: &V3, zt: f64) -> V3 {
    let p = m.tcp.translation.vector;
    let dxy = (goal - p).xy().norm();
    if dxy > 0.015 {
        if p.z < zt - 0.015 {
            // Rise first (a little lateral motion is fine once clear).
            return Vector3::new(p.x, p.y, zt);
        }
        return Vector3::new(goal.x, goal.y, zt.max(goal.z));
    }
    *goal
}

/// Where a name points for placing: a target point (xy), the box to be inside / on, and
/// the entity that supports it.
struct Target {
    /// The reference point the object's origin should end over.
    point: V3,
    /// Region box (site or table region), if a region.
    region: Option<Obb>,
    /// The entity the region belongs to / the object to stack on.
    parent: usize,
    /// Object-on-object (LIBERO's 3 cm rule).
    on_object: bool,
    /// The region moves with a joint of its entity (a drawer's).
    moving: bool,
}

fn region_frame(scene: &Scene, m: &Model, target: &str) -> Option<RegionFrame> {
    let i = m.index(target)?;
    if m.entities[i].arena {
        let ws = m.entities[i]
            .cat
            .and_then(|c| c.workspace_offset)
            .unwrap_or([0.0; 3]);
        let _ = scene;
        Some(RegionFrame {
            pose: geometry::Iso::translation(ws[0], ws[1], ws[2]),
        })
    } else {
        Some(RegionFrame { pose: m.poses[i] })
    }
}

fn resolve_target(scene: &Scene, m: &Model, name: &str, inside: bool) -> Option<Target> {
    if let Some(j) = m.index(name) {
        let p = m.poses[j].translation.vector;
        return Some(Target {
            point: p,
            region: None,
            parent: j,
            on_object: true,
            moving: false,
        });
    }
    match geometry::resolve_region(scene, name)? {
        geometry::RegionRef::Ranges { region, target } => {
            let frame = region_frame(scene, m, target)?;
            let boxes = geometry::range_boxes(region, &frame);
            let b = *boxes.first()?;
            Some(Target {
                point: b.center(),
                region: Some(b),
                parent: m.index(target)?,
                on_object: false,
                moving: false,
            })
        }
        geometry::RegionRef::Site { target, site } => {
            let j = m.index(target)?;
            let cat = m.entities[j].cat?;
            let b = if inside {
                geometry::site_test_box(cat, site, &m.poses[j], &m.joints[j])?
            } else {
                geometry::site_box(cat, site, &m.poses[j], &m.joints[j])?
            };
            Some(Target {
                point: b.center(),
                region: Some(b),
                parent: j,
                on_object: false,
                moving: cat.sites.get(site).is_some_and(|s| s.joint.is_some()),
            })
        }
    }
}

// ------------------------------------------------------------------------------------------

/// A region entered from the side: it lies under a ceiling of its container's body (a
/// microwave's cavity), so a hand coming down from above cannot reach into it; one of its
/// four sides is open.
#[derive(Clone, Copy, Debug)]
pub struct SideEntry {
    /// Horizontal direction into the cavity through the open side (unit).
    pub d: V3,
    /// Along `d`: the front edge of the ceiling (the opening) and the back wall's face.
    pub open_s: f64,
    pub back_s: f64,
    /// Height of the ceiling's underside.
    pub ceiling: f64,
}

/// The boxes of entity `e`'s fixed body (not of its drawers, door or knob).
fn body_boxes(m: &Model, e: usize) -> Vec<&model::WBox> {
    m.boxes
        .iter()
        .filter(|w| w.entity == e && w.part == 0)
        .collect()
}

/// Whether the place target `name` is a side-entry region, and its geometry. Regions on a
/// moving part (drawers) are not: they are entered from above once pulled out.
pub fn side_entry(scene: &Scene, m: &Model, name: &str) -> Option<SideEntry> {
    let tgt = resolve_target(scene, m, name, true)?;
    let b = tgt.region?;
    if tgt.moving || tgt.on_object || m.entities[tgt.parent].arena {
        return None;
    }
    let body = body_boxes(m, tgt.parent);
    let c = b.center();
    let ah = b.aabb_half();
    let (z0, z1) = (c.z - ah.z, c.z + ah.z);
    let flat = |v: V3| Vector3::new(v.x, v.y, 0.0).normalize();
    let u = flat(b.pose.rotation * Vector3::x());
    let v = flat(b.pose.rotation * Vector3::y());
    // Ceiling: body boxes over the footprint, low enough that a hand over the object
    // cannot pass under them (walls standing in the footprint do not count either way).
    let (mut over, mut free) = (0, 0);
    let mut ceiling = f64::INFINITY;
    let mut ceil_boxes: Vec<&model::WBox> = Vec::new();
    for a in -3..=3 {
        for k in -3..=3 {
            let p =
                c + u * (b.half.x * 0.9 * a as f64 / 3.0) + v * (b.half.y * 0.9 * k as f64 / 3.0);
            let hits: Vec<&&model::WBox> = body
                .iter()
                .filter(|w| w.hi.z > z0 + 0.03 && w.top_at(p.x, p.y).is_some())
                .collect();
            if hits.iter().any(|w| w.lo.z <= z0 + 0.03) {
                continue;
            }
            match hits
                .iter()
                .filter(|w| w.lo.z < z0 + 0.25)
                .min_by(|x, y| x.lo.z.total_cmp(&y.lo.z))
            {
                Some(w) => {
                    over += 1;
                    ceiling = ceiling.min(w.lo.z);
                    if !ceil_boxes.iter().any(|x| std::ptr::eq(*x, **w)) {
                        ceil_boxes.push(w);
                    }
                }
                None => free += 1,
            }
        }
    }
    if over == 0 || over < free {
        return None;
    }
    // The open side: the face from which rays outward meet no body box within 6 cm.
    let inside_body = |p: &V3| body.iter().any(|w| w.obb.contains(p, 0.0));
    let z_hi = ceiling.min(z1) - 0.02;
    let base = m.base.translation.vector;
    let mut best: Option<(usize, f64, V3)> = None;
    for (o, half, lat, lat_half) in [
        (u, b.half.x, v, b.half.y),
        (-u, b.half.x, v, b.half.y),
        (v, b.half.y, u, b.half.x),
        (-v, b.half.y, u, b.half.x),
    ] {
        let mut blocked = 0;
        for l in [-0.6, -0.3, 0.0, 0.3, 0.6] {
            for zf in [0.25, 0.5, 0.75] {
                let z = z0 + 0.03 + (z_hi - z0 - 0.03) * zf;
                let start = Vector3::new(c.x, c.y, z) + lat * (lat_half * l) + o * half;
                if (0..=12).any(|s| inside_body(&(start + o * (0.005 * s as f64)))) {
                    blocked += 1;
                }
            }
        }
        let toward = o.dot(&flat(base - c));
        let better = match best {
            None => true,
            Some((bb, bt, _)) => blocked < bb || (blocked == bb && toward > bt),
        };
        if better {
            best = Some((blocked, toward, o));
        }
    }
    let (blocked, _, o) = best?;
    if blocked > 3 {
        return None;
    }
    let d = -o;
    let open_s = ceil_boxes
        .iter()
        .flat_map(|w| w.obb.corners())
        .map(|p| p.dot(&d))
        .fold(f64::INFINITY, f64::min);
    // The back wall: from the centre along d at mid-height, the first body box.
    let mid = Vector3::new(c.x, c.y, (z0 + z_hi) / 2.0);
    let reach = b.half.x.max(b.half.y) * 2.0 + 0.05;
    let back_s = (0..=(reach / 0.005) as usize)
        .map(|s| mid + d * (0.005 * s as f64))
        .find(|p| inside_body(p))
        .map(|p| p.dot(&d))
        .unwrap_or(mid.dot(&d) + reach);
    Some(SideEntry {
        d,
        open_s,
        back_s,
        ceiling,
    })
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum PickPhase {
    Plan,
    Approach,
    Descend,
    Close,
    Lift,
    Retry,
}

pub struct Pick {
    obj: String,
    phase: PickPhase,
    t: u32,
    grasp: Option<Grasp>,
    pre: V3,
    zt: f64,
    tries: u32,
    obj_z0: f64,
    last_open: f64,
    stable: u32,
    /// Lift height above the grasp (m).
    lift: f64,
    /// Control steps spent at the pre-grasp point without the hand's turn converging.
    stuck: u32,
    /// Grasp the object's handle with the hand horizontal if it can (the next step slides
    /// it into a cavity).
    pub prefer_handle: bool,
}

impl Pick {
    fn new(obj: String) -> Pick {
        Pick {
            obj,
            phase: PickPhase::Plan,
            t: 0,
            grasp: None,
            pre: V3::zeros(),
            zt: 0.0,
            tries: 0,
            obj_z0: 0.0,
            last_open: 1.0,
            stable: 0,
            lift: 0.10,
            stuck: 0,
            prefer_handle: false,
        }
    }

    fn go(&mut self, p: PickPhase) {
        self.phase = p;
        self.t = 0;
    }

    fn step(&mut self, m: &Model) -> Out {
        let Some(i) = m.index(&self.obj) else {
            return Out::GiveUp;
        };
        self.t += 1;
        match self.phase {
            PickPhase::Plan => {
                self.stuck = 0;
                // A handle grasp only where the arm reaches it well (the hand horizontal
                // low over the table); the last try falls back to the ordinary grasps.
                // Of the two rolls of the hand, the one that keeps the wrist up (its link
                // origins at least 6 cm over the table: the links are 5 cm thick), then
                // the one reached with the joints farther from their limits.
                let cost = |g: &Grasp| {
                    let (c, wrist) =
                        m.reach(&geometry::Iso::from_parts(g.pos.into(), g.rotation()));
                    c + if wrist < 0.06 { 1.0 } else { 0.0 }
                };
                let handle = (self.prefer_handle && self.tries < 3)
                    .then(|| grasp::plan_handle(m, i))
                    .flatten()
                    .map(|g| {
                        let mut h = g;
                        h.phi = geometry::wrap(g.phi + std::f64::consts::PI);
                        let (cg, ch) = (cost(&g), cost(&h));
                        if ch < cg {
                            (h, ch)
                        } else {
                            (g, cg)
                        }
                    })
                    .filter(|(g, c)| {
                        if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
                            eprintln!(
                                "pick handle {:.3?} phi {:.2} reach cost {c:.4}",
                                g.pos.as_slice(),
                                g.phi
                            );
                        }
                        *c < 0.01
                    })
                    .map(|(g, _)| g);
                let Some(g) = handle.or_else(|| grasp::plan(m, i)) else {
                    return Out::GiveUp;
                };
                let tcp = m.tcp.translation.vector;
                (self.pre, self.zt) = match g.approach {
                    // Horizontal: down behind the handle, then in along the approach.
                    Some(a) => {
                        let pre = g.pos - a * 0.07;
                        let zt = (path_top(m, &tcp, &pre, 0.06, &[]) + TIP + 0.06)
                            .max(g.pos.z + 0.1)
                            .max(tcp.z.min(g.pos.z + 0.2));
                        (pre, zt)
                    }
                    None => {
                        let (_, hi) = m.aabb(i);
                        let floor = m.gripper_floor(
                            [g.pos.x, g.pos.y],
                            [g.phi.cos(), g.phi.sin()],
                            2.0 * g.open,
                            &[i],
                            0.01,
                        );
                        let pre_z = (g.pos.z + 0.08).max(hi.z + TIP + 0.03).max(floor + 0.02);
                        let pre = Vector3::new(g.pos.x, g.pos.y, pre_z);
                        let zt = (path_top(m, &tcp, &pre, 0.06, &[]) + TIP + 0.04)
                            .max(pre_z)
                            .max(tcp.z.min(pre_z + 0.1));
                        (pre, zt)
                    }
                };
                self.grasp = Some(g);
                self.go(PickPhase::Approach);
                self.step(m)
            }
            PickPhase::Approach => {
                let g = self.grasp.expect("planned");
                if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
                    eprintln!(
                        "pick approach t {} {:?} pre {:.3?} grasp {:.3?} phi {:.2} tcp {:.3?} zt {:.3}",
                        self.t,
                        g.kind,
                        self.pre.as_slice(),
                        g.pos.as_slice(),
                        g.phi,
                        m.tcp.translation.vector.as_slice(),
                        self.zt
                    );
                }
                let q = g.rotation();
                let w = travel(m, &self.pre, self.zt);
                if dist(m, &self.pre) < 0.012 && rot_err(m, &q) < 0.06 {
                    self.go(PickPhase::Descend);
                    return self.step(m);
                }
                // In place but the wrist cannot turn there (joint 7 at its limit): the same
                // grasp with the fingers swapped is half a turn away the other way.
                if dist(m, &self.pre) < 0.012 {
                    self.stuck += 1;
                    if self.stuck == 20 {
                        if let Some(g) = self.grasp.as_mut() {
                            g.phi = geometry::wrap(g.phi + std::f64::consts::PI);
                        }
                    }
                }
                if self.t > 120 {
                    self.go(PickPhase::Retry);
                }
                Out::Act(servo(m, &w, &q, grip_for(g.open), 0.8))
            }
            PickPhase::Descend => {
                let g = self.grasp.expect("planned");
                if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
                    eprintln!(
                        "pick descend t {} grasp {:.3?} tcp {:.3?} obj {:.3?} grip {:.4}",
                        self.t,
                        g.pos.as_slice(),
                        m.tcp.translation.vector.as_slice(),
                        m.poses[i].translation.vector.as_slice(),
                        m.gripper
                    );
                }
                let q = g.rotation();
                if dist(m, &g.pos) < 0.004 || self.t > 40 {
                    self.last_open = m.gripper;
                    self.stable = 0;
                    self.go(PickPhase::Close);
                    return self.step(m);
                }
                let v = if m.tcp.translation.vector.z - g.pos.z > 0.03 {
                    0.4
                } else {
                    0.15
                };
                Out::Act(servo(m, &g.pos, &q, grip_for(g.open), v))
            }
            PickPhase::Close => {
                let g = self.grasp.expect("planned");
                let q = g.rotation();
                if (m.gripper - self.last_open).abs() < 0.0008 {
                    self.stable += 1;
                } else {
                    self.stable = 0;
                }
                self.last_open = m.gripper;
                if (self.t >= 4 && self.stable >= 2) || self.t > 16 {
                    if m.gripper < 0.0015 {
                        self.go(PickPhase::Retry);
                        return self.step(m);
                    }
                    self.obj_z0 = m.poses[i].translation.vector.z;
                    self.go(PickPhase::Lift);
                    return self.step(m);
                }
                Out::Act(servo(m, &g.pos, &q, CLOSE, 0.1))
            }
            PickPhase::Lift => {
                let g = self.grasp.expect("planned");
                let q = g.rotation();
                let top = g.pos + Vector3::new(0.0, 0.0, self.lift);
                let risen = m.tcp.translation.vector.z - g.pos.z;
                let obj_risen = m.poses[i].translation.vector.z - self.obj_z0;
                if risen > 0.05 {
                    if obj_risen > 0.6 * risen && m.gripper > 0.0012 {
                        if risen > self.lift - 0.02 {
                            return Out::Done {
                                held: Some(self.obj.clone()),
                            };
                        }
                    } else {
                        self.go(PickPhase::Retry);
                        return self.step(m);
                    }
                }
                if self.t > 40 {
                    self.go(PickPhase::Retry);
                    return self.step(m);
                }
                Out::Act(servo(m, &top, &q, CLOSE, 0.3))
            }
            PickPhase::Retry => {
                if self.t == 1 && std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
                    eprintln!(
                        "pick retry: tcp {:.3?} obj {:.3?} grip {:.4}",
                        m.tcp.translation.vector.as_slice(),
                        m.poses[i].translation.vector.as_slice(),
                        m.gripper
                    );
                }
                let up = Vector3::new(
                    m.tcp.translation.vector.x,
                    m.tcp.translation.vector.y,
                    self.pre.z,
                );
                if self.t > 8 && (m.tcp.translation.vector.z > self.pre.z - 0.02 || self.t > 30) {
                    self.tries += 1;
                    if self.tries > 3 {
                        return Out::GiveUp;
                    }
                    self.go(PickPhase::Plan);
                    return self.step(m);
                }
                let q = m.tcp.rotation;
                Out::Act(servo(m, &up, &q, OPEN, 0.3))
            }
        }
    }
}

// ------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
enum PlacePhase {
    Plan,
    Lift,
    Carry,
    Lower,
    /// Side entry: in along the floor of the cavity.
    Slide,
    Release,
    Retreat,
}

pub struct Place {
    obj: String,
    target: String,
    inside: bool,
    phase: PlacePhase,
    t: u32,
    /// TCP goal over the target and the release height.
    goal: V3,
    rot: Quat,
    zt: f64,
    /// The hand's last height while lowering, or its last position along the way in
    /// while sliding into a cavity; `stall` counts the steps it did not progress.
    last_z: f64,
    last_s: f64,
    stall: u32,
    retreat_to: V3,
    /// Put the object's origin over this point on whatever is below (instead of a target).
    fixed: Option<V3>,
    /// The point the object's origin should end over.
    point: V3,
    /// The object's offset from the TCP when the place started (to notice drops).
    grip_offset: V3,
    /// Height of the surface the object is put down on.
    support: f64,
    /// This is the `slot`-th of `slots` objects the plan puts on the same target.
    pub slot: usize,
    pub slots: usize,
    /// Into a side-entry region: where the hand goes down in front of the opening (the
    /// object outside), and whether it has backed out there again after the release.
    side: Option<(SideEntry, V3)>,
    backed: bool,
}

impl Place {
    fn new(obj: String, target: String, inside: bool) -> Place {
        Place {
            obj,
            target,
            inside,
            phase: PlacePhase::Plan,
            t: 0,
            goal: V3::zeros(),
            rot: Quat::identity(),
            zt: 0.0,
            last_z: 0.0,
            last_s: 0.0,
            stall: 0,
            retreat_to: V3::zeros(),
            fixed: None,
            point: V3::zeros(),
            grip_offset: V3::zeros(),
            support: f64::NEG_INFINITY,
            slot: 0,
            slots: 1,
            side: None,
            backed: false,
        }
    }

    fn go(&mut self, p: PlacePhase) {
        self.phase = p;
        self.t = 0;
    }

    fn plan(&mut self, scene: &Scene, m: &Model) -> Option<()> {
        let i = m.index(&self.obj)?;
        let tgt = match self.fixed {
            Some(p) => Target {
                point: p,
                region: None,
                parent: m.arena,
                on_object: false,
                moving: false,
            },
            None => resolve_target(scene, m, &self.target, self.inside)?,
        };
        // A hand held horizontally (a handle grasp) slides the object into a cavity.
        if self.inside && !tgt.moving && (m.tcp.rotation * Vector3::z()).z.abs() < 0.4 {
            if let Some(se) = side_entry(scene, m, &self.target) {
                return self.plan_side(m, i, &tgt, se);
            }
        }
        let tcp = m.tcp;
        let tp = tcp.translation.vector;
        let obj_pose = m.poses[i];
        let (_, ohi) = m.aabb(i);
        self.grip_offset = obj_pose.translation.vector - tp;
        let (hlo, hhi) = m.aabb(i);
        let o_after = obj_pose.translation.vector;
        let mut tgt = tgt;
        if let (Some(b), false) = (&tgt.region, tgt.on_object) {
            tgt.point = slot_point(m, i, b, self.slot, self.slots);
            if self.inside {
                tgt.point = open_point(m, i, b, tgt.point, (hlo - o_after, hhi - o_after));
            }
        }

        // Orientation: keep the grasp, but turn the object to fit a narrow region.
        let mut rot = tcp.rotation;
        if let Some(b) = &tgt.region {
            if !tgt.on_object {
                let oyaw = geometry::yaw_of(&obj_pose.rotation);
                let (ex, ey) = footprint(m, i, oyaw);
                let byaw = geometry::yaw_of(&b.pose.rotation);
                let (bx, by) = (b.half.x, b.half.y);
                let fits = |ox: f64, oy: f64| ox / 2.0 <= bx + 1e-3 && oy / 2.0 <= by + 1e-3;
                // Candidate object yaws aligned with the box, the one nearest the current.
                if !fits_rotated(ex, ey, oyaw, byaw, bx, by) {
                    let mut best: Option<(f64, f64)> = None;
                    for k in 0..4 {
                        let want = byaw + k as f64 * std::f64::consts::FRAC_PI_2;
                        let d = geometry::wrap(want - oyaw);
                        let (wx, wy) = if k % 2 == 0 { (ex, ey) } else { (ey, ex) };
                        if fits(wx, wy) && best.is_none_or(|(bd, _)| d.abs() < bd.abs()) {
                            best = Some((d, want));
                        }
                    }
                    if let Some((d, _)) = best {
                        rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d) * rot;
                    }
                }
            }
        }
        // Where the TCP goes so the object's origin ends over the target point, for a hand
        // orientation `rot`; and the lowest the gripper gets there.
        let goal_for = |rot: &Quat| {
            let d_rot = rot * tcp.rotation.inverse();
            let off = d_rot * (obj_pose.translation.vector - tp); // object origin relative to TCP, after the turn
            let xy = tgt.point - off;
            let phi = model::closing_angle(rot);
            let closing = [phi.cos(), phi.sin()];
            let floor = if self.inside {
                // Into a container the hand goes down between fixtures: exact footprints.
                m.gripper_floor_exact([xy.x, xy.y], closing, m.gripper, &[i], 0.006)
            } else {
                m.gripper_floor([xy.x, xy.y], closing, m.gripper, &[i], 0.006)
            };
            (xy, floor)
        };
        // Into a container, a quarter turn of the hand may let it go lower (the hand is long
        // across its fingers: parallel to a cabinet's front it clears it, across it not).
        if let (true, Some(b)) = (self.inside, tgt.region.as_ref()) {
            let oyaw = geometry::yaw_of(&obj_pose.rotation);
            let (ex, ey) = footprint(m, i, oyaw);
            let round = (ex - ey).abs() < 0.01;
            let (_, f0) = goal_for(&rot);
            let mut best = (f0, rot);
            // Turns of the hand in 15 degree steps up to a quarter turn either way, the
            // smallest first (a turn must buy at least 5 mm).
            let turns: Vec<f64> = (1..=6)
                .flat_map(|k| {
                    let a = k as f64 * std::f64::consts::FRAC_PI_2 / 6.0;
                    [a, -a]
                })
                .collect();
            for turn in turns {
                let fits = round
                    || fits_rotated(
                        ex,
                        ey,
                        oyaw + turn,
                        geometry::yaw_of(&b.pose.rotation),
                        b.half.x,
                        b.half.y,
                    );
                let cand = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn) * rot;
                let (_, f) = goal_for(&cand);
                if fits && f < best.0 - 0.005 {
                    best = (f, cand);
                }
            }
            rot = best.1;
        }
        let (xy, _) = goal_for(&rot);
        // The object's lowest point below the TCP once the hand is turned as planned.
        let hang = turned_extent(m, i, &tp, &(rot * tcp.rotation.inverse()))
            .0
            .z
            - tp.z;

        // Support height under the object's footprint (its bottom part) at the goal.
        let foot = bottom_radius(m, i);
        let r = foot.max(0.01);
        let p = tgt.point;
        let below = match &tgt.region {
            Some(b) if self.inside => b.center().z + b.aabb_half().z,
            _ => f64::INFINITY,
        };
        let support = if tgt.on_object {
            m.support_top(tgt.parent, [p.x, p.y], r, f64::INFINITY)
                .unwrap_or(m.surface_z)
        } else if m.entities[tgt.parent].arena {
            m.height_at(
                &model::disc([p.x, p.y], r),
                |b| b.entity != i,
                f64::INFINITY,
            )
            .unwrap_or(m.surface_z)
            .max(m.surface_z)
        } else {
            m.support_top(tgt.parent, [p.x, p.y], r, below)
                .unwrap_or_else(|| {
                    tgt.region
                        .map(|b| b.center().z - b.aabb_half().z)
                        .unwrap_or(m.surface_z)
                })
        };
        self.support = support;
        let mut release = support + 0.008 - hang;
        // The gripper must clear everything else at the goal (container walls, neighbours).
        let (_, floor) = goal_for(&rot);
        // Only the hand and finger boxes above the support count, so take the floor only
        // when it is above the support-based height.
        release = release.max(floor);
        self.goal = Vector3::new(xy.x, xy.y, release);
        if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
            eprintln!("place plan point {:.3?} goal {:.3?} support {support:.3} floor {floor:.3} hang {hang:.3} phi {:.2}", tgt.point.as_slice(), self.goal.as_slice(), model::closing_angle(&rot));
        }
        self.point = tgt.point;
        self.rot = rot;
        self.zt = (path_top(m, &tp, &self.goal, 0.06, &[i]) - hang + 0.035)
            .max(release + 0.04)
            .max(tp.z);
        self.retreat_to = self.goal + Vector3::new(0.0, 0.0, 0.09);
        let _ = ohi;
        Some(())
    }

    /// Plan a side entry: turn the hand about the vertical to face into the cavity, put the
    /// object's origin as deep as the back wall allows while the hand stays out of the
    /// opening, laterally clear of the side walls, just above the cavity's floor.
    fn plan_side(&mut self, m: &Model, i: usize, tgt: &Target, se: SideEntry) -> Option<()> {
        let region = tgt.region?;
        let tp = m.tcp.translation.vector;
        let d = se.d;
        let e = Vector3::new(-d.y, d.x, 0.0);
        let a = m.tcp.rotation * Vector3::z();
        let turn = geometry::wrap(d.y.atan2(d.x) - a.y.atan2(a.x));
        let d_rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn);
        let rot = d_rot * m.tcp.rotation;
        let origin = m.poses[i].translation.vector;
        // The object's origin relative to the TCP, and its extents relative to the origin
        // (along d, across, down), once the hand is turned: now, along the directions
        // that the turn takes to d and across it.
        let off = d_rot * (origin - tp);
        let (elo, ehi) = extents_along(m, i, &(d_rot.inverse() * d));
        if !elo.x.is_finite() {
            return None;
        }
        let (back, fwd, llo, lhi, zlo, zhi) = (elo.x, ehi.x, elo.y, ehi.y, elo.z, ehi.z);
        let rc = region.center();
        // Deep, clear of the back wall; the hand's front (the finger roots, 4.5 cm behind
        // the TCP) out of the opening.
        let off_d = off.dot(&d);
        let s_goal = (se.back_s - fwd - 0.015).min(se.open_s - 0.005 + 0.045 + off_d);
        if s_goal < rc.dot(&d) - region.half_along(&d) + 0.01 {
            return None;
        }
        // Support under the goal, and room under the ceiling.
        let r = bottom_radius(m, i).max(0.01);
        let floor_at = |xy: &V3| {
            m.support_top(tgt.parent, [xy.x, xy.y], r, rc.z + region.aabb_half().z)
                .unwrap_or(rc.z - region.aabb_half().z)
        };
        // Across: the region's centre line, or the nearest line clear of the side walls.
        let body = body_boxes(m, tgt.parent);
        let l0 = rc.dot(&e);
        let clear = |l: f64| {
            let o = d * s_goal + e * l;
            let z = floor_at(&o) + 0.01;
            !(0..=4).any(|ks| {
                (0..=4).any(|kl| {
                    (0..=2).any(|kz| {
                        let p = d * (s_goal + back + (fwd - back) * ks as f64 / 4.0)
                            + e * (l + llo - 0.005 + (lhi - llo + 0.01) * kl as f64 / 4.0)
                            + Vector3::new(0.0, 0.0, z + (zhi - zlo) * kz as f64 / 2.0);
                        body.iter().any(|w| w.obb.contains(&p, 0.0))
                    })
                })
            })
        };
        // The middle of the clear stretch nearest the region's centre line (the object
        // drifts a little as it slides).
        let ls: Vec<f64> = (-40..=40).map(|k| l0 + 0.005 * k as f64).collect();
        let free: Vec<bool> = ls.iter().map(|&l| clear(l)).collect();
        let near = (0..ls.len())
            .filter(|&k| free[k])
            .min_by(|&x, &y| (ls[x] - l0).abs().total_cmp(&(ls[y] - l0).abs()));
        let l_goal = match near {
            Some(k) => {
                let (mut lo_k, mut hi_k) = (k, k);
                while lo_k > 0 && free[lo_k - 1] {
                    lo_k -= 1;
                }
                while hi_k + 1 < ls.len() && free[hi_k + 1] {
                    hi_k += 1;
                }
                (ls[lo_k] + ls[hi_k]) / 2.0
            }
            None => l0,
        };
        let o = d * s_goal + e * l_goal;
        let support = floor_at(&o);
        if support + 0.008 + (zhi - zlo) > se.ceiling - 0.004 {
            return None;
        }
        self.support = support;
        let hang = zlo + off.z;
        let release = support + 0.008 - hang;
        let point = Vector3::new(o.x, o.y, support);
        self.point = point;
        self.goal = Vector3::new(point.x - off.x, point.y - off.y, release);
        self.rot = rot;
        let depth = (s_goal + fwd - se.open_s + 0.03).max(0.0);
        let entry = self.goal - d * depth;
        self.side = Some((se, entry));
        self.grip_offset = origin - tp;
        self.zt = (path_top(m, &tp, &entry, 0.06, &[i]) - hang + 0.035)
            .max(release + 0.04)
            .max(tp.z);
        self.retreat_to = entry + Vector3::new(0.0, 0.0, 0.09);
        if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
            eprintln!("place side d {:.2?} open {:.3} back {:.3} s_goal {s_goal:.3} fwd {fwd:.3} off_d {off_d:.3} l {l_goal:.3} (centre {l0:.3}) goal {:.3?} entry {:.3?} ceiling {:.3} support {support:.3}", d.xy().as_slice(), se.open_s, se.back_s, self.goal.as_slice(), entry.as_slice(), se.ceiling);
        }
        Some(())
    }

    /// Keep the object's origin over the target point as it swings in the grasp (only once
    /// the hand is turned as planned).
    fn track(&mut self, m: &Model) {
        let Some(i) = m.index(&self.obj) else { return };
        if rot_err(m, &self.rot) > 0.1 {
            return;
        }
        let off = m.poses[i].translation.vector - m.tcp.translation.vector;
        self.goal.x = self.point.x - off.x;
        self.goal.y = self.point.y - off.y;
    }

    /// True if the object no longer moves with the hand.
    fn dropped(&self, m: &Model) -> bool {
        let Some(i) = m.index(&self.obj) else {
            return true;
        };
        let off = m.poses[i].translation.vector - m.tcp.translation.vector;
        m.gripper < 0.0008 || (off - self.grip_offset).norm() > 0.04
    }

    fn step(&mut self, scene: &Scene, m: &Model) -> Out {
        self.t += 1;
        if matches!(self.phase, PlacePhase::Lift | PlacePhase::Carry) && self.dropped(m) {
            return Out::Dropped;
        }
        match self.phase {
            PlacePhase::Plan => {
                if self.plan(scene, m).is_none() {
                    return Out::GiveUp;
                }
                self.go(PlacePhase::Lift);
                self.step(scene, m)
            }
            PlacePhase::Lift => {
                let p = m.tcp.translation.vector;
                let up = Vector3::new(p.x, p.y, self.zt);
                if p.z > self.zt - 0.015 || self.t > 40 {
                    self.go(PlacePhase::Carry);
                    return self.step(scene, m);
                }
                Out::Act(servo(m, &up, &m.tcp.rotation.clone(), CLOSE, 0.5))
            }
            PlacePhase::Carry => {
                let over = match self.side {
                    Some((_, entry)) => entry,
                    None => {
                        self.track(m);
                        self.goal
                    }
                };
                let above = Vector3::new(over.x, over.y, self.zt);
                if (dist(m, &above) < 0.01 && rot_err(m, &self.rot) < 0.05) || self.t > 120 {
                    self.last_z = m.tcp.translation.vector.z;
                    self.stall = 0;
                    self.go(PlacePhase::Lower);
                    return self.step(scene, m);
                }
                Out::Act(servo(m, &above, &self.rot, CLOSE, 0.7))
            }
            PlacePhase::Lower if self.side.is_some() => {
                // Down in front of the opening, the object outside it.
                let entry = self.side.expect("side").1;
                if dist(m, &entry) < 0.006 || self.t > 60 {
                    self.last_s = m.tcp.translation.vector.dot(&self.side.expect("side").0.d);
                    self.stall = 0;
                    self.go(PlacePhase::Slide);
                    return self.step(scene, m);
                }
                let v = if m.tcp.translation.vector.z - entry.z > 0.04 {
                    0.35
                } else {
                    0.12
                };
                Out::Act(servo(m, &entry, &self.rot, CLOSE, v))
            }
            PlacePhase::Slide => {
                self.track(m);
                let d = self.side.expect("side").0.d;
                let s = m.tcp.translation.vector.dot(&d);
                if s > self.last_s + 0.0008 {
                    self.stall = 0;
                } else {
                    self.stall += 1;
                }
                self.last_s = s;
                if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
                    eprintln!(
                        "place slide t {} tcp {:.3?} goal {:.3?} rot_err {:.3} q {:.2?}",
                        self.t,
                        m.tcp.translation.vector.as_slice(),
                        self.goal.as_slice(),
                        rot_err(m, &self.rot),
                        m.q.as_slice()
                    );
                }
                if dist(m, &self.goal) < 0.005 || (self.stall >= 4 && self.t > 6) || self.t > 80 {
                    self.go(PlacePhase::Release);
                    return self.step(scene, m);
                }
                Out::Act(servo(m, &self.goal, &self.rot, CLOSE, 0.1))
            }
            PlacePhase::Lower => {
                self.track(m);
                let z = m.tcp.translation.vector.z;
                if z < self.last_z - 0.001 {
                    self.stall = 0;
                } else {
                    self.stall += 1;
                }
                self.last_z = z;
                // The object down on its support (sooner than planned: it slipped in the
                // grasp): pressing on would push thin walls through a thin floor.
                let landed = m
                    .index(&self.obj)
                    .is_some_and(|i| m.aabb(i).0.z <= self.support + 0.003);
                if dist(m, &self.goal) < 0.005
                    || landed
                    || (self.stall >= 3 && self.t > 5)
                    || self.t > 60
                {
                    self.go(PlacePhase::Release);
                    return self.step(scene, m);
                }
                // The last centimetres into a container slowly: a thin-walled object pressed
                // onto a thin floor by the moving hand can be pushed through it.
                let v = if z - self.goal.z > 0.04 {
                    0.35
                } else if self.inside && z - self.goal.z < 0.02 {
                    0.05
                } else {
                    0.12
                };
                Out::Act(servo(m, &self.goal, &self.rot, CLOSE, v))
            }
            PlacePhase::Release => {
                let p = m.tcp.translation.vector;
                if self.t > 6 {
                    self.retreat_to = Vector3::new(p.x, p.y, p.z + 0.09);
                    self.go(PlacePhase::Retreat);
                    return self.step(scene, m);
                }
                // Open gently: a snap open kicks light objects.
                let g = (CLOSE - 0.5 * self.t as f64).max(OPEN);
                Out::Act(servo(m, &p, &self.rot, g, 0.05))
            }
            PlacePhase::Retreat if self.side.is_some() && !self.backed => {
                // Back out of the opening before going up.
                let entry = self.side.expect("side").1;
                let p = m.tcp.translation.vector;
                let out = Vector3::new(entry.x, entry.y, p.z);
                if dist(m, &out) < 0.01 || self.t > 40 {
                    self.backed = true;
                    self.retreat_to = out + Vector3::new(0.0, 0.0, 0.09);
                    // Up with the hand turned back to pointing down, as the next skill
                    // expects to start.
                    let phi = model::closing_angle(&m.tcp.rotation);
                    let at = |phi: f64| {
                        m.reach_cost(&geometry::Iso::from_parts(
                            self.retreat_to.into(),
                            down_with_closing(phi),
                        ))
                    };
                    let phi = [
                        phi,
                        phi + std::f64::consts::FRAC_PI_2,
                        phi - std::f64::consts::FRAC_PI_2,
                    ]
                    .into_iter()
                    .min_by(|a, b| at(*a).total_cmp(&at(*b)))
                    .expect("three");
                    self.rot = down_with_closing(phi);
                    self.go(PlacePhase::Retreat);
                    return self.step(scene, m);
                }
                Out::Act(servo(m, &out, &self.rot, OPEN, 0.2))
            }
            PlacePhase::Retreat => {
                let turned = self.side.is_none() || rot_err(m, &self.rot) < 0.1;
                let limit = if self.side.is_some() { 50 } else { 30 };
                if (dist(m, &self.retreat_to) < 0.015 && turned) || self.t > limit {
                    return Out::Done { held: None };
                }
                Out::Act(servo(m, &self.retreat_to, &self.rot, OPEN, 0.4))
            }
        }
    }
}

/// Where in region box `b` to put object `i` when it is the `slot`-th of `slots` objects
/// going there: slots side by side along the box axis with the most room, each a free
/// spot if one exists.
fn slot_point(m: &Model, i: usize, b: &Obb, slot: usize, slots: usize) -> V3 {
    let c = b.center();
    let yaw_b = geometry::yaw_of(&b.pose.rotation);
    let oyaw = geometry::yaw_of(&m.poses[i].rotation);
    let (ex, ey) = footprint(m, i, oyaw);
    let ax = b.pose.rotation * Vector3::x();
    let ay = b.pose.rotation * Vector3::y();
    let _ = yaw_b;
    // Object extent along each box axis.
    let along = |a: &V3| {
        let u = Vector3::new(oyaw.cos(), oyaw.sin(), 0.0);
        let n = Vector3::new(-u.y, u.x, 0.0);
        (a.dot(&u)).abs() * ex + (a.dot(&n)).abs() * ey
    };
    let mut p = c;
    if slots > 1 {
        let (wx, wy) = (along(&ax), along(&ay));
        let (hx, hy) = (b.half.x, b.half.y);
        let slack_x = hx - (slots - 1) as f64 * (wx + 0.008) / 2.0;
        let slack_y = hy - (slots - 1) as f64 * (wy + 0.008) / 2.0;
        let (axis, w, h) = if slack_x >= slack_y {
            (ax, wx, hx)
        } else {
            (ay, wy, hy)
        };
        // Neighbours 2.5 cm apart where the box has the room: a held object swings a
        // little as it is lowered past the one already there.
        let spacing = (w + 0.025)
            .max(2.0 * h / slots as f64)
            .min(2.0 * (h - 0.004) / (slots - 1) as f64);
        let off = (slot as f64 - (slots - 1) as f64 / 2.0) * spacing;
        p = c + axis * off;
    }
    p
}

/// The point of region box `b` nearest `start` where object `i` can be lowered in from
/// above: the object's footprint as it hangs now (a bowl held at its rim hangs tilted and
/// covers more than when it stands) clear of everything over the region's floor (a
/// cabinet's body over the back of a pulled-out drawer, the handle of the drawer above) and
/// of the walls. `start` if it is free; the point with the most clearance if none is; `start`
/// if every point is covered (a container entered sideways).
fn open_point(m: &Model, i: usize, b: &Obb, start: V3, foot: (V3, V3)) -> V3 {
    let (dlo, dhi) = foot;
    let floor = b.center().z - b.aabb_half().z;
    let overhead = |w: &model::WBox| w.lo.z > floor + 0.02;
    let wall = |w: &model::WBox| w.lo.z <= floor + 0.02 && w.hi.z > floor + 0.02;
    // Signed horizontal gap between the object's footprint with its origin at `c` and the
    // nearest box selected by `sel` (negative: the overlap, along the axis where it is
    // least), so that where nothing is free the point of least overlap is found.
    let gap = |c: &V3, sel: &dyn Fn(&model::WBox) -> bool| {
        let (fl, fh) = (c + dlo, c + dhi);
        m.boxes
            .iter()
            .filter(|w| w.entity != i && sel(w))
            .map(|w| {
                let sx = (w.lo.x - fh.x).max(fl.x - w.hi.x);
                let sy = (w.lo.y - fh.y).max(fl.y - w.hi.y);
                if sx <= 0.0 && sy <= 0.0 {
                    sx.max(sy)
                } else {
                    (sx.max(0.0).powi(2) + sy.max(0.0).powi(2)).sqrt()
                }
            })
            .fold(f64::INFINITY, f64::min)
    };
    // Room wanted around the footprint: a swinging object needs some.
    const SPARE: f64 = 0.015;
    let both = |w: &model::WBox| overhead(w) || wall(w);
    if gap(&start, &both) >= SPARE {
        return start;
    }
    let mut cands: Vec<(f64, f64, V3)> = Vec::new();
    let n = 24;
    for u in 0..=n {
        for v in 0..=n {
            let l = V3::new(
                b.half.x * (2.0 * u as f64 / n as f64 - 1.0),
                b.half.y * (2.0 * v as f64 / n as f64 - 1.0),
                0.0,
            );
            let c = (b.pose * Point3::from(l)).coords;
            let c = V3::new(c.x, c.y, start.z);
            // Under a cover at the point itself: no way in from above here.
            let covered = m.boxes.iter().any(|w| {
                w.entity != i
                    && overhead(w)
                    && c.x >= w.lo.x
                    && c.x <= w.hi.x
                    && c.y >= w.lo.y
                    && c.y <= w.hi.y
            });
            if !covered {
                cands.push((gap(&c, &both), (c - start).norm(), c));
            }
        }
    }
    // The nearest point with the room wanted, or as much room as there is anywhere.
    let most = cands.iter().map(|c| c.0).fold(f64::NEG_INFINITY, f64::max);
    let want = most.min(SPARE) - 1e-4;
    let best = cands
        .iter()
        .filter(|c| c.0 >= want)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|c| c.2);
    if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
        eprintln!(
            "open_point start {:.3?} foot {:.3?}..{:.3?} most room {most:.4} -> {:?}",
            start.as_slice(),
            dlo.xy().as_slice(),
            dhi.xy().as_slice(),
            best.map(|c| (c.x, c.y))
        );
    }
    if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
        if let Some(c) = best {
            let (fl, fh) = (c + dlo, c + dhi);
            for w in m.boxes.iter().filter(|w| w.entity != i && both(w)) {
                let sx = (w.lo.x - fh.x).max(fl.x - w.hi.x);
                let sy = (w.lo.y - fh.y).max(fl.y - w.hi.y);
                if sx < 0.02 && sy < 0.02 {
                    eprintln!(
                        "  near {} part {} lo {:.3?} hi {:.3?} sx {sx:.3} sy {sy:.3}",
                        m.entities[w.entity].name,
                        w.part,
                        w.lo.as_slice(),
                        w.hi.as_slice()
                    );
                }
            }
        }
    }
    best.unwrap_or(start)
}

/// World box of entity `i` after turning it by `q` about the point `about`.
fn turned_extent(m: &Model, i: usize, about: &V3, q: &Quat) -> (V3, V3) {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for b in m.boxes_of(i) {
        for c in b.obb.corners() {
            let c = about + q * (c - about);
            lo = lo.inf(&c);
            hi = hi.sup(&c);
        }
    }
    if !lo.x.is_finite() {
        let p = m.poses[i].translation.vector;
        return (p, p);
    }
    (lo, hi)
}

/// Radius of the part of entity `i` within 1 cm of its bottom (what it will stand on).
fn bottom_radius(m: &Model, i: usize) -> f64 {
    let (lo, _) = m.aabb(i);
    let o = m.poses[i].translation.vector;
    let mut r: f64 = 0.0;
    for b in m.boxes_of(i).filter(|b| b.lo.z <= lo.z + 0.01) {
        for c in b.obb.corners() {
            if c.z <= lo.z + 0.01 {
                r = r.max((c - o).xy().norm());
            }
        }
    }
    r.max(0.01)
}

/// Extents of entity `i`'s boxes relative to its origin along the horizontal unit `u`
/// (`.x`), the horizontal normal to it (`.y`, `u` turned a quarter turn left) and the
/// vertical (`.z`): the lowest and the highest corner on each.
fn extents_along(m: &Model, i: usize, u: &V3) -> (V3, V3) {
    let n = Vector3::new(-u.y, u.x, 0.0);
    let o = m.poses[i].translation.vector;
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for bx in m.boxes_of(i) {
        for corner in bx.obb.corners() {
            let corner = corner - o;
            let p = V3::new(corner.dot(u), corner.dot(&n), corner.z);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
    }
    (lo, hi)
}

/// Footprint extents of entity `i` along its own yaw axes.
fn footprint(m: &Model, i: usize, yaw: f64) -> (f64, f64) {
    let (lo, hi) = extents_along(m, i, &Vector3::new(yaw.cos(), yaw.sin(), 0.0));
    (hi.x - lo.x, hi.y - lo.y)
}

fn fits_rotated(ex: f64, ey: f64, oyaw: f64, byaw: f64, bx: f64, by: f64) -> bool {
    let d = geometry::wrap(oyaw - byaw);
    let (c, s) = (d.cos().abs(), d.sin().abs());
    let wx = c * ex + s * ey;
    let wy = s * ex + c * ey;
    wx / 2.0 <= bx + 1e-3 && wy / 2.0 <= by + 1e-3
}

// ------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
enum PushPhase {
    Approach,
    Push,
    Retreat,
}

pub struct Push {
    obj: String,
    target: String,
    phase: PushPhase,
    t: u32,
    zt: f64,
    retreat_to: V3,
    /// The push direction's turn from the straight line to the goal (rad): where the
    /// straight push would put the hand into a fixture, the object is pushed at an angle
    /// (re-chosen as it moves, so the path bends toward the goal).
    turn: f64,
    /// Control steps since `turn` was chosen, and where the object was then.
    since_turn: u32,
    turn_from: V3,
}

impl Push {
    fn new(obj: String, target: String) -> Push {
        Push {
            obj,
            target,
            phase: PushPhase::Approach,
            t: 0,
            zt: 0.0,
            retreat_to: V3::zeros(),
            turn: 0.0,
            since_turn: 0,
            turn_from: V3::zeros(),
        }
    }

    /// The smallest turn of the push direction (0, ±20°, ... ±80°) whose pusher spot the
    /// closed gripper can reach at the push height without meeting anything but the object,
    /// and along which the object's next 5 cm are clear of other things on the table.
    /// `avoid`: a turn that just stalled (skipped).
    fn choose_turn(m: &Model, i: usize, goal: &V3, push_z: f64, avoid: Option<f64>) -> f64 {
        let (lo, hi) = m.aabb(i);
        let r = 0.8 * ((hi.x - lo.x).min(hi.y - lo.y) / 2.0);
        let o = m.poses[i].translation.vector;
        let mut spot_only = None;
        for k in 0..9 {
            let mag = ((k + 1) / 2) as f64 * 20f64.to_radians();
            let turn = if k % 2 == 1 { mag } else { -mag };
            if avoid.is_some_and(|a| (a - turn).abs() < 1e-6) {
                continue;
            }
            let (p, d, q) = Self::pusher(m, i, goal, push_z, 0.0, turn);
            let phi = model::closing_angle(&q);
            let floor = m.gripper_floor([p.x, p.y], [phi.cos(), phi.sin()], 0.0, &[i], 0.003);
            if floor > push_z + 0.004 {
                continue;
            }
            spot_only.get_or_insert(turn);
            let ahead = o + d * 0.05;
            // What blocks the way: fixtures, and objects no lighter than the pushed one
            // (a lighter one is shoved along).
            let mass = |k: usize| m.entities[k].cat.and_then(|c| c.mass).unwrap_or(1.0);
            let own = mass(i);
            let blocked = m
                .height_at(
                    &model::disc([ahead.x, ahead.y], r),
                    |b| {
                        b.entity != i
                            && !m.entities[b.entity].arena
                            && (m.entities[b.entity].fixture || mass(b.entity) >= own)
                    },
                    f64::INFINITY,
                )
                .is_some_and(|z| z > lo.z.max(m.surface_z) + 0.004);
            if !blocked {
                return turn;
            }
        }
        spot_only.unwrap_or(0.0)
    }

    /// The pusher's TCP position behind the object for pushing it toward `goal` (the
    /// direction turned by `turn`), and the push direction.
    fn pusher(
        m: &Model,
        i: usize,
        goal: &V3,
        push_z: f64,
        press: f64,
        turn: f64,
    ) -> (V3, V3, Quat) {
        let o = m.poses[i].translation.vector;
        let mut d = (goal - o).xy();
        if d.norm() < 1e-6 {
            d = nalgebra::Vector2::new(1.0, 0.0);
        }
        let d = nalgebra::Rotation2::new(turn) * d;
        let d = Vector3::new(d.x, d.y, 0.0).normalize();
        // Object half extent along d at the push height.
        let ext = (-extents_along(m, i, &d).0.x).max(0.0);
        // The closing axis across the push. The hand pitched back over the object, the
        // finger tips trailing: the hand and wrist then keep off whatever stands behind the
        // object (a cabinet's front and its handles), and the fingers' front faces lean
        // down onto the object's edge, so a sloped rim is held down rather than climbed
        // (upright fingers tipped plates up and over obstacles).
        let phi = d.y.atan2(d.x) + std::f64::consts::FRAC_PI_2;
        let phi = model::nearest_closing(phi, model::closing_angle(&m.tcp.rotation));
        let q = model::down_pitched(phi, [-d.x, -d.y], PUSH_PITCH);
        let p = o - d * (ext + FINGER_HALF[0] + 0.004 - press);
        (Vector3::new(p.x, p.y, push_z), d, q)
    }

    fn step(&mut self, scene: &Scene, m: &Model) -> Out {
        let Some(i) = m.index(&self.obj) else {
            return Out::GiveUp;
        };
        let Some(tgt) = resolve_target(scene, m, &self.target, false) else {
            return Out::GiveUp;
        };
        self.t += 1;
        let (lo, _) = m.aabb(i);
        let push_z = lo.z.max(m.surface_z) + 0.0125;
        let goal = tgt.point;
        if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
            eprintln!(
                "push {:?} t {} turn {:.2} obj {:.3?} goal {:.3?} tcp {:.3?} region {:?}",
                self.phase,
                self.t,
                self.turn,
                m.poses[i].translation.vector.as_slice(),
                goal.as_slice(),
                m.tcp.translation.vector.as_slice(),
                tgt.region.map(|b| (b.center(), b.half))
            );
        }
        match self.phase {
            PushPhase::Approach => {
                if self.t == 1 {
                    self.turn = Self::choose_turn(m, i, &goal, push_z, None);
                }
                let (p, _, q) = Self::pusher(m, i, &goal, push_z, 0.0, self.turn);
                if self.t == 1 {
                    let tcp = m.tcp.translation.vector;
                    self.zt = (path_top(m, &tcp, &p, 0.05, &[]) + TIP + 0.04).max(push_z + 0.06);
                }
                if dist(m, &p) < 0.006 || self.t > 120 {
                    self.go(PushPhase::Push);
                    return self.step(scene, m);
                }
                let w = travel(m, &p, self.zt);
                Out::Act(servo(m, &w, &q, CLOSE, 0.6))
            }
            PushPhase::Push => {
                let o = m.poses[i].translation.vector;
                let inside = match &tgt.region {
                    Some(b) => {
                        let l = b.local(&o);
                        l.x.abs() <= b.half.x - 0.012_f64.min(b.half.x * 0.4)
                            && l.y.abs() <= b.half.y - 0.012_f64.min(b.half.y * 0.4)
                    }
                    None => (goal - o).xy().norm() < 0.015,
                };
                if inside || self.t > 200 {
                    let p = m.tcp.translation.vector;
                    self.retreat_to = Vector3::new(p.x, p.y, p.z + 0.08);
                    self.go(PushPhase::Retreat);
                    return self.step(scene, m);
                }
                // A turned push bends back toward the straight line once that is free; a
                // push that stalls (the object blocked) tries another direction.
                self.since_turn += 1;
                if self.since_turn == 1 {
                    self.turn_from = o;
                }
                if self.since_turn > 25 && (o - self.turn_from).xy().norm() < 0.005 {
                    self.turn = Self::choose_turn(m, i, &goal, push_z, Some(self.turn));
                    self.since_turn = 0;
                } else if self.turn != 0.0
                    && self.since_turn > 15
                    && self.since_turn.is_multiple_of(5)
                {
                    let t = Self::choose_turn(m, i, &goal, push_z, None);
                    if t.abs() < self.turn.abs() {
                        self.turn = t;
                        self.since_turn = 0;
                    }
                }
                let (p, d, q) = Self::pusher(m, i, &goal, push_z, 0.015, self.turn);
                // Re-position behind the object if it drifted sideways (from above when
                // far off, so as not to drag it along).
                let tcp = m.tcp.translation.vector;
                let lateral = (tcp - p) - d * (tcp - p).dot(&d);
                let target = if lateral.norm() > 0.02 {
                    Self::pusher(m, i, &goal, push_z, 0.0, self.turn).0 - d * 0.02
                } else {
                    p
                };
                Out::Act(servo(m, &target, &q, CLOSE, 0.12))
            }
            PushPhase::Retreat => {
                if dist(m, &self.retreat_to) < 0.015 || self.t > 30 {
                    return Out::Done { held: None };
                }
                Out::Act(servo(
                    m,
                    &self.retreat_to,
                    &m.tcp.rotation.clone(),
                    CLOSE,
                    0.3,
                ))
            }
        }
    }

    fn go(&mut self, p: PushPhase) {
        self.phase = p;
        self.t = 0;
    }
}

// ------------------------------------------------------------------------------------------

/// Which joint of which entity a target name denotes, and the thresholds.
pub(super) fn joint_target(scene: &Scene, m: &Model, name: &str) -> Option<(usize, usize)> {
    if let Some(i) = m.index(name) {
        let cat = m.entities[i].cat?;
        return if cat.joints.is_empty() {
            None
        } else {
            Some((i, 0))
        };
    }
    let r = scene.region(name)?;
    let i = m.index(&r.target)?;
    let cat = m.entities[i].cat?;
    let j = cat.sites.get(&r.local)?.joint.as_deref()?;
    Some((i, cat.joint_index(j)?))
}

/// Whether drawer `k` of entity `i`, moved to joint value `goal`, has a box over the
/// footprint `lo..hi` (widened by `margin`) and above its bottom.
fn drawer_over(m: &Model, i: usize, k: usize, goal: f64, lo: V3, hi: V3, margin: f64) -> bool {
    let Some(spec) = m.entities[i].cat.and_then(|c| c.joints.get(k)) else {
        return false;
    };
    let axis = m.poses[i].rotation * V3::new(spec.axis[0], spec.axis[1], spec.axis[2]);
    let shift = axis * (goal - m.joints[i][k]);
    m.boxes
        .iter()
        .filter(|b| b.entity == i && b.part == k + 1)
        .any(|b| {
            let (bl, bh) = (b.lo + shift, b.hi + shift);
            bl.x < hi.x + margin
                && bh.x > lo.x - margin
                && bl.y < hi.y + margin
                && bh.y > lo.y - margin
                && bl.z > lo.z
        })
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum ArtPhase {
    Approach,
    Engage,
    Close,
    Move,
    Release,
    Back,
    Up,
}

/// Drawers (slide joints): pinch the handle with a horizontal hand and pull, or push the
/// handle's front. Hinges (doors, knobs): push a lever point along its arc.
pub struct Articulate {
    target: String,
    /// Move the joint toward its "open"/"on" side (true) or "closed"/"off" side.
    open: bool,
    /// Threshold names ("open"/"close" or "turnon"/"turnoff").
    which: &'static str,
    phase: ArtPhase,
    t: u32,
    zt: f64,
    last_open: f64,
    stable: u32,
    back_to: V3,
    rot: Quat,
    /// Which way the closing axis of a horizontal hand points (+1 up, -1 down).
    up: f64,
    /// Open a drawer as far as it goes, not just past the threshold.
    full: bool,
    /// Steps spent over a door's or knob's pre-contact point with the hand not turning
    /// there, and whether the closing axis was flipped half a turn for it (the wrist at
    /// its limit the one way).
    stuck: u32,
    flip: bool,
}

impl Articulate {
    pub fn new(target: String, open: bool, which: &'static str) -> Articulate {
        Articulate {
            target,
            open,
            which,
            phase: ArtPhase::Approach,
            t: 0,
            zt: 0.0,
            last_open: 1.0,
            stable: 0,
            back_to: V3::zeros(),
            rot: Quat::identity(),
            up: 1.0,
            full: false,
            stuck: 0,
            flip: false,
        }
    }

    fn go(&mut self, p: ArtPhase) {
        self.phase = p;
        self.t = 0;
    }

    /// The goal joint value and whether the joint is already past it.
    fn goal(&self, m: &Model, i: usize, k: usize) -> Option<(f64, bool)> {
        let cat = m.entities[i].cat?;
        let t: Threshold = cat.threshold(self.which)?;
        let q = m.joints[i].get(k).copied()?;
        let [lo, hi] = cat.joints[k].range;
        // A drawer to be widened is opened as far as it goes (the room a bowl needs to be
        // lowered in past the drawer above); everything else a margin past the threshold,
        // inside the joint range.
        // A door to be widened goes most of the way to its stop (pressed onto the stop, a
        // door springs back).
        let full = self.full && self.open;
        let stop = if cat.joints[k].is_slide() {
            0.004
        } else {
            0.15
        };
        let goal = match t {
            Threshold::Lt(_) | Threshold::Le(_) if full => lo + stop,
            Threshold::Gt(_) | Threshold::Ge(_) if full => hi - stop,
            Threshold::Lt(v) | Threshold::Le(v) => {
                (v - 0.1 * (v - lo).abs().max(0.01)).max(lo + 0.002)
            }
            Threshold::Gt(v) | Threshold::Ge(v) => {
                (v + 0.1 * (hi - v).abs().max(0.01)).min(hi - 0.002)
            }
        };
        let slack = if cat.joints[k].is_slide() {
            0.003
        } else {
            0.05
        };
        let done = match t {
            Threshold::Lt(_) | Threshold::Le(_) if full => q <= goal + slack,
            Threshold::Gt(_) | Threshold::Ge(_) if full => q >= goal - slack,
            Threshold::Lt(_) | Threshold::Le(_) => q <= goal + 0.5 * (t.value() - goal),
            Threshold::Gt(_) | Threshold::Ge(_) => q >= goal - 0.5 * (goal - t.value()),
        };
        Some((goal, done && t.holds(q)))
    }

    /// Whether the joint that `target` names is past this skill's threshold now.
    pub fn holds_now(&self, scene: &Scene, m: &Model) -> Option<bool> {
        let (i, k) = joint_target(scene, m, &self.target)?;
        let t = m.entities[i].cat?.threshold(self.which)?;
        Some(t.holds(*m.joints[i].get(k)?))
    }

    /// For a drawer (a slide joint) that `target` names and that is not pulled out as far
    /// as it goes: the skill pulling it out fully, the drawer's entity and joint, and the
    /// joint value it goes to.
    fn full_pull(
        scene: &Scene,
        m: &Model,
        target: &str,
    ) -> Option<(Articulate, usize, usize, f64)> {
        let (i, k) = joint_target(scene, m, target)?;
        if !m.entities[i].cat?.joints[k].is_slide() {
            return None;
        }
        let mut art = Articulate::new(target.to_string(), true, "open");
        art.full = true;
        let (goal, done) = art.goal(m, i, k)?;
        (!done).then_some((art, i, k, goal))
    }

    /// If `target` names a drawer (a region on a slide joint) that is not pulled out as
    /// far as it goes, the skill that pulls it out (run before an object is put in it).
    pub fn widen_drawer(
        scene: &Scene,
        m: &Model,
        target: &str,
        object: &str,
    ) -> Option<Articulate> {
        if m.index(target).is_some() {
            return None;
        }
        let (art, i, k, goal) = Self::full_pull(scene, m, target)?;
        // Not if the drawer pulled out further would come over the object to be picked
        // (the wrist could no longer get down to it).
        if let Some(j) = m.index(object) {
            let (olo, ohi) = m.aabb(j);
            if drawer_over(m, i, k, goal, olo, ohi, 0.0) {
                return None;
            }
        }
        Some(art)
    }

    /// Before drawer `target` is opened for `object` that a later step puts in it: if the
    /// drawer pulled out would come over the object (the hand could then no longer get down
    /// to it), the object moved aside first to a free spot of the table nearby, clear of
    /// the drawer's swept footprint. `None` if there is no need or no such spot.
    pub fn clear_from_under(
        scene: &Scene,
        m: &Model,
        target: &str,
        object: &str,
    ) -> Option<PickPlace> {
        let (_, i, k, goal) = Self::full_pull(scene, m, target)?;
        let j = m.index(object)?;
        let (olo, ohi) = m.aabb(j);
        // Room for the hand beside the object's rim.
        let over = |lo: V3, hi: V3| drawer_over(m, i, k, goal, lo, hi, 0.04);
        let debug = std::env::var_os("NSVLA_EXPERT_DEBUG").is_some();
        if debug {
            eprintln!(
                "clear_from_under {object}: drawer goal {goal:.3} over {}",
                over(olo, ohi)
            );
        }
        if !over(olo, ohi) {
            return None;
        }
        let p0 = m.poses[j].translation.vector;
        let (lo_off, hi_off) = (olo - p0, ohi - p0);
        let r = ((ohi - olo).x.max((ohi - olo).y) / 2.0).max(0.02);
        let (tlo, thi) = m.aabb(m.arena);

        // (An arena without collision boxes of its own: the arm's reach decides.)
        let on_table = |p: &V3| {
            (thi - tlo).x <= 0.0
                || (p.x > tlo.x + r + 0.05
                    && p.x < thi.x - r - 0.05
                    && p.y > tlo.y + r + 0.05
                    && p.y < thi.y - r - 0.05)
        };
        let mut best: Option<(f64, V3)> = None;
        for step in 1..=8 {
            let dist = 0.03 * step as f64;
            for a in 0..16 {
                let th = a as f64 * std::f64::consts::TAU / 16.0;
                let p = p0 + Vector3::new(th.cos(), th.sin(), 0.0) * dist;
                if !on_table(&p) || over(p + lo_off, p + hi_off) {
                    continue;
                }
                // Nothing else there, nor under the drawer as it is now.
                let free = m
                    .height_at(
                        &model::disc([p.x, p.y], r + 0.015),
                        |b| b.entity != j && !m.entities[b.entity].arena,
                        f64::INFINITY,
                    )
                    .is_none();
                if !free {
                    continue;
                }
                let above = geometry::Iso::from_parts(
                    Vector3::new(p.x, p.y, ohi.z + 0.05).into(),
                    m.tcp.rotation,
                );
                let cost = dist + 10.0 * m.reach_cost(&above);
                if best.is_none_or(|(c, _)| cost < c) {
                    best = Some((cost, p));
                }
            }
            if best.is_some() {
                break;
            }
        }
        if debug {
            eprintln!("clear_from_under {object}: spot {:.3?}", best.map(|b| b.1));
        }
        let (_, p) = best?;
        let mut place = Place::new(object.to_string(), String::new(), false);
        place.fixed = Some(p);
        Some(PickPlace {
            pick: Some(Pick::new(object.to_string())),
            place,
            drops: 0,
        })
    }

    /// Before an object is slid into side-entry region `target` (a microwave's cavity):
    /// its container's door swung open most of the way, so that the arm reaching in
    /// passes clear of it. `None` if there is no door or it is open that far already.
    pub fn widen_door(scene: &Scene, m: &Model, target: &str) -> Option<Articulate> {
        side_entry(scene, m, target)?;
        let r = scene.region(target)?;
        let i = m.index(&r.target)?;
        let cat = m.entities[i].cat?;
        if cat.joints.len() != 1 || cat.joints[0].is_slide() {
            return None;
        }
        let mut art = Articulate::new(r.target.clone(), true, "open");
        art.full = true;
        let (_, done) = art.goal(m, i, 0)?;
        (!done).then_some(art)
    }

    fn step(&mut self, scene: &Scene, m: &Model) -> Out {
        let Some((i, k)) = joint_target(scene, m, &self.target) else {
            return Out::GiveUp;
        };
        let Some(cat) = m.entities[i].cat else {
            return Out::GiveUp;
        };
        let Some((goal, done)) = self.goal(m, i, k) else {
            return Out::GiveUp;
        };
        let spec = &cat.joints[k];
        self.t += 1;
        if spec.is_slide() {
            self.drawer(m, i, k, goal, done)
        } else {
            self.hinge(m, i, k, goal, done)
        }
    }

    fn drawer(&mut self, m: &Model, i: usize, k: usize, goal: f64, done: bool) -> Out {
        let cat = m.entities[i].cat.expect("checked");
        let spec = &cat.joints[k];
        let axis_w =
            m.poses[i].rotation * V3::new(spec.axis[0], spec.axis[1], spec.axis[2]).normalize();
        let a = Vector3::new(axis_w.x, axis_w.y, 0.0).normalize(); // into the cabinet
        let q = m.joints[i][k];
        // The handle: the part's box farthest out (against the axis).
        let handle = m
            .boxes
            .iter()
            .filter(|b| b.entity == i && b.part == k + 1)
            .min_by(|x, y| x.obb.center().dot(&a).total_cmp(&y.obb.center().dot(&a)));
        let Some(h) = handle else { return Out::GiveUp };
        let hc = h.obb.center();
        let depth = h.obb.half_along(&a);
        // Of the two horizontal hands (closing axis up or down), the one the arm reaches.
        if self.phase == ArtPhase::Approach && self.t <= 1 {
            let p = hc - a * 0.09;
            let c1 = m.reach_cost(&geometry::Iso::from_parts(
                nalgebra::Translation3::from(p),
                horizontal_up([a.x, a.y], 1.0),
            ));
            let c2 = m.reach_cost(&geometry::Iso::from_parts(
                nalgebra::Translation3::from(p),
                horizontal_up([a.x, a.y], -1.0),
            ));
            self.up = if c1 <= c2 { 1.0 } else { -1.0 };
        }
        // Pull: pinch the bar's middle with a horizontal hand. Push: press the bar's front
        // with the side of the closed fingers, the hand pointing down (a horizontal hand is
        // ~19 cm tall across its fingers and cannot get down to a bottom drawer).
        let (rot, engage, pre) = if self.open {
            let rot = horizontal_up([a.x, a.y], self.up);
            (rot, hc, hc - a * 0.09)
        } else {
            let phi = model::nearest_closing(
                a.y.atan2(a.x) + std::f64::consts::FRAC_PI_2,
                model::closing_angle(&m.tcp.rotation),
            );
            // Pitched forward: the fingers' lower front edge leads the hand by `lead`, and
            // the wrist (a 4.5 cm capsule above the hand) stays clear of the handle of the
            // drawer above.
            let rot = model::down_pitched(phi, [a.x, a.y], PUSH_PITCH);
            let lead = TIP * PUSH_PITCH.sin() + FINGER_HALF[0] * PUSH_PITCH.cos();
            let mut e = hc - a * (depth + lead + 0.004);
            // Finger tips clear of the table and of the cabinet's other parts.
            let part = k + 1;
            let floor = m.gripper_floor_where(
                [e.x, e.y],
                [phi.cos(), phi.sin()],
                0.0,
                |b| !(b.entity == i && b.part == part),
                0.004,
            );
            e.z = e.z.max(floor);
            (rot, e, e - a * 0.04)
        };
        self.rot = rot;
        if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
            eprintln!(
                "drawer {:?} t {} q {q:.3} goal {goal:.3} hc {:.3?} engage {:.3?} tcp {:.3?}",
                self.phase,
                self.t,
                hc.as_slice(),
                engage.as_slice(),
                m.tcp.translation.vector.as_slice()
            );
        }
        match self.phase {
            ArtPhase::Approach => {
                if done && self.t == 1 {
                    return Out::Done { held: None };
                }
                if self.t == 1 {
                    let tcp = m.tcp.translation.vector;
                    self.zt = (path_top(m, &tcp, &pre, 0.05, &[]) + 0.06)
                        .max(pre.z)
                        .max(tcp.z);
                }
                // Turn the hand while high, then come in level with the handle.
                let w = if rot_err(m, &rot) > 0.2 {
                    Vector3::new(
                        m.tcp.translation.vector.x,
                        m.tcp.translation.vector.y,
                        self.zt,
                    )
                } else {
                    travel(m, &pre, self.zt)
                };
                if dist(m, &pre) < 0.01 && rot_err(m, &rot) < 0.05 {
                    self.go(ArtPhase::Engage);
                    return self.step_again(m, i, k, goal, done);
                }
                if self.t > 160 {
                    return Out::GiveUp;
                }
                let g = if self.open { grip_for(0.02) } else { CLOSE };
                Out::Act(servo(m, &w, &rot, g, 0.6))
            }
            ArtPhase::Engage => {
                let g = if self.open { grip_for(0.02) } else { CLOSE };
                if dist(m, &engage) < 0.004 || self.t > 40 {
                    if self.open {
                        self.last_open = m.gripper;
                        self.stable = 0;
                        self.go(ArtPhase::Close);
                    } else {
                        self.go(ArtPhase::Move);
                    }
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(m, &engage, &rot, g, 0.12))
            }
            ArtPhase::Close => {
                if (m.gripper - self.last_open).abs() < 0.0008 {
                    self.stable += 1;
                } else {
                    self.stable = 0;
                }
                self.last_open = m.gripper;
                if (self.t >= 4 && self.stable >= 2) || self.t > 16 {
                    self.go(ArtPhase::Move);
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(m, &engage, &rot, CLOSE, 0.05))
            }
            ArtPhase::Move => {
                if done || self.t > 120 {
                    self.go(ArtPhase::Release);
                    return self.step_again(m, i, k, goal, done);
                }
                // The engage point moves with the drawer: aim at where it will be at the goal,
                // pressing a little further when pushing.
                let dq = goal - q;
                let press = if self.open { 0.0 } else { 0.01 };
                let target = engage + axis_w * dq + a * press;
                Out::Act(servo(m, &target, &rot, CLOSE, 0.1))
            }
            ArtPhase::Release => {
                if self.t > 4 {
                    self.back_to = m.tcp.translation.vector - a * 0.07;
                    self.go(ArtPhase::Back);
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(
                    m,
                    &m.tcp.translation.vector.clone(),
                    &rot,
                    OPEN,
                    0.05,
                ))
            }
            ArtPhase::Back => {
                if dist(m, &self.back_to) < 0.01 || self.t > 25 {
                    self.back_to.z += 0.08;
                    self.go(ArtPhase::Up);
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(m, &self.back_to, &rot, OPEN, 0.2))
            }
            ArtPhase::Up => {
                if dist(m, &self.back_to) < 0.015 || self.t > 25 {
                    return Out::Done { held: None };
                }
                Out::Act(servo(m, &self.back_to, &rot, OPEN, 0.3))
            }
        }
    }

    fn step_again(&mut self, m: &Model, i: usize, k: usize, goal: f64, done: bool) -> Out {
        self.t += 1;
        let cat = m.entities[i].cat.expect("checked");
        if cat.joints[k].is_slide() {
            self.drawer(m, i, k, goal, done)
        } else {
            self.hinge(m, i, k, goal, done)
        }
    }

    /// Hinges: push the part's lever point around the hinge toward the goal angle.
    fn hinge(&mut self, m: &Model, i: usize, k: usize, goal: f64, done: bool) -> Out {
        let cat = m.entities[i].cat.expect("checked");
        let spec = &cat.joints[k];
        let pose = m.poses[i];
        let axis_w = pose.rotation * V3::new(spec.axis[0], spec.axis[1], spec.axis[2]).normalize();
        let pivot = (pose * Point3::new(spec.pos[0], spec.pos[1], spec.pos[2])).coords;
        let q = m.joints[i][k];
        let sign = if goal > q { 1.0 } else { -1.0 };
        // Lever: for a door, the big panel; for a knob, its tallest box (the fin).
        let parts: Vec<&model::WBox> = m
            .boxes
            .iter()
            .filter(|b| b.entity == i && b.part == k + 1)
            .collect();
        let Some(lever) = parts.iter().max_by(|x, y| {
            let kx = (x.hi.z - x.lo.z) * (x.hi - x.lo).xy().norm();
            let ky = (y.hi.z - y.lo.z) * (y.hi - y.lo).xy().norm();
            kx.total_cmp(&ky)
        }) else {
            return Out::GiveUp;
        };
        // The point of the lever farthest from the axis, 70% of the way out.
        let c = lever.obb.center();
        let mut far = c;
        let mut fr = 0.0;
        for s in 0..8 {
            let sv = V3::new(
                if s & 1 == 0 { -1.0 } else { 1.0 },
                if s & 2 == 0 { -1.0 } else { 1.0 },
                if s & 4 == 0 { -1.0 } else { 1.0 },
            );
            let p = (lever.obb.pose * Point3::from(lever.obb.half.component_mul(&sv))).coords;
            let r = (p - pivot).xy().norm();
            if r > fr {
                fr = r;
                far = p;
            }
        }
        let radial = (far - pivot).xy();
        let rdir = Vector3::new(radial.x, radial.y, 0.0).normalize();
        let reach = 0.7 * fr.max(0.02);
        let contact = Vector3::new(pivot.x, pivot.y, 0.0) + rdir * reach;
        // Direction the contact point moves for the joint moving toward the goal.
        let v = axis_w.cross(&rdir) * sign;
        let v = Vector3::new(v.x, v.y, 0.0).normalize();
        // Lever half thickness along v.
        let thick = lever.obb.half_along(&v);
        let standoff = thick + FINGER_HALF[0] + 0.004;
        let flip = if self.flip { std::f64::consts::PI } else { 0.0 };
        let phi =
            model::nearest_closing(rdir.y.atan2(rdir.x), model::closing_angle(&m.tcp.rotation))
                + flip;
        let rot = down_with_closing(phi);
        // Low enough to meet the lever, clear of everything else (other parts of the fixture,
        // the table) under the closed fingers.
        let spot = Vector3::new(contact.x, contact.y, 0.0) - v * standoff;
        let lever_part = k + 1;
        let floor = m.gripper_floor_where(
            [spot.x, spot.y],
            [phi.cos(), phi.sin()],
            0.0,
            |b| !(b.entity == i && b.part == lever_part),
            0.004,
        );
        let z = c.z.max(lever.lo.z + 0.01).max(floor);
        self.rot = rot;
        let behind = Vector3::new(contact.x, contact.y, z) - v * standoff;
        let pre = behind - v * 0.04;
        if std::env::var_os("NSVLA_EXPERT_DEBUG").is_some() {
            eprintln!("hinge q {q:.3} goal {goal:.3} pivot {:.3?} far {:.3?} contact {:.3?} v {:.3?} behind {:.3?} pre {:.3?} tcp {:.3?} rot_err {:.3} q {:.2?} zt {:.3} phase {:?} t {}", pivot.as_slice(), far.as_slice(), contact.as_slice(), v.as_slice(), behind.as_slice(), pre.as_slice(), m.tcp.translation.vector.as_slice(), rot_err(m, &rot), m.q.as_slice(), self.zt, self.phase, self.t);
        }
        match self.phase {
            ArtPhase::Approach | ArtPhase::Engage | ArtPhase::Close => {
                if done && self.t <= 1 {
                    return Out::Done { held: None };
                }
                if self.t == 1 {
                    let tcp = m.tcp.translation.vector;
                    self.zt = (path_top(m, &tcp, &pre, 0.05, &[]) + TIP + 0.04).max(z + 0.05);
                }
                if dist(m, &pre) < 0.008 && rot_err(m, &rot) < 0.06 {
                    self.go(ArtPhase::Move);
                    return self.step_again(m, i, k, goal, done);
                }
                if self.t > 160 {
                    return Out::GiveUp;
                }
                // Down beside the lever only with the hand turned as planned (a long hand
                // still turning sweeps into the door).
                let mut w = travel(m, &pre, self.zt);
                let tcp = m.tcp.translation.vector;
                if (tcp - pre).xy().norm() < 0.015 && rot_err(m, &rot) > 0.15 {
                    w = Vector3::new(pre.x, pre.y, tcp.z.max(self.zt));
                    self.stuck += 1;
                    if self.stuck == 15 {
                        self.flip = !self.flip;
                    }
                }
                Out::Act(servo(m, &w, &rot, CLOSE, 0.6))
            }
            ArtPhase::Move => {
                if done || self.t > 160 {
                    let p = m.tcp.translation.vector;
                    self.back_to = p - v * 0.04;
                    self.go(ArtPhase::Back);
                    return self.step_again(m, i, k, goal, done);
                }
                // Press into the lever and along the arc.
                let target = behind + v * 0.02;
                Out::Act(servo(m, &target, &rot, CLOSE, 0.1))
            }
            ArtPhase::Back => {
                if dist(m, &self.back_to) < 0.01 || self.t > 20 {
                    self.back_to.z += 0.08;
                    self.go(ArtPhase::Up);
                    return self.step_again(m, i, k, goal, done);
                }
                Out::Act(servo(m, &self.back_to, &rot, CLOSE, 0.2))
            }
            ArtPhase::Up | ArtPhase::Release => {
                if dist(m, &self.back_to) < 0.015 || self.t > 25 {
                    return Out::Done { held: None };
                }
                Out::Act(servo(m, &self.back_to, &rot, CLOSE, 0.3))
            }
        }
    }
}

// ------------------------------------------------------------------------------------------

/// Pick then place (a place whose object is not in the hand).
pub struct PickPlace {
    pick: Option<Pick>,
    place: Place,
    drops: u32,
}

impl PickPlace {
    fn step(&mut self, scene: &Scene, m: &Model) -> Out {
        if let Some(p) = &mut self.pick {
            match p.step(m) {
                Out::Done { .. } => self.pick = None,
                other => return other,
            }
        }
        self.place.step(scene, m)
    }
}

/// Grasp, turn a quarter turn about the vertical, put back down where it was.
pub struct Rotate {
    object: String,
    left: bool,
    pick: Option<Pick>,
    twist: Option<(u32, f64)>,
    put: Option<Place>,
    home: V3,
}

impl Rotate {
    fn step(&mut self, scene: &Scene, m: &Model) -> Out {
        if let Some(p) = &mut self.pick {
            match p.step(m) {
                Out::Done { .. } => {
                    self.pick = None;
                    self.twist = Some((0, geometry::yaw_of(&m.tcp.rotation)));
                }
                other => return other,
            }
        }
        if let Some((t, start)) = &mut self.twist {
            *t += 1;
            let want = *start + if self.left { 1.0 } else { -1.0 } * std::f64::consts::FRAC_PI_2;
            let now = geometry::yaw_of(&m.tcp.rotation);
            let err = geometry::wrap(want - now);
            if err.abs() > 0.05 && *t < 40 {
                let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), err) * m.tcp.rotation;
                return Out::Act(servo(m, &m.tcp.translation.vector.clone(), &q, CLOSE, 0.05));
            }
            self.twist = None;
            let mut put = Place::new(self.object.clone(), String::new(), false);
            put.fixed = Some(self.home);
            self.put = Some(put);
        }
        match &mut self.put {
            Some(p) => p.step(scene, m),
            None => Out::GiveUp,
        }
    }
}

/// A skill executing one task.
pub enum Skill {
    Pick(Pick),
    Place(Place),
    PickPlace(Box<PickPlace>),
    Push(Push),
    Articulate(Articulate),
    Rotate(Box<Rotate>),
}

/// A pick of `object` for a place into `into` (an inside-place's target): the handle is
/// grasped, the hand horizontal, where that place must enter from the side.
fn pick_for(scene: &Scene, m: &Model, object: String, into: Option<&str>) -> Pick {
    let mut p = Pick::new(object);
    p.prefer_handle = into.is_some_and(|t| side_entry(scene, m, t).is_some());
    p
}

impl Skill {
    /// The skill for `task`; `next` is the plan's following task (a pick looks ahead to
    /// the place it serves).
    pub fn new(
        task: Task,
        scene: &Scene,
        model: &Model,
        held: Option<String>,
        slot: (usize, usize),
        next: Option<&Task>,
    ) -> Skill {
        match task {
            Task::Pick { object } => {
                let into = match next {
                    Some(Task::Place {
                        object: o,
                        target,
                        inside: true,
                    }) if *o == object => Some(target.as_str()),
                    _ => None,
                };
                Skill::Pick(pick_for(scene, model, object, into))
            }
            Task::Place {
                object,
                target,
                inside,
            } => {
                let mut place = Place::new(object.clone(), target, inside);
                place.slot = slot.0;
                place.slots = slot.1;
                if held.as_deref() == Some(object.as_str()) {
                    Skill::Place(place)
                } else {
                    // Not in the hand (an earlier pick failed or the plan omits it): pick first.
                    let into = inside.then_some(place.target.as_str());
                    let pick = pick_for(scene, model, object, into);
                    Skill::PickPlace(Box::new(PickPlace {
                        pick: Some(pick),
                        place,
                        drops: 0,
                    }))
                }
            }
            Task::Push { object, target } => Skill::Push(Push::new(object, target)),
            Task::Open { target } => Skill::Articulate(Articulate::new(target, true, "open")),
            Task::Close { target } => Skill::Articulate(Articulate::new(target, false, "close")),
            Task::TurnOn { target } => Skill::Articulate(Articulate::new(target, true, "turnon")),
            Task::TurnOff { target } => {
                Skill::Articulate(Articulate::new(target, false, "turnoff"))
            }
            Task::Rotate { object, left } => {
                let home = model
                    .index(&object)
                    .map(|i| model.poses[i].translation.vector)
                    .unwrap_or_else(V3::zeros);
                Skill::Rotate(Box::new(Rotate {
                    object: object.clone(),
                    left,
                    pick: Some(Pick::new(object)),
                    twist: None,
                    put: None,
                    home,
                }))
            }
        }
    }

    pub fn phase_name(&self) -> &'static str {
        fn pick(p: &Pick) -> &'static str {
            match p.phase {
                PickPhase::Plan => "pick:plan",
                PickPhase::Approach => "pick:approach",
                PickPhase::Descend => "pick:descend",
                PickPhase::Close => "pick:close",
                PickPhase::Lift => "pick:lift",
                PickPhase::Retry => "pick:retry",
            }
        }
        fn place(p: &Place) -> &'static str {
            match p.phase {
                PlacePhase::Plan => "place:plan",
                PlacePhase::Lift => "place:lift",
                PlacePhase::Carry => "place:carry",
                PlacePhase::Lower => "place:lower",
                PlacePhase::Slide => "place:slide",
                PlacePhase::Release => "place:release",
                PlacePhase::Retreat => "place:retreat",
            }
        }
        match self {
            Skill::Pick(p) => pick(p),
            Skill::Place(p) => place(p),
            Skill::PickPlace(pp) => match &pp.pick {
                Some(p) => pick(p),
                None => place(&pp.place),
            },
            Skill::Push(p) => match p.phase {
                PushPhase::Approach => "push:approach",
                PushPhase::Push => "push:push",
                PushPhase::Retreat => "push:retreat",
            },
            Skill::Articulate(a) => match a.phase {
                ArtPhase::Approach => "articulate:approach",
                ArtPhase::Engage => "articulate:engage",
                ArtPhase::Close => "articulate:grip",
                ArtPhase::Move => "articulate:move",
                ArtPhase::Release => "articulate:release",
                ArtPhase::Back => "articulate:back",
                ArtPhase::Up => "articulate:up",
            },
            Skill::Rotate(r) => match (&r.pick, &r.twist) {
                (Some(p), _) => pick(p),
                (None, Some(_)) => "rotate:twist",
                _ => r.put.as_ref().map(place).unwrap_or("rotate:put"),
            },
        }
    }

    pub fn retries(&self) -> u32 {
        match self {
            Skill::Pick(p) => p.tries,
            Skill::PickPlace(pp) => pp.pick.as_ref().map(|p| p.tries).unwrap_or(0),
            _ => 0,
        }
    }

    pub fn step(&mut self, scene: &Scene, m: &Model) -> Out {
        // A dropped object is picked up again (a bounded number of times).
        let out = self.step_inner(scene, m);
        if let Out::Dropped = out {
            let (obj, target, inside, slot, slots, drops) = match self {
                Skill::Place(p) => (
                    p.obj.clone(),
                    p.target.clone(),
                    p.inside,
                    p.slot,
                    p.slots,
                    0,
                ),
                Skill::PickPlace(pp) => (
                    pp.place.obj.clone(),
                    pp.place.target.clone(),
                    pp.place.inside,
                    pp.place.slot,
                    pp.place.slots,
                    pp.drops,
                ),
                _ => return Out::GiveUp,
            };
            if drops >= 2 {
                return Out::GiveUp;
            }
            let pick = pick_for(scene, m, obj.clone(), inside.then_some(target.as_str()));
            let mut place = Place::new(obj, target, inside);
            place.slot = slot;
            place.slots = slots;
            *self = Skill::PickPlace(Box::new(PickPlace {
                pick: Some(pick),
                place,
                drops: drops + 1,
            }));
            return self.step_inner(scene, m);
        }
        out
    }

    fn step_inner(&mut self, scene: &Scene, m: &Model) -> Out {
        match self {
            Skill::Pick(p) => p.step(m),
            Skill::Place(p) => p.step(scene, m),
            Skill::PickPlace(pp) => pp.step(scene, m),
            Skill::Push(p) => p.step(scene, m),
            Skill::Articulate(a) => a.step(scene, m),
            Skill::Rotate(r) => r.step(scene, m),
        }
    }
}
