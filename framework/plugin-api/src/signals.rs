//! Signal types, units, frames and the one sign convention of mmt.
//!
//! # Units
//! SI everywhere: metres, seconds, kilograms, newtons, radians.
//!
//! # Frames
//! - **world**: fixed, z up, gravity `(0, 0, -9.81)` m/s² (`GRAVITY`).
//! - **surface**: attached to a planar surface; its z axis is the outward
//!   normal, x and y span the plane (see [`crate::geometry::Plane`]).
//! - **end effector**: attached to the gripper. The thesis holds the
//!   orientation fixed and aligned with the world (§4.4.1, B.1), so kinematics
//!   and wrenches here are expressed in the world frame unless a name says
//!   otherwise.
//!
//! # Sign convention (written once, followed everywhere)
//! An **interaction force** is the force the manipulator (the slave robot, or
//! the operator through the master) exerts *on the grasped object*, in the
//! world frame. It is what every submodel equation computes: the
//! inertial submodel's `F = m (a - g)` (eq. 4.3) means that holding the object
//! still takes an upward force `m·9.81`. A submodel's rendering returns the
//! interaction force the operator would need; the **device force** the haptic
//! master applies to the operator's hand is its reaction,
//! [`device_force_from_interaction`]. Eq. 5.5 of the thesis is written as a
//! device force and is converted accordingly.
//!
//! # What the F/T wrench contains
//! [`RemoteSample::wrench`] is the F/T sensor's reading between flange and
//! gripper, biased with the gripper hanging still: the interaction force on
//! the object **plus the gripper's inertia** `m_g a`, not its weight. It is
//! not yet the force of a submodel equation: a regression removes the
//! gripper's inertia first with [`crate::sensor::object_force`] (B.1). The
//! gripper mass is given to every submodel in
//! [`crate::plugin::SubmodelArgs::gripper_mass`].

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// A 3-vector in SI units; the frame is named by the field that holds it.
pub type Vec3 = Vector3<f64>;
/// A 2-vector in SI units, used for in-plane quantities in the surface frame.
pub type Vec2 = Vector2<f64>;

/// Gravitational acceleration in the world frame, m/s².
pub const GRAVITY: Vec3 = Vec3::new(0.0, 0.0, -9.81);

/// Standard gravity magnitude, m/s².
pub const G: f64 = 9.81;

/// A force and a torque, N and N·m, in the frame its holder names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    /// Force, N.
    pub force: Vec3,
    /// Torque, N·m.
    pub torque: Vec3,
}

impl Wrench {
    /// The zero wrench.
    pub const ZERO: Wrench = Wrench {
        force: Vec3::new(0.0, 0.0, 0.0),
        torque: Vec3::new(0.0, 0.0, 0.0),
    };

    /// True when every component is finite (no NaN, no infinity).
    pub fn is_finite(&self) -> bool {
        self.force
            .iter()
            .chain(self.torque.iter())
            .all(|c| c.is_finite())
    }
}

/// The device force on the operator's hand for a rendered interaction force:
/// the reaction of the force the operator exerts on the virtual object.
pub fn device_force_from_interaction(interaction: Wrench) -> Wrench {
    Wrench {
        force: -interaction.force,
        torque: -interaction.torque,
    }
}

/// One conditioned sample of the remote site (world frame): end-effector
/// kinematics and the F/T sensor's biased wrench (see [`crate::sensor`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RemoteSample {
    /// Time of the sample, s.
    pub t: f64,
    /// End-effector (object centre) position, m.
    pub position: Vec3,
    /// End-effector linear velocity, m/s.
    pub velocity: Vec3,
    /// End-effector linear acceleration, m/s², estimated (Appendix A.1).
    pub acceleration: Vec3,
    /// Wrench the F/T sensor measures, biased with the gripper hanging:
    /// the interaction force on the object plus the gripper's inertia
    /// `m_g a` (see [`crate::sensor`]; regress on [`crate::sensor::object_force`]).
    pub wrench: Wrench,
}

impl RemoteSample {
    /// True when every kinematic and force component is finite.
    pub fn is_finite(&self) -> bool {
        self.t.is_finite()
            && self
                .position
                .iter()
                .chain(self.velocity.iter())
                .chain(self.acceleration.iter())
                .all(|c| c.is_finite())
            && self.wrench.is_finite()
    }
}

/// Motion of the master mapped into slave space (world frame), the input of a
/// submodel's rendering (§5.2.2, §5.3.2 "input one").
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MasterMotion {
    /// Virtual position of the object, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Acceleration, m/s² (Appendix A.1 on the master side).
    pub acceleration: Vec3,
    /// Orientation deviation from the placement's orientation as a rotation
    /// vector (axis times angle), rad. Zero when orientation is held fixed.
    pub orientation: Vec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec3,
    /// Angular acceleration, rad/s².
    pub angular_acceleration: Vec3,
}

/// The sign function of the friction terms, with a dead band: `0` for
/// `|v| <= deadband`, so that sensor noise at rest does not flip the friction
/// force back and forth.
pub fn sign_with_deadband(v: f64, deadband: f64) -> f64 {
    if v > deadband {
        1.0
    } else if v < -deadband {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_force_is_the_reaction() {
        let w = Wrench {
            force: Vec3::new(1.0, -2.0, 3.0),
            torque: Vec3::new(0.1, 0.0, -0.2),
        };
        let d = device_force_from_interaction(w);
        assert_eq!(d.force, Vec3::new(-1.0, 2.0, -3.0));
        assert_eq!(d.torque, Vec3::new(-0.1, 0.0, 0.2));
    }

    #[test]
    fn deadband_sign() {
        assert_eq!(sign_with_deadband(0.001, 0.002), 0.0);
        assert_eq!(sign_with_deadband(0.003, 0.002), 1.0);
        assert_eq!(sign_with_deadband(-0.003, 0.002), -1.0);
    }

    #[test]
    fn non_finite_sample_is_detected() {
        let mut s = RemoteSample::default();
        assert!(s.is_finite());
        s.wrench.force.y = f64::NAN;
        assert!(!s.is_finite());
    }
}
