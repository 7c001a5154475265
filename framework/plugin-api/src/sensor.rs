//! The F/T sensor model every submodel regresses against: what a measured
//! wrench contains, and what a regression must take out of it (Appendix B.1).
//!
//! The sensor sits between the robot's flange and the gripper, so it
//! measures the force the flange transmits to **gripper plus object**. Every
//! robot driver delivers it *biased with the gripper hanging still* (the
//! Net F/T's tare at start, A.2; the simulated rig's `bias: true`): the
//! gripper's weight `m_g g` is gone from the reading, its inertia is not.
//! For a sample with acceleration `a` (world frame) the reading is
//!
//! ```text
//! F_sensor = F_object + m_g a          F_object = m (a - g) + (contact forces)
//! ```
//!
//! where `F_object` is the interaction force on the grasped object of the
//! sign convention in [`crate::signals`], the force every submodel equation
//! (eq. 4.3, B.2, B.3) writes. A regression's output is therefore
//! [`object_force`] (or [`without_gripper_inertia`] per axis), never the raw
//! `wrench.force`: with the thesis gripper (0.7 kg) and object (0.35 kg),
//! regressing on the raw reading identifies 1.05 kg on a lateral axis
//! (where `a - g = a`) and a mass that swings with the acceleration on z.
//!
//! The gripper's mass comes from the world section (`world.grasped.gripper_mass`)
//! and reaches every submodel as [`crate::plugin::SubmodelArgs::gripper_mass`]:
//! a submodel's config does not repeat it.
//!
//! What the bias does not remove, and a submodel must not try to:
//! measurement noise (zero-mean, the estimator's job), quantisation, and a
//! slow orientation drift of the sensor (A.2), which shows as a DC offset of
//! the biased-out gripper weight; the thesis treats it as an error source,
//! not a parameter.

use crate::signals::{RemoteSample, Vec3, GRAVITY};

/// The reading the bias (tare) removes, N (world frame): the gripper's
/// weight as the sensor carries it, `−m_g g`, upward. A robot driver whose
/// sensor cannot be tared subtracts it from every reading itself, so that
/// what reaches a submodel is biased as this module describes.
pub fn gripper_bias(gripper_mass: f64) -> Vec3 {
    -GRAVITY * gripper_mass
}

/// The gripper's inertial force `m_g a` a biased F/T reading still holds, N
/// (world frame), for gripper mass `gripper_mass` kg and acceleration `a` m/s².
pub fn gripper_inertia(acceleration: &Vec3, gripper_mass: f64) -> Vec3 {
    acceleration * gripper_mass
}

/// The interaction force on the grasped object in a remote sample, N (world
/// frame): the biased F/T reading less the gripper's inertia (B.1). This is
/// the `F` of every submodel equation; regress on it.
pub fn object_force(sample: &RemoteSample, gripper_mass: f64) -> Vec3 {
    sample.wrench.force - gripper_inertia(&sample.acceleration, gripper_mass)
}

/// [`object_force`] on one world axis: `force - gripper_mass * acceleration`,
/// for a regression row built axis by axis.
pub fn without_gripper_inertia(force: f64, acceleration: f64, gripper_mass: f64) -> f64 {
    force - gripper_mass * acceleration
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::Wrench;

    /// A biased reading of gripper plus object accelerating: removing the
    /// gripper's inertia leaves exactly the object's `m (a - g)`.
    #[test]
    fn a_biased_reading_less_the_gripper_inertia_is_the_object_force() {
        let (m, m_g) = (0.35, 0.7);
        let a = Vec3::new(0.4, -1.2, 2.0);
        // The flange carries both bodies; the bias took out the gripper's weight.
        let flange = (a - GRAVITY) * (m + m_g);
        let reading = flange - gripper_bias(m_g);
        // Held still, the tare takes out exactly the gripper's weight.
        assert!((gripper_bias(m_g) - (Vec3::zeros() - GRAVITY) * m_g).norm() < 1e-12);
        assert!(gripper_bias(m_g).z > 0.0);
        let sample = RemoteSample {
            acceleration: a,
            wrench: Wrench {
                force: reading,
                torque: Vec3::zeros(),
            },
            ..Default::default()
        };
        let f = object_force(&sample, m_g);
        assert!((f - (a - GRAVITY) * m).norm() < 1e-12, "{f}");
        for axis in 0..3 {
            let y = without_gripper_inertia(reading[axis], a[axis], m_g);
            assert!((y - f[axis]).abs() < 1e-12);
        }
        // Without the correction a lateral axis (a - g = a there) would
        // identify gripper and object together.
        assert!((reading.x / a.x - (m + m_g)).abs() < 1e-12);
    }
}
