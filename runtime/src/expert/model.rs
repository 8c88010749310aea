//! The expert's picture of the world, rebuilt from each observation: the collision boxes of
//! every entity in world coordinates (from the catalog, the observed poses and joint
//! values), and queries on them (heights under a footprint, gripper clearance).
//!
//! Only the observation and static data (scene, catalog) are used, so the same model serves
//! any controller that sees the same observation.

use super::tuning::motion::{
    REACH_IK_ITERS, REACH_LIMIT_COST, REACH_LIMIT_MARGIN, REACH_ROT_WEIGHT,
};
use crate::obs::{ObjectObs, Observation};
use crate::sim::arm::{FINGER_HALF, FINGER_Z};
use crate::sim::catalog::{Catalog, Category, GeomShape};
use crate::sim::geometry::{self, quat_wxyz, Iso, Obb, Quat, V3};
use crate::sim::kinematics::TCP_OFFSET;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use nsvla_compiler::scene::model::Scene;

/// A collision box of an entity, in world coordinates.
#[derive(Clone, Debug)]
pub struct WBox {
    pub entity: usize,
    /// 0 for the root body, k + 1 for the part on joint k.
    pub part: usize,
    pub obb: Obb,
    pub lo: V3,
    pub hi: V3,
}

impl WBox {
    /// Height of the box's top surface above world point `(x, y)` (a vertical ray cast
    /// down onto the oriented box), if the vertical line through it meets the box.
    pub fn top_at(&self, x: f64, y: f64) -> Option<f64> {
        if x < self.lo.x || x > self.hi.x || y < self.lo.y || y > self.hi.y {
            return None;
        }
        let inv = self.obb.pose.inverse();
        let o = inv * Point3::new(x, y, self.hi.z + 1.0);
        let d = inv.rotation * Vector3::new(0.0, 0.0, -1.0);
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..3 {
            let h = self.obb.half[k];
            if d[k].abs() < 1e-12 {
                if o[k].abs() > h {
                    return None;
                }
            } else {
                let a = (-h - o[k]) / d[k];
                let b = (h - o[k]) / d[k];
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        if t0 > t1 {
            return None;
        }
        Some(self.hi.z + 1.0 - t0)
    }
}

/// Static information about one entity.
#[derive(Clone, Debug)]
pub struct EntityInfo {
    pub name: String,
    pub category: String,
    pub fixture: bool,
    pub cat: Option<&'static Category>,
    pub arena: bool,
}

pub fn obs_pose(o: &ObjectObs) -> Iso {
    pose_of(&o.pos, &o.quat)
}

pub fn tcp_pose(obs: &Observation) -> Iso {
    pose_of(&obs.proprio.ee_pos, &obs.proprio.ee_quat)
}

/// A pose from an observation's position and `[x, y, z, w]` quaternion.
fn pose_of(pos: &[f32; 3], xyzw: &[f32; 4]) -> Iso {
    let q = quat_wxyz([xyzw[3], xyzw[0], xyzw[1], xyzw[2]].map(f64::from));
    Iso::from_parts(
        Translation3::new(pos[0] as f64, pos[1] as f64, pos[2] as f64),
        q,
    )
}

/// World boxes of one entity at `pose` with joint values `joints`.
pub fn entity_boxes(cat: &Category, entity: usize, pose: &Iso, joints: &[f64]) -> Vec<WBox> {
    let mut out = Vec::new();
    for g in &cat.collision_geoms {
        let part = cat.joints.iter().position(|j| j.body == g.body);
        let body = match part {
            Some(k) => {
                geometry::joint_offset(&cat.joints[k], joints.get(k).copied().unwrap_or(0.0))
            }
            None => Iso::identity(),
        };
        let local = Iso::from_parts(
            Translation3::new(g.pos[0], g.pos[1], g.pos[2]),
            quat_wxyz(g.quat_wxyz),
        );
        let half = match g.shape {
            GeomShape::Box(h) => V3::new(h[0], h[1], h[2]),
            GeomShape::Capsule {
                radius,
                half_length,
            } => V3::new(radius, radius, half_length + radius),
        };
        let obb = Obb {
            pose: pose * body * local,
            half,
        };
        let a = obb.aabb_half();
        let c = obb.center();
        out.push(WBox {
            entity,
            part: part.map(|k| k + 1).unwrap_or(0),
            obb,
            lo: c - a,
            hi: c + a,
        });
    }
    out
}

/// The expert's model of the scene at one observation.
#[derive(Clone, Debug)]
pub struct Model {
    pub entities: Vec<EntityInfo>,
    pub poses: Vec<Iso>,
    pub joints: Vec<Vec<f64>>,
    pub boxes: Vec<WBox>,
    pub tcp: Iso,
    pub gripper: f64,
    /// Height of the arena surface.
    pub surface_z: f64,
    pub arena: usize,
    /// The arm's base pose (from the arena, as the simulator mounts it) and joint angles.
    pub base: Iso,
    pub q: crate::sim::kinematics::Joints,
}

impl Model {
    pub fn new(scene: &Scene, obs: &Observation) -> Model {
        let catalog = Catalog::get();
        let entities: Vec<EntityInfo> = obs
            .objects
            .iter()
            .map(|o| {
                let cat = catalog.category(&o.category);
                EntityInfo {
                    name: o.name.clone(),
                    category: o.category.clone(),
                    fixture: o.fixture,
                    cat,
                    arena: cat.is_some_and(|c| c.is_arena()),
                }
            })
            .collect();
        let _ = scene;
        let arena = entities.iter().position(|e| e.arena).unwrap_or(0);
        let surface_z = entities[arena]
            .cat
            .and_then(|c| c.surface_height)
            .unwrap_or(0.0);
        let poses: Vec<Iso> = obs.objects.iter().map(obs_pose).collect();
        let joints: Vec<Vec<f64>> = obs
            .objects
            .iter()
            .map(|o| o.joints.iter().map(|v| *v as f64).collect())
            .collect();
        let mut boxes = Vec::new();
        for (i, e) in entities.iter().enumerate() {
            if e.arena {
                continue;
            }
            match e.cat {
                Some(cat) if !cat.collision_geoms.is_empty() => {
                    boxes.extend(entity_boxes(cat, i, &poses[i], &joints[i]))
                }
                _ => {
                    // Unknown category: the simulator's generic box.
                    let h = if e.fixture {
                        V3::repeat(crate::sim::GENERIC_FIXTURE_HALF)
                    } else {
                        V3::repeat(crate::sim::GENERIC_OBJECT_HALF)
                    };
                    let obb = Obb {
                        pose: poses[i] * Translation3::new(0.0, 0.0, h.z),
                        half: h,
                    };
                    let a = obb.aabb_half();
                    boxes.push(WBox {
                        entity: i,
                        part: 0,
                        obb,
                        lo: obb.center() - a,
                        hi: obb.center() + a,
                    });
                }
            }
        }
        let base = entities[arena]
            .cat
            .map(|c| {
                let b = crate::sim::ArenaSpec::from_category(c).robot_base;
                Iso::translation(b.x, b.y, b.z)
            })
            .unwrap_or_else(Iso::identity);
        let q = crate::sim::kinematics::Joints::from_iterator(
            obs.proprio.joints.iter().map(|v| *v as f64),
        );
        Model {
            entities,
            poses,
            joints,
            boxes,
            tcp: tcp_pose(obs),
            gripper: obs.proprio.gripper as f64,
            surface_z,
            arena,
            base,
            q,
        }
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.entities.iter().position(|e| e.name == name)
    }

    /// World AABB of entity `i`.
    pub fn aabb(&self, i: usize) -> (V3, V3) {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for b in self.boxes.iter().filter(|b| b.entity == i) {
            lo = lo.inf(&b.lo);
            hi = hi.sup(&b.hi);
        }
        if !lo.x.is_finite() {
            let p = self.poses[i].translation.vector;
            return (p, p);
        }
        (lo, hi)
    }

    pub fn boxes_of(&self, i: usize) -> impl Iterator<Item = &WBox> {
        self.boxes.iter().filter(move |b| b.entity == i)
    }

    /// Highest box top among boxes whose footprint overlaps the rectangle `lo..hi` (xy),
    /// skipping entities in `skip`; the arena surface if none.
    pub fn height_under(&self, lo: [f64; 2], hi: [f64; 2], skip: &[usize]) -> f64 {
        let mut z = self.surface_z;
        for b in &self.boxes {
            if skip.contains(&b.entity) {
                continue;
            }
            if b.lo.x <= hi[0] && b.hi.x >= lo[0] && b.lo.y <= hi[1] && b.hi.y >= lo[1] {
                z = z.max(b.hi.z);
            }
        }
        z
    }

    /// Highest surface of the boxes selected by `keep` at any of `points` (exact for
    /// oriented boxes), counting only surfaces below `below`.
    pub fn height_at(
        &self,
        points: &[[f64; 2]],
        keep: impl Fn(&WBox) -> bool,
        below: f64,
    ) -> Option<f64> {
        let mut z: Option<f64> = None;
        for b in self.boxes.iter().filter(|b| keep(b)) {
            for p in points {
                if let Some(t) = b.top_at(p[0], p[1]) {
                    if t <= below {
                        z = Some(z.map_or(t, |v: f64| v.max(t)));
                    }
                }
            }
        }
        z
    }

    /// Highest top of entity `i`'s boxes under a disc of radius `r` at `xy`, below `below`.
    pub fn support_top(&self, i: usize, xy: [f64; 2], r: f64, below: f64) -> Option<f64> {
        self.height_at(&disc(xy, r), |b| b.entity == i, below)
    }

    /// The lowest TCP height at which the gripper (fingers at `opening`, hand above) at
    /// horizontal position `xy` with closing axis `closing` (unit, horizontal) clears every
    /// box by `margin`, skipping entities in `skip`. Conservative (axis-aligned footprints).
    pub fn gripper_floor(
        &self,
        xy: [f64; 2],
        closing: [f64; 2],
        opening: f64,
        skip: &[usize],
        margin: f64,
    ) -> f64 {
        self.gripper_floor_where(xy, closing, opening, |b| !skip.contains(&b.entity), margin)
    }

    /// [`Self::gripper_floor`] over the boxes selected by `keep`.
    pub fn gripper_floor_where(
        &self,
        xy: [f64; 2],
        closing: [f64; 2],
        opening: f64,
        keep: impl Fn(&WBox) -> bool,
        margin: f64,
    ) -> f64 {
        let mut z = self.surface_z + margin;
        for (corners, dz) in gripper_rects(xy, closing, opening) {
            let pts = grid(&corners);
            if let Some(h) = self.height_at(&pts, &keep, f64::INFINITY) {
                z = z.max(h + margin - dz);
            }
        }
        z
    }

    /// Like [`Self::gripper_floor_where`], but exact in the horizontal: every box whose
    /// footprint (the projection of the oriented box) overlaps a finger or hand rectangle
    /// counts with its top (separating axes, so a corner of the hand reaching under a
    /// cabinet's front is not missed between sample points). Conservative in height.
    pub fn gripper_floor_exact(
        &self,
        xy: [f64; 2],
        closing: [f64; 2],
        opening: f64,
        skip: &[usize],
        margin: f64,
    ) -> f64 {
        let mut z = self.surface_z + margin;
        for (corners, dz) in gripper_rects(xy, closing, opening) {
            for b in self.boxes.iter().filter(|b| !skip.contains(&b.entity)) {
                if b.hi.z + margin - dz > z && rect_overlaps_box(&corners, b) {
                    z = b.hi.z + margin - dz;
                }
            }
        }
        z
    }

    /// How well the arm reaches TCP pose `target` from its current configuration: the
    /// inverse-kinematics residual (m + rad/10) plus a penalty for joints near their limits.
    pub fn reach_cost(&self, target: &Iso) -> f64 {
        self.reach(target).0
    }

    /// [`Self::reach_cost`], and the height of the lowest of the wrist's link origins
    /// (links 5 to 7) above the arena surface in the configuration reached: a hand held
    /// low and horizontal can have the wrist under it, in the table.
    pub fn reach(&self, target: &Iso) -> (f64, f64) {
        use crate::sim::kinematics::{ik, link_poses, IkOptions, LIMITS};
        let opt = IkOptions {
            max_iters: REACH_IK_ITERS,
            ..IkOptions::default()
        };
        let s = ik(&(self.base.inverse() * target), &self.q, &self.q, &opt);
        let mut cost = s.pos_err + REACH_ROT_WEIGHT * s.rot_err;
        for (k, (lo, hi)) in LIMITS.iter().enumerate() {
            let m = (s.q[k] - lo).min(hi - s.q[k]);
            if m < REACH_LIMIT_MARGIN {
                cost += REACH_LIMIT_COST * (REACH_LIMIT_MARGIN - m);
            }
        }
        let wrist = link_poses(&s.q)[4..]
            .iter()
            .map(|l| (self.base * l).translation.vector.z)
            .fold(f64::INFINITY, f64::min);
        (cost, wrist - self.surface_z)
    }

    /// The held object's lowest point relative to the TCP height (negative), if `i` moves
    /// with the hand.
    pub fn hang_below_tcp(&self, i: usize) -> f64 {
        let (lo, _) = self.aabb(i);
        lo.z - self.tcp.translation.vector.z
    }
}

/// Whether the horizontal rectangle `rect` (corners in order) overlaps the vertical
/// projection of box `b` (separating axis test: the projection of a box is a convex polygon
/// whose edges run along the projections of the box's axes).
pub fn rect_overlaps_box(rect: &[[f64; 2]; 4], b: &WBox) -> bool {
    if rect.iter().all(|p| p[0] < b.lo.x)
        || rect.iter().all(|p| p[0] > b.hi.x)
        || rect.iter().all(|p| p[1] < b.lo.y)
        || rect.iter().all(|p| p[1] > b.hi.y)
    {
        return false;
    }
    let corners = b.obb.corners().map(|p| [p.x, p.y]);
    let mut axes: Vec<[f64; 2]> = Vec::with_capacity(5);
    for k in 0..2 {
        let e = [rect[k + 1][0] - rect[k][0], rect[k + 1][1] - rect[k][1]];
        axes.push([-e[1], e[0]]);
    }
    let r = b.obb.pose.rotation.to_rotation_matrix();
    for k in 0..3 {
        let a = r.matrix().column(k);
        if a.x.hypot(a.y) > 1e-6 {
            axes.push([-a.y, a.x]);
        }
    }
    axes.iter().all(|n| {
        let proj = |p: &[f64; 2]| p[0] * n[0] + p[1] * n[1];
        let (mut a0, mut a1) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in rect {
            a0 = a0.min(proj(p));
            a1 = a1.max(proj(p));
        }
        let (mut b0, mut b1) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &corners {
            b0 = b0.min(proj(p));
            b1 = b1.max(proj(p));
        }
        a0 <= b1 && b0 <= a1
    })
}

/// Sample points on a disc (centre and 8 points on the rim).
pub fn disc(c: [f64; 2], r: f64) -> Vec<[f64; 2]> {
    let mut v = vec![c];
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        v.push([c[0] + r * a.cos(), c[1] + r * a.sin()]);
        v.push([c[0] + 0.5 * r * a.cos(), c[1] + 0.5 * r * a.sin()]);
    }
    v
}

/// A 4 x 4 grid of points over a quadrilateral given by its corners (in order).
fn grid(c: &[[f64; 2]; 4]) -> Vec<[f64; 2]> {
    let mut v = Vec::with_capacity(16);
    for i in 0..4 {
        for j in 0..4 {
            let (u, w) = (i as f64 / 3.0, j as f64 / 3.0);
            let a = [
                c[0][0] + (c[1][0] - c[0][0]) * u,
                c[0][1] + (c[1][1] - c[0][1]) * u,
            ];
            let b = [
                c[3][0] + (c[2][0] - c[3][0]) * u,
                c[3][1] + (c[2][1] - c[3][1]) * u,
            ];
            v.push([a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w]);
        }
    }
    v
}

/// Footprints (corners of oriented rectangles) and bottom heights relative to the TCP of
/// the gripper's fingers and hand, for a top-down gripper.
pub fn gripper_rects(xy: [f64; 2], closing: [f64; 2], opening: f64) -> Vec<([[f64; 2]; 4], f64)> {
    let c = V3::new(closing[0], closing[1], 0.0).normalize();
    let n = V3::new(-c.y, c.x, 0.0);
    let rect = |center: V3, hc: f64, hn: f64| {
        let p = |a: f64, b: f64| {
            let q = center + c * a + n * b;
            [q.x, q.y]
        };
        [p(-hc, -hn), p(hc, -hn), p(hc, hn), p(-hc, hn)]
    };
    let p = V3::new(xy[0], xy[1], 0.0);
    let s = opening / 2.0;
    let tip = FINGER_Z + FINGER_HALF[2] - TCP_OFFSET; // finger tip below the TCP
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        out.push((
            rect(
                p + c * (sign * (s + FINGER_HALF[1])),
                FINGER_HALF[1],
                FINGER_HALF[0],
            ),
            -tip,
        ));
    }
    // The hand, from the finger roots up.
    out.push((
        rect(p, HAND_HALF_LENGTH, HAND_HALF_WIDTH),
        TCP_OFFSET - (FINGER_Z - FINGER_HALF[2]),
    ));
    out
}

