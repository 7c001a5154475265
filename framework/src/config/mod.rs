//! Environment files (RON): their schema, the loader with includes, plugin
//! parameters, and diagnostics that name file, line, column and field path.
//!
//! An environment file declares a whole run (design §7). Plugin entries read
//! `(kind: "planar_friction", params: (mu0: 0.4))`; `params` is deserialized by
//! the plugin's own typed config ([`params::PluginConfig`]) with its defaults.

pub mod build_hint;
pub mod cargo_library;
pub mod diagnostic;
pub mod environment;
pub mod loader;
pub mod overlay;
mod preflight;

pub use diagnostic::ConfigError;
pub use environment::{Environment, Gating, PluginEntry, Rig, RunSettings, SubmodelEntry, System};
pub use loader::{load, load_str, load_with_sources, Sources};
