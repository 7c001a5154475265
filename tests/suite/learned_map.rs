//! A map learned from touch: the improved proactive system with
//! its map begun empty identifies every zone, detects each object on its
//! first visit and recalls it on every revisit, learns the surfaces within
//! 2 mm and 2° and the cavity's walls within 2 mm, and selects the right
//! submodel within 3 points of the same system given the map: on the thesis
//! protocol (seeds 1-3), with 250 ms one-way delay, and on worlds and tours
//! of this project's own; and renders every contact zone, first visits
//! included, within the JND. A given map that is wrong is
//! corrected by touch.

use crate::common::{assert_rendered, scored_run};
use mmt_framework::mapping::{learned_from, score, ObjectScore};
use mmt_framework::plugin::SwitchMode;
use mmt_framework::record::TickRecord;
use mmt_framework::report::RunReport;
use std::path::Path;

/// The learned map of a run, scored against the run's world.
fn learned(name: &str, records: &[TickRecord]) -> Vec<ObjectScore> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments")
        .join(name);
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    score(&learned_from(records), &env.world)
}

/// Every zone identified; the first visit of each object a detection
/// with its C_t reported, every revisit a recall at entry.
fn assert_detected_then_recalled(at: &str, r: &RunReport) {
    for z in &r.zones {
        let zone = format!("{at}: {} on {:?} at {:.2} s", z.zone, z.object, z.start);
        let ct = z
            .convergence_from_entry
            .unwrap_or_else(|| panic!("{zone}: never identified"));
        if z.zone == "Free" {
            continue;
        }
        if z.revisit {
            assert_eq!(ct, 0.0, "{zone}: a revisit is a recall");
            assert!(
                z.switches.iter().any(|s| s.mode == "recall"),
                "{zone}: {:?}",
                z.switches
            );
        } else {
            assert!(
                z.switches.iter().any(|s| s.mode == "detection"),
                "{zone}: the first visit is a detection: {:?}",
                z.switches
            );
            assert!(z.convergence_from_detection.is_some(), "{zone}: no C_t");
        }
    }
}

/// Each object the run touched was learned, surfaces within 2 mm and 2°,
/// cavities' walls within 2 mm and 2°.
fn assert_learned(at: &str, r: &RunReport, map: &[ObjectScore]) {
    for z in r.zones.iter().filter(|z| z.zone != "Free") {
        let object = z.object.as_deref().unwrap();
        let learned: Vec<&ObjectScore> = map
            .iter()
            .filter(|o| o.truth.as_deref() == Some(object))
            .collect();
        assert_eq!(learned.len(), 1, "{at}: `{object}` learned as {map:?}");
        let o = learned[0];
        match o.kind {
            "surface" => {
                assert!(o.position_error < 0.002, "{at}: {o:?}");
                assert!(o.orientation_error.unwrap() < 2.0, "{at}: {o:?}");
            }
            _ => {
                assert!(o.wall_error.unwrap() < 0.002, "{at}: {o:?}");
                assert!(o.orientation_error.unwrap() < 2.0, "{at}: {o:?}");
            }
        }
    }
}

#[test]
fn the_thesis_protocol_learns_its_map_and_scores_as_with_the_map_given() {
    for seed in 1..=3 {
        let at = format!("proactive-learned-map seed {seed}");
        let (records, r) = scored_run("improved/proactive-learned-map.ron", seed);
        let (_, given) = scored_run("improved/proactive.ron", seed);
        assert_detected_then_recalled(&at, &r);
        let map = learned("improved/proactive-learned-map.ron", &records);
        assert_learned(&at, &r, &map);
        // The table slid on past the strokes that taught it, the pocket's
        // walls from the first push on them: each rendered as it grows.
        assert_rendered(&at, &r, false);
        assert_eq!(map.len(), 2, "{at}: the table and the cavity: {map:?}");
        assert!(
            r.correct_fraction >= given.correct_fraction - 0.03,
            "{at}: right {:.3} against {:.3} with the map given",
            r.correct_fraction,
            given.correct_fraction
        );
    }
}

#[test]
fn a_map_learned_over_250_ms_of_delay_scores_as_with_the_map_given() {
    let at = "proactive-learned-map-250ms";
    let (records, r) = scored_run("improved/proactive-learned-map-250ms.ron", 1);
    let (_, given) = scored_run("improved/proactive-250ms.ron", 1);
    assert_detected_then_recalled(at, &r);
    let map = learned("improved/proactive-learned-map-250ms.ron", &records);
    assert_learned(at, &r, &map);
    assert!(
        r.correct_fraction >= given.correct_fraction - 0.03,
        "{at}: right {:.3} against {:.3}",
        r.correct_fraction,
        given.correct_fraction
    );
}

