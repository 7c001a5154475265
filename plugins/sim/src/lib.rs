//! The simulated rig (design §6), the embedded default when no hardware is
//! attached.
//!
//! - [`SimFranka`] (`sim_franka`): the remote world in rapier3d-f64, an
//!   impedance-controlled end effector carrying gripper and object, contact
//!   friction with a static peak ([`friction`]), and the F/T sensor between
//!   flange and gripper ([`sensor`]). It reports ground truth every tick.
//! - [`SimOmega6`] (`sim_omega6`): an omega.6 held by a scripted operator
//!   ([`operator`]) that follows the environment's scenario.
//!
//! The estimators only ever see what the physics engine and the sensor model
//! produce; no submodel equation is used to make the signals.

#![warn(missing_docs)]

pub mod franka;
pub mod friction;
pub mod omega6;
pub mod operator;
pub mod scene;
pub mod sensor;
pub mod truth;

pub use franka::{SimFranka, SimFrankaConfig};
pub use omega6::{SimOmega6, SimOmega6Config};
pub use operator::Plan;

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}

/// rapier speaks glam vectors; mmt speaks nalgebra. These convert at the boundary.
pub(crate) mod convert {
    use mmt_framework::signals::Vec3;
    use rapier3d_f64::math::Vector;

    pub fn to_rapier(v: &Vec3) -> Vector {
        Vector::new(v.x, v.y, v.z)
    }

    pub fn from_rapier(v: Vector) -> Vec3 {
        Vec3::new(v.x, v.y, v.z)
    }
}
