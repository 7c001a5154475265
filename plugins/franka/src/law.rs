//! The Cartesian impedance law and the frames, as pure functions so that
//! they are tested without a robot.
//!
//! Frames: O, the robot base (the world frame of the environment files);
//! EE, the end effector (libfranka's `O_T_EE`, column-major 4x4); the
//! object centre is `grasp_offset` in EE. The law is libfranka's
//! `cartesian_impedance_control` example's (and franka_ros's):
//!
//! `τ = Jᵀ (−K e − D J q̇) + c(q, q̇)`, `e = [p − p_d; −R vec(q_ee⁻¹ q_d)]`,
//! `D = 2 ζ √K` per axis.

use mmt_framework::signals::{Vec3, Wrench};
use nalgebra::{Matrix3, Matrix4, Rotation3, SMatrix, SVector, UnitQuaternion};

/// The 6x7 zero Jacobian, column-major as libfranka returns it.
pub type Jacobian = SMatrix<f64, 6, 7>;

/// Translation and rotation of a column-major 4x4 pose.
pub fn decompose(pose: &[f64; 16]) -> (Vec3, Matrix3<f64>) {
    let t = Matrix4::from_column_slice(pose);
    (
        t.fixed_view::<3, 1>(0, 3).into_owned(),
        t.fixed_view::<3, 3>(0, 0).into_owned(),
    )
}

/// The object centre in O from the EE pose and the grasp offset in EE.
pub fn object_centre(pose: &[f64; 16], grasp_offset: &Vec3) -> Vec3 {
    let (p, r) = decompose(pose);
    p + r * grasp_offset
}

/// The EE position that puts the object centre at `target` with the EE
/// orientation `rotation`.
pub fn ee_target(target: &Vec3, rotation: &Matrix3<f64>, grasp_offset: &Vec3) -> Vec3 {
    target - rotation * grasp_offset
}

/// The interaction wrench (on the object, the convention of `signals.rs`) from the
/// robot's estimate of the external wrench acting on it, `O_F_ext_hat_K`
/// (the environment on the robot, base frame): its negation.
pub fn interaction_from_external(o_f_ext_hat_k: &[f64; 6]) -> Wrench {
    Wrench {
        force: -Vec3::new(o_f_ext_hat_k[0], o_f_ext_hat_k[1], o_f_ext_hat_k[2]),
        torque: -Vec3::new(o_f_ext_hat_k[3], o_f_ext_hat_k[4], o_f_ext_hat_k[5]),
    }
}

/// The interaction wrench from an F/T reading in the sensor frame, mounted
/// with `sensor_rotation` relative to EE: rotated into O and multiplied by
/// `sign` (-1 when the sensor reports the load on its tool side, the
/// reaction of what the manipulator exerts).
pub fn interaction_from_sensor(
    reading: &Wrench,
    ee_rotation: &Matrix3<f64>,
    sensor_rotation: &Matrix3<f64>,
    sign: f64,
) -> Wrench {
    let r = ee_rotation * sensor_rotation;
    Wrench {
        force: r * reading.force * sign,
        torque: r * reading.torque * sign,
    }
}

/// The damping of a stiffness `k` at ratio `zeta` of critical, D = 2 ζ √k:
/// the law's, and the coupling the local proxy is given for it.
pub fn damping(k: f64, zeta: f64) -> f64 {
    2.0 * zeta * k.sqrt()
}

/// Stiffness and critically scaled damping (ratio `zeta`) as diagonal 6x6
/// matrices.
pub fn compliance(
    translational: f64,
    rotational: f64,
    zeta: f64,
) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 6>) {
    let mut k = SMatrix::<f64, 6, 6>::zeros();
    let mut d = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        k[(i, i)] = translational;
        k[(i + 3, i + 3)] = rotational;
        d[(i, i)] = damping(translational, zeta);
        d[(i + 3, i + 3)] = damping(rotational, zeta);
    }
    (k, d)
}

