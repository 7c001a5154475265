//! Worlds beyond the thesis lab: a wall beside the table, a 15°
//! ramp, crates turned on the table and a turned pocket. On each, both
//! proactive systems (the thesis's and the improved one) identify every
//! zone, select the right submodel at least 90 % of zone time over seeds
//! 1-3, and recall every zone they meet again; the improved system renders
//! contact on the wall, the ramp, the crates and the pocket within the JND (or 1.5x the sensor's
//! noise floor on an axis the zone hardly loads) and learns each object's
//! friction in the frame of its own face.

use crate::common::{assert_within_masters_limit, scored_run};
use mmt_framework::report::RunReport;

/// Every zone identified (the right submodel rendered with estimated or
/// recalled parameters at some point), every revisit a recall at entry,
/// every object of `objects` visited, and the right submodel at least
/// 90 % of zone time.
fn assert_identified(name: &str, seed: u64, r: &RunReport, objects: &[&str]) {
    assert!(
        r.correct_fraction >= 0.90,
        "{name} seed {seed}: right submodel {:.3}",
        r.correct_fraction
    );
    for z in &r.zones {
        let at = format!(
            "{name} seed {seed}, {} on {:?} at {:.2} s",
            z.zone, z.object, z.start
        );
        let ct = z
            .convergence_from_entry
            .unwrap_or_else(|| panic!("{at}: never identified"));
        if z.revisit && z.zone != "Free" {
            assert_eq!(ct, 0.0, "{at}: a revisit is a recall");
        }
    }
    for o in objects {
        assert!(
            r.zones.iter().any(|z| z.object.as_deref() == Some(o)),
            "{name} seed {seed}: `{o}` never touched"
        );
        assert!(
            r.zones
                .iter()
                .any(|z| z.object.as_deref() == Some(o) && z.revisit),
            "{name} seed {seed}: `{o}` never met again"
        );
    }
}

/// Every axis of every zone on `object` within the JND or 1.5x its noise floor.
fn assert_rendered_on(name: &str, seed: u64, r: &RunReport, object: &str) {
    let mut zones = 0;
    for z in r
        .zones
        .iter()
        .filter(|z| z.object.as_deref() == Some(object))
    {
        zones += 1;
        for axis in 0..3 {
            let (n, floor) = (z.nrmse[axis].unwrap(), z.noise_floor[axis].unwrap());
            assert!(
                n < 0.10 || n <= 1.5 * floor,
                "{name} seed {seed}, {object} at {:.2} s, axis {axis}: NRMSE {n:.3}, noise floor {floor:.3}",
                z.start
            );
        }
    }
    assert!(zones >= 1, "{name}: {object} never met");
}

/// μ within 0.03 and the mass within 3 % in every contact zone: each
/// object's own friction, learned in the frame of its own face.
fn assert_learned(name: &str, seed: u64, r: &RunReport) {
    for z in r.zones.iter().filter(|z| z.zone != "Free") {
        let at = format!("{name} seed {seed}, {:?} at {:.2} s", z.object, z.start);
        let mu = z.friction_error.unwrap_or_else(|| panic!("{at}: no μ"));
        assert!(mu.abs() <= 0.03, "{at}: μ error {mu}");
        let m = z.mass_error.unwrap_or_else(|| panic!("{at}: no mass"));
        assert!(m.abs() <= 0.03 * 0.35, "{at}: mass error {m}");
    }
}

/// Runs `world` with both systems and seeds 1-3.
fn check_world(world: &str, objects: &[&str], rendered: &[&str]) {
    for system in ["thesis-proactive", "improved"] {
        let name = format!("worlds/{world}-{system}.ron");
        for seed in 1..=3 {
            let (_, r) = scored_run(&name, seed);
            assert_identified(&name, seed, &r, objects);
            if system == "improved" {
                assert_learned(&name, seed, &r);
                for object in rendered {
                    assert_rendered_on(&name, seed, &r, object);
                }
            }
        }
    }
}

#[test]
fn a_wall_is_identified_recalled_and_rendered_as_measured() {
    check_world("wall", &["wall", "table"], &["wall"]);
}

#[test]
fn a_ramp_is_identified_recalled_and_rendered_as_measured() {
    check_world("slope", &["ramp", "table"], &["ramp"]);
}

#[test]
fn turned_crates_and_a_turned_pocket_are_identified_recalled_and_rendered() {
    check_world(
        "boxes",
        &["crate_a", "turned_pocket"],
        &["crate_a", "crate_b", "crate_c", "turned_pocket"],
    );
}

#[test]
fn the_thesis_reactive_system_runs_on_every_world_within_the_masters_limit() {
    for world in ["wall", "slope", "boxes"] {
        let name = format!("worlds/{world}-thesis-reactive.ron");
        let (records, r) = scored_run(&name, 1);
        // With no map it confuses the submodels, as on the thesis lab, but
        // every force it sends is finite and within the omega.6's 12 N.
        assert!(!r.zones.is_empty(), "{name}");
        assert_within_masters_limit(&name, &records);
    }
}
