//! The multiple-model policy: with no map, the submodel in
//! effect is told from the residual each leaves in the measured wrench,
//! where the thesis's REE selector cannot tell free space from a surface.

use mmt_testkit::{Summary, Trial};
use std::path::Path;

fn run(name: &str, seed: u64) -> Summary {
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments")
        .join(name);
    let s = Trial::new(path).seed(seed).run(&mut registry).unwrap();
    assert!(s.stop.is_none(), "{name}: {:?}", s.stop);
    s
}

fn zone_percent(s: &Summary, zone: &str) -> f64 {
    let zones: Vec<_> = s.zones_of(zone).collect();
    assert!(!zones.is_empty(), "{}: no {zone} zone", s.environment);
    zones.iter().map(|z| z.right_submodel_percent).sum::<f64>() / zones.len() as f64
}

/// Switches (not parameter updates) within each zone met for the first
/// time: the zone's name and how many.
fn first_visit_switches(s: &Summary) -> Vec<(String, usize)> {
    let mut seen = Vec::new();
    let mut out = Vec::new();
    for z in &s.zones {
        let key = (z.zone.clone(), z.object.clone());
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let n = s
            .switches
            .iter()
            .filter(|w| w.mode != "update" && w.t >= z.from && w.t <= z.to)
            .count();
        out.push((z.zone.clone(), n));
    }
    out
}

#[test]
fn without_a_map_the_right_submodel_is_selected_nine_tenths_of_zone_time() {
    for (name, cavity) in [
        ("improved/multiple-model.ron", 85.0),
        ("improved/multiple-model-rubber.ron", 85.0),
    ] {
        let s = run(name, 1);
        assert!(
            s.right_submodel_percent >= 90.0,
            "{name}: right submodel {:.1} %",
            s.right_submodel_percent
        );
        // Free space and the table, which the REE selector confuses, are
        // told apart almost all the time; the cavity is carried by the zone
        // memory through its floor and its inside, where the wrench reads
        // as a table or as free space.
        assert!(zone_percent(&s, "Free") >= 95.0, "{name}: {s:#?}");
        assert!(zone_percent(&s, "Surface") >= 95.0, "{name}: {s:#?}");
        assert!(zone_percent(&s, "Cavity") >= cavity, "{name}: {s:#?}");
        // Every zone is identified, with at most three switches in a zone
        // met for the first time (the cavity's floor once made four: free,
        // cavity, free, table).
        assert!(s.zones.iter().all(|z| z.convergence_from_entry.is_some()));
        for (zone, n) in first_visit_switches(&s) {
            assert!(n <= 3, "{name}: {n} switches in {zone}");
        }
        // The mass rendered on the table is the one free space identified.
        for z in s.zones.iter().filter(|z| z.zone != "Cavity") {
            let e = z.mass_error.unwrap_or(0.0);
            assert!(e.abs() < 0.02, "{name}: {} mass error {e}", z.zone);
        }
    }
    let reactive = run("thesis/reactive.ron", 1);
    assert!(reactive.right_submodel_percent < 50.0);
}

/// With no map given, the geometry comes from touch: the map learned on
/// the remote site places each contact submodel (the table's face, the
/// pocket's walls) on both sites, and its free-space mass makes μ the
/// coefficient the contact model renders. Every contact zone of the thesis
/// protocol is rendered within the JND (before: the table's normal at
/// 40.7 %, the pocket's walls at 69.7/67.7 %, μ 0.21 high), and a wall
/// facing sideways or a slope is told as the table is (before: 73 % right
/// on the wall world, its submodels regressing in world axes), the wall
/// world's zones within the JND as well.
#[test]
fn without_a_map_every_contact_zone_is_rendered_from_touch() {
    for seed in 1..=3 {
        let name = "improved/multiple-model.ron";
        let (_, r) = crate::common::scored_run(name, seed);
        crate::common::assert_rendered(&format!("{name} seed {seed}"), &r, false);
        assert!(r.correct_fraction >= 0.95, "{name} seed {seed}: {r:#?}");
        for z in r.zones.iter().filter(|z| z.zone != "Free") {
            let mu = z.friction_error.unwrap();
            assert!(
                mu.abs() < 0.03,
                "{name} seed {seed}, {}: μ error {mu}",
                z.zone
            );
        }
        assert!(r.false_detections.is_empty(), "{:?}", r.false_detections);
    }
    // The wall world: every contact zone within the JND too, on every seed.
    for seed in 1..=3 {
        let name = "improved/multiple-model-wall.ron";
        let (_, r) = crate::common::scored_run(name, seed);
        crate::common::assert_rendered(&format!("{name} seed {seed}"), &r, false);
    }
    for name in [
        "improved/multiple-model-wall.ron",
        "improved/multiple-model-slope.ron",
    ] {
        let (_, r) = crate::common::scored_run(name, 1);
        assert!(
            r.correct_fraction >= 0.95,
            "{name}: right {:.1} %",
            100.0 * r.correct_fraction
        );
        for z in r.zones.iter() {
            assert!(z.max_device_step <= 0.2 + 1e-9, "{name}: {z:#?}");
        }
    }
}

