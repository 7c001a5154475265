//! Integration tests that need no process of their own, in one test
//! binary: each module was a test file of its own, and every test binary
//! links the whole workspace (zenoh among it), so one binary instead of
//! ten is nine links fewer per build.
//!
//! What stays a binary of its own: a test that installs a global allocator
//! (`tick_path_no_alloc`), sends signals (`interrupt`), measures timing
//! that other tests running beside it would disturb (`realtime`,
//! `two_sites`, `round_trip`, `starved_writer`, `sim_protocol`), snapshots
//! under its file's name (`cli`, `diagnostics`, `short_runs`, `stiction`,
//! `shared_object`), builds crates of its own (`new_plugin`), or needs a
//! feature (`franka_sim_run`). Kinds registered by one module's test
//! plugins (`containment`, `watchdog`) are in every module's registry; no
//! module counts kinds.

#[path = "../common/mod.rs"]
mod common;

mod containment;
mod delay;
mod design_citations;
mod feature_unification;
mod import_cycles;
mod learned_map;
mod lifecycle;
mod loader_fuzz;
mod multiple_model;
mod one_way_to_run;
mod overrides;
mod perceived_map;
mod pipeline_fuzz;
mod replay;
mod submodels;
mod sweep;
mod thesis_systems;
mod transparency;
mod watchdog;
mod worlds;