/// Half the hand's length along the closing axis (m; the hand is 19 cm long).
pub const HAND_HALF_LENGTH: f64 = 0.095;
/// Half the hand's width across the closing axis (m; the hand is 5 cm wide).
pub const HAND_HALF_WIDTH: f64 = 0.025;

/// The TCP orientation with closing axis `y` and approach axis `z` (orthonormal).
fn tcp_frame(y: Vector3<f64>, z: Vector3<f64>) -> Quat {
    let x = y.cross(&z);
    let m = nalgebra::Matrix3::from_columns(&[x, y, z]);
    UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m))
}

/// The top-down TCP orientation with the fingers closing along the horizontal direction at
/// angle `phi` (rad, from world x).
pub fn down_with_closing(phi: f64) -> Quat {
    let y = Vector3::new(phi.cos(), phi.sin(), 0.0);
    let z = Vector3::new(0.0, 0.0, -1.0);
    tcp_frame(y, z)
}

/// A TCP orientation pointing down with the fingers closing along angle `phi`, pitched by
/// `theta` about the closing axis so that the fingers point forward toward `toward`
/// (horizontal, across the closing axis): the hand and wrist then stay behind the finger
/// tips (a drawer between two others is pushed shut without the wrist meeting the handle
/// above it).
pub fn down_pitched(phi: f64, toward: [f64; 2], theta: f64) -> Quat {
    let y = Vector3::new(phi.cos(), phi.sin(), 0.0);
    let t = Vector3::new(toward[0], toward[1], 0.0);
    let t = (t - y * t.dot(&y)).normalize();
    let z = (Vector3::new(0.0, 0.0, -theta.cos()) + t * theta.sin()).normalize();
    tcp_frame(y, z)
}