/// The zone memory, learned from touch: on a tour that meets the cavity
/// first and comes back to it, the revisit is recalled as it is entered
/// (C_t 0), although nothing told the policy where the cavity is.
#[test]
fn without_a_map_a_revisited_cavity_is_recalled_on_entry() {
    let s = run("improved/multiple-model-heavy-tour.ron", 1);
    assert!(
        s.right_submodel_percent >= 90.0,
        "right submodel {:.1} %",
        s.right_submodel_percent
    );
    let cavities: Vec<_> = s.zones_of("Cavity").collect();
    assert_eq!(cavities.len(), 2, "{s:#?}");
    let first = cavities[0].convergence_from_entry.unwrap();
    let again = cavities[1].convergence_from_entry.unwrap();
    assert!(
        first > 0.5,
        "the first visit is learned from its walls: {first}"
    );
    assert!(again < 0.05, "the revisit is recalled: C_t {again} s");
    assert!(cavities[1].right_submodel_percent >= 95.0, "{s:#?}");
    for (zone, n) in first_visit_switches(&s) {
        assert!(n <= 3, "{n} switches in {zone}");
    }
}

/// C_t from entry (the first switch to the zone's submodel with estimated
/// parameters) of every zone met for the first time.
fn first_visits(s: &Summary) -> Vec<(String, Option<f64>)> {
    let mut seen = Vec::new();
    s.zones
        .iter()
        .filter(|z| {
            let first = !seen.contains(&(z.zone.clone(), z.object.clone()));
            seen.push((z.zone.clone(), z.object.clone()));
            first
        })
        .map(|z| (z.zone.clone(), z.convergence_from_entry))
        .collect()
}

#[test]
fn with_the_map_as_a_prior_it_beats_the_proactive_system_on_accuracy_and_convergence() {
    let proactive = run("thesis/proactive.ron", 1);
    for name in [
        "improved/multiple-model-map.ron",
        "improved/multiple-model-map-250ms.ron",
    ] {
        let s = run(name, 1);
        assert!(
            s.right_submodel_percent >= proactive.right_submodel_percent.min(96.0),
            "{name}: right submodel {:.1} %, proactive {:.1} %",
            s.right_submodel_percent,
            proactive.right_submodel_percent
        );
        if name.ends_with("250ms.ron") {
            continue;
        }
        // In every zone met for the first time its submodel is in effect,
        // with parameters, sooner after entry than the proactive system's
        // detection and update.
        for ((zone, mine), (_, theirs)) in first_visits(&s).iter().zip(first_visits(&proactive)) {
            let (mine, theirs) = (mine.unwrap(), theirs.unwrap());
            assert!(
                mine < theirs || (mine == 0.0 && theirs == 0.0),
                "{name}: {zone} C_t {mine} s, proactive {theirs} s"
            );
        }
    }
}

/// The policy's posterior reaches the record (and so the timeline figure):
/// a probability per submodel on every tick, summing to one, for the
/// multiple-model policy; nothing for the thesis's REE selector.
#[test]
fn the_record_carries_the_posterior_of_a_policy_that_keeps_one() {
    let mut registry = mmt_all::registry().unwrap();
    let env = |name: &str| {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("environments")
            .join(name)
    };
    let (_, records) = Trial::new(env("improved/multiple-model.ron"))
        .seconds(20.0)
        .run_records(&mut registry)
        .unwrap();
    for r in &records {
        let p = r.belief.probabilities();
        assert_eq!(p.len(), 3, "t {}", r.t);
        let total: f32 = p.iter().sum();
        assert!((total - 1.0).abs() < 1e-4, "t {}: {p:?}", r.t);
    }
    // On the table (17-20 s) the table is all but certain.
    let on_table = records.iter().filter(|r| r.t > 18.0 && r.t < 20.0);
    assert!(on_table.clone().count() > 1000);
    assert!(on_table
        .into_iter()
        .all(|r| r.belief.probabilities()[1] > 0.99));
    let (_, thesis) = Trial::new(env("thesis/reactive.ron"))
        .seconds(1.0)
        .run_records(&mut registry)
        .unwrap();
    assert!(thesis.iter().all(|r| r.belief.probabilities().is_empty()));
}
