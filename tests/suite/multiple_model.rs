//! The multiple-model policy (issue 14): with no map, the submodel in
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

#[test]
fn without_a_map_the_right_submodel_is_selected_nine_tenths_of_zone_time() {
    for name in [
        "improved/multiple-model.ron",
        "improved/multiple-model-rubber.ron",
    ] {
        let s = run(name, 1);
        assert!(
            s.right_submodel_percent >= 90.0,
            "{name}: right submodel {:.1} %",
            s.right_submodel_percent
        );
        // Free space and the table, which the REE selector confuses, are
        // told apart almost all the time; the cavity is identified.
        assert!(zone_percent(&s, "Free") >= 95.0, "{name}: {s:#?}");
        assert!(zone_percent(&s, "Surface") >= 95.0, "{name}: {s:#?}");
        assert!(zone_percent(&s, "Cavity") >= 50.0, "{name}: {s:#?}");
        // The mass rendered on the table is the one free space identified.
        for z in s.zones.iter().filter(|z| z.zone != "Cavity") {
            let e = z.mass_error.unwrap_or(0.0);
            assert!(e.abs() < 0.02, "{name}: {} mass error {e}", z.zone);
        }
    }
    let reactive = run("thesis/reactive.ron", 1);
    assert!(reactive.right_submodel_percent < 50.0);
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