/// The orientation error `−R vec(q_ee⁻¹ q_d)` with the hemisphere fix.
pub fn orientation_error(rotation: &Matrix3<f64>, desired: &UnitQuaternion<f64>) -> Vec3 {
    let mut q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation));
    if desired.coords.dot(&q.coords) < 0.0 {
        q = UnitQuaternion::new_unchecked(-q.into_inner());
    }
    let e = q.inverse() * desired;
    -(rotation * e.vector())
}

/// The largest wrench the impedance law may ask for at the end effector:
/// a target far from the arm, or a fast motion, saturates here instead of
/// commanding whatever `K e` says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchCap {
    /// Largest force, N.
    pub force: f64,
    /// Largest moment, N·m.
    pub moment: f64,
}

/// Scales `v` down to norm `cap` if it is longer.
fn capped(v: Vec3, cap: f64) -> Vec3 {
    let n = v.norm();
    if n > cap {
        v * (cap / n)
    } else {
        v
    }
}

/// The joint torques of the impedance law, with the Cartesian wrench it
/// asks for capped by `cap`.
#[allow(clippy::too_many_arguments)]
pub fn impedance_torques(
    jacobian: &Jacobian,
    dq: &[f64; 7],
    coriolis: &[f64; 7],
    position: &Vec3,
    rotation: &Matrix3<f64>,
    position_d: &Vec3,
    orientation_d: &UnitQuaternion<f64>,
    stiffness: &SMatrix<f64, 6, 6>,
    damping: &SMatrix<f64, 6, 6>,
    cap: &WrenchCap,
) -> [f64; 7] {
    let mut e = SVector::<f64, 6>::zeros();
    e.fixed_view_mut::<3, 1>(0, 0)
        .copy_from(&(position - position_d));
    e.fixed_view_mut::<3, 1>(3, 0)
        .copy_from(&orientation_error(rotation, orientation_d));
    let dq = SVector::<f64, 7>::from_column_slice(dq);
    let mut wrench = -(stiffness * e) - damping * (jacobian * dq);
    let force = capped(wrench.fixed_view::<3, 1>(0, 0).into_owned(), cap.force);
    let moment = capped(wrench.fixed_view::<3, 1>(3, 0).into_owned(), cap.moment);
    wrench.fixed_view_mut::<3, 1>(0, 0).copy_from(&force);
    wrench.fixed_view_mut::<3, 1>(3, 0).copy_from(&moment);
    let tau = jacobian.transpose() * wrench;
    let mut out = [0.0; 7];
    for (i, o) in out.iter_mut().enumerate() {
        *o = tau[i] + coriolis[i];
    }
    out
}

