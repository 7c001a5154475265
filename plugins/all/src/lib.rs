//! Links every built-in plugin family into the binary that depends on it.
//!
//! `inventory` registrations live in static constructors of each plugin
//! crate; a crate the binary never references could be dropped by the
//! linker, silently taking its kinds with it. [`link`] references each family
//! crate, and the snapshot of `mmt plugins` catches any kind that goes missing.

#![warn(missing_docs)]

use mmt_framework::registry::{DuplicateKind, Registry};

/// Forces every built-in family crate to be linked.
pub fn link() {
    mmt_submodels::link();
    mmt_estimators::link();
    mmt_sim::link();
    mmt_links::link();
    mmt_detectors::link();
    mmt_policies::link();
    mmt_omega6::link();
    mmt_franka::link();
    mmt_zenoh::link();
    mmt_mujoco::link();
}

/// A registry with every built-in kind.
pub fn registry() -> Result<Registry, DuplicateKind> {
    link();
    Registry::builtin()
}
