//! Environment files (RON): their schema, the loader with includes, plugin
//! parameters, and diagnostics that name file, line, column and field path.
//!
//! An environment file declares a whole run (DESIGN §7). Plugin entries read
//! `(kind: "planar_friction", params: (mu0: 0.4))`; `params` is deserialized by
//! the plugin's own typed config ([`params::PluginConfig`]) with its defaults.

pub mod build_hint;
pub mod cargo_library;
pub mod check;
pub mod diagnostic;
pub mod environment;
pub mod grasped;
pub mod loader;
pub mod overlay;
pub mod params;
pub mod scenario;
pub mod shape;
pub mod solid;
pub mod span;
pub mod world;

pub use diagnostic::ConfigError;
pub use environment::{Environment, Gating, PluginEntry, Rig, RunSettings, SubmodelEntry, System};
pub use loader::{load, load_str, load_with_sources, Sources};
/// `#[derive(PluginConfig)]`: the parameter documentation from the fields (see `mmt_derive`).
pub use mmt_derive::PluginConfig;
pub use params::{ParamDoc, PluginConfig};
pub use scenario::Scenario;
pub use world::World;

/// The RON options every environment file is read with: `Some` may be left
/// out (`policy: (kind: "x")` instead of `policy: Some((kind: "x"))`).
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}
