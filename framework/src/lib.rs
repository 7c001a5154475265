//! # mmt-framework
//!
//! The framework of `mmt`, a model-mediated teleoperation (MMT) runtime for
//! environments whose dynamics change. It knows no plugin. Bottom up: the
//! signal types and their sign convention ([`signals`]), the geometry
//! submodels are placed on ([`geometry`]), the F/T sensor model a regression
//! removes ([`sensor`]), the evaluation metrics of §6.4 ([`metrics`]); the
//! plugin API: range checks ([`check`]), the map ([`map`]), the local model's
//! rendering ([`rendering`]), typed plugin params ([`params`]), the
//! simulated world and session plan ([`world`]) and the plugin traits of every
//! family ([`plugin`]); signal conditioning ([`estimation`]), the teleop map
//! ([`teleop`]), what a run records ([`record`]), the learned map
//! ([`mapping`]); the registry that compiled-in and shared-object plugins
//! register with ([`registry`]), environment files and their diagnostics
//! ([`config`]), the runtime ([`runtime`]) and the report ([`report`]).
//! `docs/architecture.md` gives the layers.
//!
//! Section numbers (§) refer to the thesis *Design of a MMT system for an
//! environment with changeable dynamics* (Univ. of Twente, 2023).

#![warn(missing_docs)]

// The plugin API, the bottom layer, is a crate of its own so that Cargo
// keeps it below everything here; its modules keep their paths.
pub use mmt_plugin_api::{
    check, geometry, link_key, map, metrics, params, plugin, rendering, sensor, seqlock, signals,
    world,
};

pub mod config;
pub mod estimation;
pub mod mapping;
pub mod record;
pub mod registry;
pub mod report;
pub mod runtime;
pub mod teleop;

/// The framework's version; a shared-object plugin must have been built against
/// exactly this version.
pub const FRAMEWORK_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The compiler that built this framework; a shared-object plugin must have been
/// built by the same one.
pub const RUSTC_VERSION: &str = env!("MMT_RUSTC_VERSION");

/// A fingerprint of this framework's code (its source, comments left out,
/// hashed at build time): a shared-object plugin must have been built
/// against a framework with the same one, so that a change of the plugin
/// types' layout refuses the plugin even under the same version number.
pub const SOURCE_FINGERPRINT: &str = env!("MMT_SOURCE_FINGERPRINT");

#[doc(hidden)]
pub mod __private {
    //! Re-exports used by the registration macros; not part of the public API.
    pub use inventory;
}
