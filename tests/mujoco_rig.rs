//! The shipped systems on the MuJoCo rig (`environments/mujoco/`): the
//! whole FR3 arm under the Franka driver's impedance law, a physics engine
//! this project did not write. Built with the `mujoco` feature only (CI
//! unpacks the pinned wheel's library with `.ci/mujoco` first):
//!     cargo test --features mujoco --test mujoco_rig
#![cfg(feature = "mujoco")]

#[path = "common/mod.rs"]
mod common;

use common::{assert_within_masters_limit, scored_run};
use mmt_framework::report::RunReport;

/// What holds of a run on either engine: it met every object and no
/// remote detection fired without contact; for an improved system
/// (`improved`: its device force's rate bounded at 200 N/s, the normal
/// load with the weight) also no tick moved the device force by more than
/// 0.2 N and the mass is within 3 % in every zone.
fn assert_sane(name: &str, seed: u64, r: &RunReport, objects: &[&str], improved: bool) {
    for o in objects {
        assert!(
            r.zones.iter().any(|z| z.object.as_deref() == Some(o)),
            "{name} seed {seed}: `{o}` never touched"
        );
    }
    assert!(
        r.false_detections.is_empty(),
        "{name} seed {seed}: {:?}",
        r.false_detections
    );
    for z in &r.zones {
        assert!(
            !improved || z.max_device_step <= 0.2 + 1e-9,
            "{name} seed {seed}, {} at {:.2} s: a {:.3} N step",
            z.zone,
            z.start,
            z.max_device_step
        );
        if let Some(m) = z.mass_error.filter(|_| improved) {
            assert!(
                m.abs() <= 0.03 * 0.35,
                "{name} seed {seed}, {} at {:.2} s: mass error {m}",
                z.zone,
                z.start
            );
        }
    }
}

#[test]
fn the_improved_system_renders_the_thesis_protocol_on_mujoco() {
    let name = "mujoco/proactive.ron";
    for seed in 1..=3 {
        let (_, r) = scored_run(name, seed);
        assert_sane(name, seed, &r, &["table", "cavity_block"], true);
        assert!(
            r.correct_fraction >= 0.95,
            "seed {seed}: right submodel {:.3}",
            r.correct_fraction
        );
        // Contact is rendered within the JND on every axis, on MuJoCo's
        // soft contacts and the arm's dynamics as on the rapier rig.
        assert_contact_within_jnd(&format!("seed {seed}"), &r);
        // μ within 0.03 of the geom friction MuJoCo applies: the friction
        // submodels leave out the slowing samples, where MuJoCo's
        // velocity-level friction acts along the motion (every sample:
        // 0.076 and 0.131 low).
        for z in r.zones.iter().filter(|z| z.zone != "Free") {
            let e = z.friction_error.unwrap();
            assert!(
                e.abs() <= 0.03,
                "seed {seed}, {} at {:.2} s: μ error {e:.3}",
                z.zone,
                z.start
            );
        }
    }
}

/// Every contact zone of `r` rendered within the JND (10 %) on every axis.
fn assert_contact_within_jnd(at: &str, r: &RunReport) {
    for z in r.zones.iter().filter(|z| z.zone != "Free") {
        for axis in 0..3 {
            let n = z.nrmse[axis].unwrap();
            assert!(
                n < 0.10,
                "{at}, {} at {:.2} s, axis {axis}: NRMSE {n:.3}",
                z.zone,
                z.start
            );
        }
    }
}

/// The map-free multiple-model system, its geometry learned from touch,
/// renders the protocol's contact within the JND on MuJoCo too (before it
/// learned the map: 93.1 % right, 12.9/11.9/12.7 %). Its μ carries
/// MuJoCo's friction bias, as the improved proactive system's does
/// (docs/guide/two-engines.md), so μ is not bounded here.
#[test]
fn the_map_free_system_renders_the_thesis_protocol_on_mujoco() {
    let name = "mujoco/multiple-model.ron";
    let (_, r) = scored_run(name, 1);
    assert_sane(name, 1, &r, &["table", "cavity_block"], true);
    assert!(
        r.correct_fraction >= 0.95,
        "right {:.3}",
        r.correct_fraction
    );
    assert_contact_within_jnd(name, &r);
}

