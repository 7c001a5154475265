//! Built-in submodels (§4): inertial (6DOF, §4.4), planar friction (3DOF,
//! §4.3) and cavity friction (1DOF, §4.5), with their regressions of
//! Appendix B and their renderings of §5.3.2 (eq. 5.2-5.7).
//!
//! Every force here is an interaction force (see `mmt_framework::signals`):
//! the force the manipulator exerts on the grasped object, world frame.

#![warn(missing_docs)]

mod cavity_friction;
mod common;
mod inertial;
mod planar_friction;

pub use cavity_friction::{CavityFriction, CavityFrictionConfig};
pub use inertial::{Inertial, InertialConfig};
pub use planar_friction::{PlanarFriction, PlanarFrictionConfig};

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}
