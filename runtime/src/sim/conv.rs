//! Conversions between nalgebra (f64, kinematics and geometry) and rapier's glam (f32).

use crate::sim::geometry::{Iso, Quat, V3};
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use rapier3d::math::{Pose, Rotation, Vector};

pub fn v(p: &V3) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

pub fn v64(p: Vector) -> V3 {
    V3::new(p.x as f64, p.y as f64, p.z as f64)
}

pub fn q(r: &Quat) -> Rotation {
    let c = r.quaternion().coords; // x, y, z, w
    Rotation::from_xyzw(c.x as f32, c.y as f32, c.z as f32, c.w as f32).normalize()
}

pub fn q64(r: Rotation) -> Quat {
    UnitQuaternion::from_quaternion(Quaternion::new(
        r.w as f64, r.x as f64, r.y as f64, r.z as f64,
    ))
}

pub fn pose(p: &Iso) -> Pose {
    Pose::from_parts(v(&p.translation.vector), q(&p.rotation))
}

pub fn iso(p: &Pose) -> Iso {
    Iso::from_parts(Translation3::from(v64(p.translation)), q64(p.rotation))
}
