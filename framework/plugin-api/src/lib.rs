//! # mmt-plugin-api
//!
//! What a plugin of `mmt` sees, and nothing above it: the signal types and
//! their sign convention ([`signals`]), the geometry submodels are placed on
//! ([`geometry`]), the F/T sensor model a regression removes ([`sensor`]),
//! the evaluation metrics of §6.4 ([`metrics`]), the seqlock drivers hand
//! samples over with ([`seqlock`]), the link key ([`link_key`]); range checks
//! ([`check`]), the map's objects and ids ([`map`]), the local model's
//! rendering ([`rendering`]), typed plugin params and the RON fragment parser
//! ([`params`]), the simulated world and session plan ([`world`]) and the
//! plugin traits of every family with their args ([`plugin`]).
//!
//! This crate depends on no runtime, no loader, no registry and no report:
//! `mmt-framework` builds those on top of it and re-exports every module
//! here under the same name, so a plugin writes `mmt_framework::plugin::…`
//! and registers through `mmt_framework`'s registry. `docs/architecture.md`
//! gives the layers.
//!
//! Section numbers (§) refer to the thesis *Design of a MMT system for an
//! environment with changeable dynamics* (Univ. of Twente, 2023).

#![warn(missing_docs)]

pub mod check;
pub mod geometry;
pub mod link_key;
pub mod map;
pub mod metrics;
pub mod params;
pub mod plugin;
pub mod rendering;
pub mod sensor;
pub mod seqlock;
pub mod signals;
pub mod world;