/// A horizontal TCP orientation approaching along `approach` (unit, horizontal) with the
/// fingers closing vertically (closing axis `up` = +1 or -1 along world z).
pub fn horizontal_up(approach: [f64; 2], up: f64) -> Quat {
    let z = Vector3::new(approach[0], approach[1], 0.0).normalize();
    let y = Vector3::new(0.0, 0.0, up.signum());
    tcp_frame(y, z)
}

/// A horizontal TCP orientation approaching along `approach` (unit, horizontal) with the
/// fingers closing along the horizontal direction at angle `phi` (rad from world x; taken
/// perpendicular to the approach).
pub fn horizontal_with_closing(approach: [f64; 2], phi: f64) -> Quat {
    let z = Vector3::new(approach[0], approach[1], 0.0).normalize();
    let y = Vector3::new(phi.cos(), phi.sin(), 0.0);
    let y = (y - z * y.dot(&z)).normalize();
    tcp_frame(y, z)
}

/// The closing-axis angle of a TCP orientation (angle of its y axis projected on xy).
pub fn closing_angle(q: &Quat) -> f64 {
    let y = q * Vector3::y();
    y.y.atan2(y.x)
}

/// Of the two equivalent closing angles `phi` and `phi + pi`, the one nearer `current`.
pub fn nearest_closing(phi: f64, current: f64) -> f64 {
    let a = geometry::wrap(phi - current);
    let b = geometry::wrap(phi + std::f64::consts::PI - current);
    if a.abs() <= b.abs() {
        current + a
    } else {
        current + b
    }
}

/// Point helper.
pub fn xy(p: &V3) -> [f64; 2] {
    [p.x, p.y]
}

pub fn pt(p: &Iso, local: V3) -> V3 {
    (p * Point3::from(local)).coords
}