/// The improved proactive system learning its map from touch, on MuJoCo.
/// The arm lags its target by 1.6 mm as it comes down to the pocket, so
/// the cube lands on the rim and slides in (on rapier's point mass it goes
/// straight in): the rim, learned as a surface, is absorbed into the pocket
/// once a wall says what it was, and both sites go on into the pocket
/// (before: the remote detector stayed on the removed rim and the cavity
/// was never rendered, 80.4 % right, the cavity 0 %).
#[test]
fn the_learned_map_system_goes_from_the_rim_into_the_pocket_on_mujoco() {
    let name = "mujoco/proactive-learned-map.ron";
    // Seed 2 also leaves the rim in the very tick the remote site detects
    // the pocket (the model manager once lost that detection to the
    // recall: 80.4 % right, the cavity never rendered).
    for seed in 1..=3 {
        let (_, r) = scored_run(name, seed);
        assert!(
            r.correct_fraction >= 0.95,
            "seed {seed}: right {:.3}",
            r.correct_fraction
        );
        let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
        assert!(
            cavity.correct_fraction >= 0.85,
            "seed {seed}: cavity right {:.3}",
            cavity.correct_fraction
        );
        assert_contact_within_jnd(name, &r);
        // The rim landing is the one remote detection without its truth: a
        // surface where the rig scores the cavity's block (see two-engines.md).
        assert!(r.false_detections.len() <= 1, "{:?}", r.false_detections);
        for z in &r.zones {
            assert!(
                z.max_device_step <= 0.2 + 1e-9,
                "seed {seed}, {}: {}",
                z.zone,
                z.max_device_step
            );
        }
    }
}

#[test]
fn the_thesis_systems_run_on_mujoco_within_the_masters_limit() {
    for name in ["mujoco/thesis-proactive.ron", "mujoco/thesis-reactive.ron"] {
        let (records, r) = scored_run(name, 1);
        assert!(r.zones.len() >= 3, "{name}: {} zones", r.zones.len());
        assert_within_masters_limit(name, &records);
        if name == "mujoco/thesis-proactive.ron" {
            assert_sane(name, 1, &r, &["table", "cavity_block"], false);
        }
    }
}

#[test]
fn the_improved_system_meets_every_object_of_the_oriented_worlds_on_mujoco() {
    for (world, objects) in [
        ("wall", &["wall", "table"][..]),
        ("slope", &["ramp", "table"][..]),
        ("boxes", &["crate_a", "turned_pocket"][..]),
    ] {
        for seed in 1..=3 {
            let name = format!("mujoco/{world}-improved.ron");
            let (_, r) = scored_run(&name, seed);
            assert_oriented_world(world, &name, seed, &r, objects);
        }
    }
}

/// What [`the_improved_system_meets_every_object_of_the_oriented_worlds_on_mujoco`]
/// asks of one run.
fn assert_oriented_world(world: &str, name: &str, seed: u64, r: &RunReport, objects: &[&str]) {
    assert_sane(name, seed, r, objects, true);
    assert!(
        r.correct_fraction >= 0.90,
        "{name} seed {seed}: right submodel {:.3}",
        r.correct_fraction
    );
    // μ within 0.03 of MuJoCo's geom friction on every visit of the
    // wall and the slope world (the slope's table, first visit: 0.170
    // off while the model manager asked REE of the rub's idle y
    // channel) and in the boxes' turned pocket (0.045 low while the
    // pocket's friction counted from 2 mm/s, where the object creeps
    // as it sticks). The crates are left: on a turned crate the two
    // channels part (crate a's first visit, 0.25 and 0.38 as the rub
    // turns from x to y: 0.038 low), and crate c on seed 2 is never
    // updated (its landing's impact informs μ more than the rub after it,
    // so the excitation criterion is never met; two-engines.md).
    for z in r.zones.iter().filter(|z| z.zone != "Free") {
        if world == "boxes" && !z.zone.starts_with("Cavity") {
            continue;
        }
        let e = z.friction_error.unwrap();
        assert!(
            e.abs() <= 0.03,
            "{name} seed {seed}, {} at {:.2} s: μ error {e:.3}",
            z.zone,
            z.start
        );
    }
}