#[test]
fn worlds_of_our_own_are_learned_and_revisited_by_recall() {
    // Every pocket's walls within 2 mm, those not felt too: they are
    // mirrored about where the object went down into the pocket (the raised
    // lab's pocket leaves 10 mm of play a side and its tour pushes one wall
    // only; two pockets' B leaves 2 mm and is entered at its centre).
    // Each against the same world and tour with the map given.
    // Rendered within the JND in every contact zone, first visits
    // included: the ramp's first visit, regressed in the frame of the
    // ramp's first rough fit, rendered its friction 40-50 % high (NRMSE
    // 19-26 % along the slide) until the remote placement followed the fit.
    for (world, given) in [
        ("heavy-tour", "improved/heavy-lab-tour.ron"),
        ("boxes", "worlds/boxes-improved.ron"),
        ("wall", "worlds/wall-improved.ron"),
        ("slope", "worlds/slope-improved.ron"),
        ("two-pockets", "improved/two-pockets.ron"),
        ("raised-lab", "improved/raised-lab.ron"),
        // The cavity first, approached on a slant.
        ("long-session", "improved/long-session.ron"),
    ] {
        let name = &format!("improved/learned-map-{world}.ron");
        let (records, r) = scored_run(name, 1);
        let (_, given) = scored_run(given, 1);
        assert_detected_then_recalled(name, &r);
        assert_learned(name, &r, &learned(name, &records));
        assert_rendered(name, &r, false);
        assert!(
            r.correct_fraction >= given.correct_fraction - 0.03,
            "{name}: right {:.3} against {:.3} with the map given",
            r.correct_fraction,
            given.correct_fraction
        );
        assert!(
            r.zones.iter().any(|z| z.revisit && z.zone != "Free"),
            "{name}: no revisit"
        );
    }
}

/// Two pockets: each is learned as its own object, not one merged with
/// the other, and recalled when met again (the recall may come a little
/// before the zone's own lead of 1 s).
#[test]
fn two_pockets_are_learned_apart_and_each_recalled() {
    let name = "improved/learned-map-two-pockets.ron";
    let (records, r) = scored_run(name, 1);
    let map = learned(name, &records);
    for pocket in ["pocket_a", "pocket_b"] {
        let learned: Vec<_> = map
            .iter()
            .filter(|o| o.truth.as_deref() == Some(pocket))
            .collect();
        assert_eq!(learned.len(), 1, "{pocket}: {map:?}");
        assert!(learned[0].wall_error.unwrap() < 0.002, "{:?}", learned[0]);
        let revisit = r
            .zones
            .iter()
            .find(|z| z.revisit && z.object.as_deref() == Some(pocket))
            .unwrap();
        // The recall may come before the zone's own lead of 1 s.
        let recalled = records.iter().any(|k| {
            k.switched
                && k.t >= revisit.start - 2.0
                && k.t <= revisit.end
                && k.selection
                    .is_some_and(|s| s.mode == SwitchMode::Recall && s.submodel == 2)
        });
        assert!(recalled, "{pocket}: no recall of the cavity on its revisit");
        assert!(
            revisit.correct_fraction > 0.95,
            "{pocket}: {}",
            revisit.correct_fraction
        );
    }
    assert!(r.correct_fraction >= 0.90, "{}", r.correct_fraction);
}

#[test]
fn a_table_given_20_mm_off_is_corrected_by_touch() {
    let (_, wrong) = scored_run("improved/wrong-table-map.ron", 1);
    let table = |r: &RunReport| {
        r.zones
            .iter()
            .find(|z| z.object.as_deref() == Some("table"))
            .map(|z| z.correct_fraction)
            .unwrap()
    };
    assert!(
        table(&wrong) < 0.1,
        "the wrong map misses the table: {}",
        table(&wrong)
    );
    let name = "improved/learned-map-corrects-table.ron";
    let (records, r) = scored_run(name, 1);
    assert!(table(&r) > 0.95, "corrected: {}", table(&r));
    assert_detected_then_recalled(name, &r);
    let map = learned(name, &records);
    let t = map
        .iter()
        .find(|o| o.truth.as_deref() == Some("table"))
        .unwrap();
    assert_eq!(
        t.object, 0,
        "the given table's entry is corrected, not doubled: {map:?}"
    );
    assert!(t.position_error < 0.002, "{t:?}");
    assert!(r.correct_fraction > wrong.correct_fraction + 0.2);
}

#[test]
fn a_learned_map_whose_submodels_do_not_model_its_shapes_is_refused_before_a_run() {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("learned-map-swapped.ron");
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::write(
        &path,
        format!(
            "Environment(include: [\"{root}/environments/improved/proactive-learned-map.ron\"], system: (map: (prior: Empty, learn: Some((surface: \"cavity\", cavity: Some(\"table\"))))))"
        ),
    )
    .unwrap();
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    let problems = registry.preflight(&env);
    assert!(
        problems
            .iter()
            .any(|p| p.starts_with("system.map.learn.surface:") && p.contains("cavity_friction")),
        "{problems:?}"
    );
    let built = mmt_framework::runtime::build(&env, &registry);
    assert!(built.is_err(), "a run of it must not begin");
}
