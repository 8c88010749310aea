use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use nsvla_runtime::kinematics::*;
fn main() {
    let rest = Joints::from_column_slice(&[0.0, -0.3, 0.0, -2.4, 0.0, 2.1, 0.785]);
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    for (pg, d) in [(0.0, 0.05), (0.2, 0.05), (0.0, 0.01), (0.05, 0.02)] {
    println!("posture {pg} damping {d}");
    for z in [0.0, 0.1] {
        let mut line = format!("z={z:.2}:");
        for r in [0.3, 0.5, 0.65, 0.7, 0.75, 0.8, 0.85] {
            let t = Isometry3::from_parts(Translation3::new(r, 0.0, z), down);
            let mut o = IkOptions::default(); o.max_iters = 300; o.posture_gain = pg; o.damping = d;
            let s = ik(&t, &rest, &rest, &o);
            line += &format!(" {r:.2}:{:.4}/{:.3}/{}", s.pos_err, s.rot_err, s.iters);
        }
        println!("{line}");
    }}
}
