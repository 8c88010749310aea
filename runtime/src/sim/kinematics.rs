//! Kinematics of the 7-DoF arm: Franka Emika Panda's published (modified, Craig) DH
//! parameters, forward kinematics, the geometric Jacobian of the tool centre point, and
//! damped-least-squares inverse kinematics with joint limits and a posture bias.
//!
//! Frames: link `i` (1..=7) has its z axis along joint `i`. The flange is 0.107 m along
//! link 7's z; the hand is turned -45 deg about it, and the tool centre point (TCP, between
//! the fingertips) is 0.1034 m further along z. All values are in the arm's base frame.

use nalgebra::{
    Isometry3, Matrix6, Matrix6xX, SMatrix, SVector, Translation3, UnitQuaternion, Vector3, Vector6,
};

pub const DOF: usize = 7;
pub type Joints = SVector<f64, DOF>;

/// `(a_{i-1}, d_i, alpha_{i-1})` for joints 1..=7 (modified DH, metres and radians).
pub const DH: [(f64, f64, f64); DOF] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.316, std::f64::consts::FRAC_PI_2),
    (0.0825, 0.0, std::f64::consts::FRAC_PI_2),
    (-0.0825, 0.384, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.0, std::f64::consts::FRAC_PI_2),
    (0.088, 0.0, std::f64::consts::FRAC_PI_2),
];
pub const FLANGE: f64 = 0.107;
/// Flange to tool centre point.
pub const TCP_OFFSET: f64 = 0.1034;
/// Panda joint limits (rad).
pub const LIMITS: [(f64, f64); DOF] = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
];
/// Maximum joint torques (N m).
pub const MAX_TORQUE: [f64; DOF] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];

/// The fixed part of joint `i`'s transform: `RotX(alpha) * TransX(a)`.
pub fn joint_frame(i: usize) -> Isometry3<f64> {
    let (a, _, alpha) = DH[i];
    Isometry3::from_parts(
        Translation3::new(a, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
    )
}

/// Link `i`'s frame relative to link `i-1` for joint angle `q`.
pub fn link_transform(i: usize, q: f64) -> Isometry3<f64> {
    let (_, d, _) = DH[i];
    joint_frame(i)
        * Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q),
        )
        * Translation3::new(0.0, 0.0, d)
}

/// Link 7 to the hand frame (at the flange, turned -45 deg about z).
pub fn hand_from_link7() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, FLANGE),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_4),
    )
}

/// Link 7 to the tool centre point. The TCP frame: z along the approach direction, y along
/// the fingers' closing axis.
pub fn tcp_from_link7() -> Isometry3<f64> {
    hand_from_link7() * Translation3::new(0.0, 0.0, TCP_OFFSET)
}

/// Poses of links 1..=7 in the base frame.
pub fn link_poses(q: &Joints) -> [Isometry3<f64>; DOF] {
    let mut out = [Isometry3::identity(); DOF];
    let mut t = Isometry3::identity();
    for i in 0..DOF {
        t *= link_transform(i, q[i]);
        out[i] = t;
    }
    out
}

/// TCP pose in the base frame.
pub fn fk(q: &Joints) -> Isometry3<f64> {
    link_poses(q)[DOF - 1] * tcp_from_link7()
}

