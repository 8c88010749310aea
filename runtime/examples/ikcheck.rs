use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Matrix3, Rotation3};
use nsvla_runtime::kinematics::*;
fn horiz(a: [f64; 2], up: f64) -> UnitQuaternion<f64> {
    let z = Vector3::new(a[0], a[1], 0.0).normalize();
    let y = Vector3::new(0.0, 0.0, up);
    let x = y.cross(&z);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z])))
}
fn main() {
    let base = Isometry3::translation(-0.66, 0.0, 0.912);
    let rest = Joints::from_column_slice(&[0.0, -0.24, 0.0, -2.45, 0.0, 2.2, 0.785]);
    for (p, a) in [([0.0, -0.056, 0.946], [0.0, 1.0]), ([0.0, 0.05, 0.946], [0.0, 1.0]), ([0.02, -0.14, 1.02], [0.0, -1.0]), ([0.0, 0.26, 1.0], [0.0, 1.0])] {
        for up in [1.0, -1.0] {
            let t = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), horiz(a, up));
            let mut o = IkOptions::default(); o.max_iters = 400;
            let s = ik(&(base.inverse() * t), &rest, &rest, &o);
            println!("p {p:?} a {a:?} up {up}: pos {:.4} rot {:.4} q {:.2?}", s.pos_err, s.rot_err, s.q.as_slice());
        }
    }
}
