//! Geometry shared by the world, the goal predicates and the scripted expert: oriented
//! boxes for sites and regions, computed from an entity's pose and joint values.
//!
//! Everything here is a pure function of static data (catalog, scene) and a state snapshot
//! (poses, joint values), so the expert can use it on observations and the predicates on
//! the live world with identical results.

use crate::sim::catalog::{Category, JointSpec};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use nsvla_compiler::scene::model::{Region, Scene};

pub type Iso = Isometry3<f64>;
pub type V3 = Vector3<f64>;
pub type Quat = UnitQuaternion<f64>;

/// `[w, x, y, z]` to a unit quaternion.
pub fn quat_wxyz(q: [f64; 4]) -> Quat {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
}

pub fn yaw(angle: f64) -> Quat {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle)
}

/// Yaw angle of a rotation (rotation about world z of its x axis).
pub fn yaw_of(q: &Quat) -> f64 {
    let x = q * Vector3::x();
    x.y.atan2(x.x)
}

/// Wrap an angle to (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

/// An oriented box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obb {
    pub pose: Iso,
    pub half: V3,
}

impl Obb {
    /// The point in the box's frame.
    pub fn local(&self, p: &V3) -> V3 {
        self.pose.inverse_transform_point(&Point3::from(*p)).coords
    }
    /// True if `p` lies inside, with the floor (local -z face) lowered by `floor_relax`.
    pub fn contains(&self, p: &V3, floor_relax: f64) -> bool {
        let l = self.local(p);
        l.x.abs() <= self.half.x
            && l.y.abs() <= self.half.y
            && l.z <= self.half.z
            && l.z >= -self.half.z - floor_relax
    }
    pub fn center(&self) -> V3 {
        self.pose.translation.vector
    }
    /// The eight corners in world coordinates (corner `k` has sign `-` on axis `j` when
    /// bit `j` of `k` is 0).
    pub fn corners(&self) -> [V3; 8] {
        std::array::from_fn(|k| {
            let s = V3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            (self.pose * Point3::from(self.half.component_mul(&s))).coords
        })
    }
    /// World-axis-aligned half extents.
    pub fn aabb_half(&self) -> V3 {
        let r = self.pose.rotation.to_rotation_matrix();
        let m = r.matrix().abs();
        m * self.half
    }
    /// Half extent of the box along the unit direction `v` (the support distance).
    pub fn half_along(&self, v: &V3) -> f64 {
        let r = self.pose.rotation.to_rotation_matrix();
        (0..3)
            .map(|k| r.matrix().column(k).dot(v).abs() * self.half[k])
            .sum::<f64>()
    }
    /// Top of the box along world z.
    pub fn top_z(&self) -> f64 {
        self.center().z + self.aabb_half().z
    }
}

/// The pose of an asset body (a drawer, the door, the knob) relative to the entity's frame,
/// for joint value `q` of `joint` (identity at `q = 0`).
pub fn joint_offset(joint: &JointSpec, q: f64) -> Iso {
    let axis = V3::new(joint.axis[0], joint.axis[1], joint.axis[2]).normalize();
    if joint.is_slide() {
        Isometry3::from_parts(Translation3::from(axis * q), Quat::identity())
    } else {
        let pivot = V3::new(joint.pos[0], joint.pos[1], joint.pos[2]);
        let r = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), q);
        // x -> pivot + R (x - pivot)
        Isometry3::from_parts(Translation3::from(pivot - r * pivot), r)
    }
}

/// World box of an asset site on an entity at `entity_pose` with joint values `joints`
/// (in the order of `cat.joints`). The box's axes are the site's own axes; `half` are its
/// half-sizes. `In` and `On` tests use [`site_test_box`] instead.
pub fn site_box(cat: &Category, site_name: &str, entity_pose: &Iso, joints: &[f64]) -> Option<Obb> {
    let site = cat.sites.get(site_name)?;
    let local = Isometry3::from_parts(
        Translation3::new(site.pos[0], site.pos[1], site.pos[2]),
        site.quat_wxyz.map(quat_wxyz).unwrap_or_else(Quat::identity),
    );
    let mut body = Iso::identity();
    if let Some(jn) = &site.joint {
        if let (Some(j), Some(i)) = (cat.joint(jn), cat.joint_index(jn)) {
            body = joint_offset(j, joints.get(i).copied().unwrap_or(0.0));
        }
    }
    let h = &site.half_size;
    let half = V3::new(
        h.first().copied().unwrap_or(0.0),
        h.get(1).copied().unwrap_or(0.0),
        h.get(2).copied().unwrap_or(0.0),
    );
    Some(Obb {
        pose: entity_pose * body * local,
        half,
    })
}