/// TCP pose and the 6x7 geometric Jacobian (linear rows first) in the base frame.
pub fn fk_jacobian(q: &Joints) -> (Isometry3<f64>, SMatrix<f64, 6, DOF>) {
    let links = link_poses(q);
    let tcp = links[DOF - 1] * tcp_from_link7();
    let p = tcp.translation.vector;
    let mut j = SMatrix::<f64, 6, DOF>::zeros();
    for i in 0..DOF {
        let z = links[i].rotation * Vector3::z();
        let o = links[i].translation.vector;
        let lin = z.cross(&(p - o));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
    (tcp, j)
}

/// Pose error `[dp; dw]` (world-frame axis-angle) from `from` to `to`.
pub fn pose_error(from: &Isometry3<f64>, to: &Isometry3<f64>) -> Vector6<f64> {
    let dp = to.translation.vector - from.translation.vector;
    let dr = (to.rotation * from.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Options of the damped-least-squares solver.
#[derive(Clone, Copy, Debug)]
pub struct IkOptions {
    pub damping: f64,
    pub max_iters: usize,
    /// Stop when the position error is below this (m) and the rotation error below
    /// `tol_rot` (rad).
    pub tol_pos: f64,
    pub tol_rot: f64,
    /// Gain of the null-space pull toward the rest posture.
    pub posture_gain: f64,
    /// Weight of the rotation rows relative to the position rows.
    pub rot_weight: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            damping: 0.02,
            max_iters: 12,
            tol_pos: 2e-4,
            tol_rot: 2e-3,
            posture_gain: 0.2,
            rot_weight: 0.5,
        }
    }
}

/// Result of an IK solve.
#[derive(Clone, Copy, Debug)]
pub struct IkSolution {
    pub q: Joints,
    pub pos_err: f64,
    pub rot_err: f64,
    pub iters: usize,
}

/// Solve for joint angles putting the TCP at `target` (base frame), starting from `q0`.
/// Joint limits are enforced by clamping; `rest` biases the redundant degree of freedom.
pub fn ik(target: &Isometry3<f64>, q0: &Joints, rest: &Joints, opt: &IkOptions) -> IkSolution {
    let mut q = *q0;
    let w = Matrix6::from_diagonal(&Vector6::new(
        1.0,
        1.0,
        1.0,
        opt.rot_weight,
        opt.rot_weight,
        opt.rot_weight,
    ));
    let mut iters = 0;
    let (mut pos_err, mut rot_err);
    loop {
        let (tcp, j) = fk_jacobian(&q);
        let e = pose_error(&tcp, target);
        pos_err = e.fixed_rows::<3>(0).norm();
        rot_err = e.fixed_rows::<3>(3).norm();
        if (pos_err < opt.tol_pos && rot_err < opt.tol_rot) || iters >= opt.max_iters {
            break;
        }
        iters += 1;
        let jw = w * j;
        let ew = w * e;
        let jjt = jw * jw.transpose() + Matrix6::identity() * (opt.damping * opt.damping);
        let Some(inv) = jjt.try_inverse() else { break };
        let jpinv = jw.transpose() * inv; // 7x6
        let mut dq = jpinv * ew;
        // Null-space posture bias, on the first iteration only: the damped projector is not
        // exact, so a bias on every iteration would fight the task error.
        if iters == 1 && opt.posture_gain > 0.0 {
            let n = SMatrix::<f64, DOF, DOF>::identity() - jpinv * jw;
            dq += n * ((rest - q) * opt.posture_gain);
        }
        // Limit the step for robustness far from the solution.
        let m = dq.amax();
        if m > 0.5 {
            dq *= 0.5 / m;
        }
        q += dq;
        for i in 0..DOF {
            q[i] = q[i].clamp(LIMITS[i].0 + 1e-3, LIMITS[i].1 - 1e-3);
        }
    }
    IkSolution {
        q,
        pos_err,
        rot_err,
        iters,
    }
}

/// A dynamic-size Jacobian copy (for callers that want nalgebra's dynamic API).
pub fn jacobian_dyn(q: &Joints) -> Matrix6xX<f64> {
    let (_, j) = fk_jacobian(q);
    Matrix6xX::from_column_slice(j.as_slice())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_pose_matches_published_geometry() {
        // At q = 0 the Panda flange is at x = 0.088, z = 0.333 + 0.316 + 0.384 - 0.107.
        let q = Joints::zeros();
        let links = link_poses(&q);
        let flange = links[6] * Translation3::new(0.0, 0.0, FLANGE);
        let p = flange.translation.vector;
        assert!((p.x - 0.088).abs() < 1e-9, "{p:?}");
        assert!(p.y.abs() < 1e-9);
        assert!(
            (p.z - (0.333 + 0.316 + 0.384 - 0.107)).abs() < 1e-9,
            "{p:?}"
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let q = Joints::from_column_slice(&[0.1, -0.4, 0.2, -2.2, 0.1, 1.9, 0.7]);
        let (tcp, j) = fk_jacobian(&q);
        let h = 1e-6;
        for i in 0..DOF {
            let mut q2 = q;
            q2[i] += h;
            let e = pose_error(&tcp, &fk(&q2)) / h;
            for r in 0..6 {
                assert!(
                    (e[r] - j[(r, i)]).abs() < 1e-4,
                    "joint {i} row {r}: {} vs {}",
                    e[r],
                    j[(r, i)]
                );
            }
        }
    }

    #[test]
    fn ik_reaches_a_reachable_pose() {
        let q_true = Joints::from_column_slice(&[0.3, 0.2, -0.1, -2.0, 0.05, 2.2, 1.0]);
        let target = fk(&q_true);
        let q0 = Joints::from_column_slice(&[0.0, 0.0, 0.0, -2.2, 0.0, 2.2, 0.785]);
        let mut opt = IkOptions::default();
        opt.max_iters = 100;
        let sol = ik(&target, &q0, &q0, &opt);
        assert!(sol.pos_err < 1e-3, "{sol:?}");
        assert!(sol.rot_err < 1e-2, "{sol:?}");
    }
}