/// The end effector's linear velocity, `J[0..3] q̇`.
pub fn linear_velocity(jacobian: &Jacobian, dq: &[f64; 7]) -> Vec3 {
    let v = jacobian * SVector::<f64, 7>::from_column_slice(dq);
    Vec3::new(v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pose rotated 90° about z, at (0.4, 0.1, 0.3), column-major.
    fn pose() -> [f64; 16] {
        [
            0.0, 1.0, 0.0, 0.0, // column 0: x_EE = y_O
            -1.0, 0.0, 0.0, 0.0, // column 1: y_EE = -x_O
            0.0, 0.0, 1.0, 0.0, // column 2
            0.4, 0.1, 0.3, 1.0, // translation
        ]
    }

    #[test]
    fn the_object_centre_and_the_ee_target_invert_each_other() {
        let offset = Vec3::new(0.1, 0.0, 0.05);
        let c = object_centre(&pose(), &offset);
        assert!((c - Vec3::new(0.4, 0.2, 0.35)).norm() < 1e-12, "{c}");
        let (_, r) = decompose(&pose());
        let p = ee_target(&c, &r, &offset);
        assert!((p - Vec3::new(0.4, 0.1, 0.3)).norm() < 1e-12);
    }

    #[test]
    fn wrenches_follow_the_interaction_convention() {
        // The table pushes the robot up with 5 N: the robot pushes the object down.
        let w = interaction_from_external(&[0.0, 0.0, 5.0, 0.1, 0.0, 0.0]);
        assert_eq!(w.force, Vec3::new(0.0, 0.0, -5.0));
        assert_eq!(w.torque, Vec3::new(-0.1, 0.0, 0.0));
        // A sensor x reading of 2 N in an EE turned 90° about z is along y_O.
        let (_, r) = decompose(&pose());
        let reading = Wrench {
            force: Vec3::new(2.0, 0.0, 0.0),
            torque: Vec3::zeros(),
        };
        let w = interaction_from_sensor(&reading, &r, &Matrix3::identity(), -1.0);
        assert!(
            (w.force - Vec3::new(0.0, -2.0, 0.0)).norm() < 1e-12,
            "{}",
            w.force
        );
    }

    #[test]
    fn the_law_is_a_spring_damper_through_the_jacobian_transpose() {
        // A Jacobian whose first three joints move the EE along x, y, z.
        let mut j = Jacobian::zeros();
        j[(0, 0)] = 1.0;
        j[(1, 1)] = 1.0;
        j[(2, 2)] = 1.0;
        j[(3, 3)] = 1.0;
        j[(4, 4)] = 1.0;
        j[(5, 5)] = 1.0;
        let (k, d) = compliance(400.0, 20.0, 1.0);
        assert!((d[(0, 0)] - 40.0).abs() < 1e-12);
        let (p, r) = decompose(&pose());
        let q_d = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        let coriolis = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.7];
        // 1 cm short of the target in x, moving at 0.1 m/s along y.
        let dq = [0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0];
        let tau = impedance_torques(
            &j,
            &dq,
            &coriolis,
            &p,
            &r,
            &(p + Vec3::new(0.01, 0.0, 0.0)),
            &q_d,
            &k,
            &d,
            &WrenchCap {
                force: 30.0,
                moment: 5.0,
            },
        );
        assert!((tau[0] - 4.0).abs() < 1e-12, "{tau:?}");
        assert!((tau[1] + 4.0).abs() < 1e-12, "{tau:?}");
        assert!(tau[2].abs() < 1e-12 && tau[3].abs() < 1e-12);
        assert_eq!(tau[6], 0.7);
        assert!((linear_velocity(&j, &dq) - Vec3::new(0.0, 0.1, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn a_far_target_saturates_at_the_wrench_cap() {
        let mut j = Jacobian::zeros();
        for i in 0..6 {
            j[(i, i)] = 1.0;
        }
        let (k, d) = compliance(400.0, 20.0, 1.0);
        let (p, r) = decompose(&pose());
        let q_d = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        let cap = WrenchCap {
            force: 30.0,
            moment: 5.0,
        };
        // 50 cm away: K e would be 200 N; the cap keeps 30 N, same direction.
        let far = p + Vec3::new(0.3, 0.4, 0.0);
        let tau = impedance_torques(&j, &[0.0; 7], &[0.0; 7], &p, &r, &far, &q_d, &k, &d, &cap);
        assert!(
            (tau[0] - 18.0).abs() < 1e-9 && (tau[1] - 24.0).abs() < 1e-9,
            "{tau:?}"
        );
        // Turned 1 rad off: 20 N m/rad asks for about 20 N m; capped at 5.
        let turned = Rotation3::from_axis_angle(&Vec3::x_axis(), 1.0).matrix() * r;
        let tau = impedance_torques(
            &j, &[0.0; 7], &[0.0; 7], &p, &turned, &p, &q_d, &k, &d, &cap,
        );
        let moment = Vec3::new(tau[3], tau[4], tau[5]).norm();
        assert!((moment - 5.0).abs() < 1e-9, "{tau:?}");
    }

    #[test]
    fn the_orientation_error_is_zero_at_the_setpoint_and_restoring_off_it() {
        let (_, r) = decompose(&pose());
        let q_d = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        assert!(orientation_error(&r, &q_d).norm() < 1e-12);
        // Turned a little further about z than desired: the error points along +z,
        // so -K e turns it back.
        let more = Rotation3::from_axis_angle(&Vec3::z_axis(), 0.1).matrix() * r;
        let e = orientation_error(&more, &q_d);
        assert!(e.z > 0.04 && e.x.abs() < 1e-12, "{e}");
    }
}