/// The box LIBERO's `In`/`On` tests use for a site: centred on the site, with the body
/// frame's axes and the site's axis-aligned half extents (LIBERO's own extent formula).
pub fn site_test_box(
    cat: &Category,
    site_name: &str,
    entity_pose: &Iso,
    joints: &[f64],
) -> Option<Obb> {
    let site = cat.sites.get(site_name)?;
    let b = site_box(cat, site_name, entity_pose, joints)?;
    let h = site.aabb_half();
    let local_rot = site.quat_wxyz.map(quat_wxyz).unwrap_or_else(Quat::identity);
    // Undo the site's own rotation: body axes.
    let rot = b.pose.rotation * local_rot.inverse();
    Some(Obb {
        pose: Isometry3::from_parts(b.pose.translation, rot),
        half: V3::new(h[0], h[1], h[2]),
    })
}

/// Half height of the thin box LIBERO builds for a table region.
pub const REGION_HALF_HEIGHT: f64 = 0.007;

/// The reference frame of table regions: the workspace offset of an arena, or the pose of
/// an ordinary fixture.
#[derive(Clone, Copy, Debug)]
pub struct RegionFrame {
    pub pose: Iso,
}

/// Boxes of a region with ranges (one per range), in world coordinates, given the frame of
/// its target. Each box is `REGION_HALF_HEIGHT` thick, centred at the frame's height.
pub fn range_boxes(region: &Region, frame: &RegionFrame) -> Vec<Obb> {
    region
        .ranges
        .iter()
        .map(|r| {
            let (x0, x1) = (r[0].min(r[2]), r[0].max(r[2]));
            let (y0, y1) = (r[1].min(r[3]), r[1].max(r[3]));
            let c = V3::new((x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.0);
            let pose = frame.pose * Translation3::from(c);
            Obb {
                pose,
                half: V3::new((x1 - x0) / 2.0, (y1 - y0) / 2.0, REGION_HALF_HEIGHT),
            }
        })
        .collect()
}

/// What a region name denotes in a scene.
#[derive(Clone, Debug, PartialEq)]
pub enum RegionRef<'a> {
    /// A region with sampling ranges on `target`.
    Ranges { region: &'a Region, target: &'a str },
    /// An asset site `site` of entity `target` (e.g. `top_region` of `wooden_cabinet_1`).
    Site { target: &'a str, site: &'a str },
}

/// Resolve a name used in an atom to a region of the scene, if it is one.
pub fn resolve_region<'a>(scene: &'a Scene, name: &str) -> Option<RegionRef<'a>> {
    let region = scene.region(name)?;
    if !region.ranges.is_empty() {
        Some(RegionRef::Ranges {
            region,
            target: region.target.as_str(),
        })
    } else {
        Some(RegionRef::Site {
            target: region.target.as_str(),
            site: region.local.as_str(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::catalog::Catalog;

    #[test]
    fn drawer_sites_move_with_their_joint() {
        let cat = Catalog::get().category("wooden_cabinet").unwrap();
        let pose = Iso::identity();
        let closed = site_test_box(cat, "top_region", &pose, &[0.0, 0.0, 0.0]).unwrap();
        let open = site_test_box(cat, "top_region", &pose, &[-0.15, 0.0, 0.0]).unwrap();
        assert!((open.center().y - (closed.center().y - 0.15)).abs() < 1e-9);
        // Axis-aligned extents: 0.102 along x, 0.0756 along y, 0.03 along z.
        assert!((closed.half.x - 0.10224).abs() < 1e-6, "{:?}", closed.half);
        assert!((closed.half.z - 0.02993).abs() < 1e-6);
        // A point just above the drawer floor is inside, one above the drawer is not.
        let c = closed.center();
        assert!(closed.contains(&(c - V3::new(0.0, 0.0, 0.025)), 0.0));
        assert!(!closed.contains(&(c + V3::new(0.0, 0.0, 0.05)), 0.0));
    }

    #[test]
    fn hinge_offset_rotates_about_the_pivot() {
        let cat = Catalog::get().category("microwave").unwrap();
        let j = &cat.joints[0];
        let off = joint_offset(j, -std::f64::consts::FRAC_PI_2);
        let pivot = Point3::new(j.pos[0], j.pos[1], j.pos[2]);
        assert!((off * pivot - pivot).norm() < 1e-12);
    }

    #[test]
    fn angles() {
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((yaw_of(&yaw(0.7)) - 0.7).abs() < 1e-12);
    }
}
