//! The improved proactive system over a delayed link, scored as the report
//! pairs it: the force rendered when each command was sent against the
//! force the robot measured executing it. With the exact map and the
//! contact rendered from the local detection, every contact zone stays
//! within the JND at 250, 500 and 1000 ms one way, where the same-instant
//! figure (which counts the delay as model error) does not, and where the
//! system that waits for both sites to agree renders free space through
//! the round trip after the first touch.

use crate::common::{assert_within_masters_limit, scored_run, scored_run_of};
use mmt_framework::report::{RunReport, Zone};
use std::path::{Path, PathBuf};

/// `improved/proactive-over-delay.ron` with `one_way_s` of delay on the
/// in-process link, written where the tests keep their files.
fn over_delay(one_way_s: f64) -> PathBuf {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments/improved/proactive-over-delay.ron");
    let path = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("proactive-over-delay-{}ms.ron", one_way_s * 1e3));
    let text = format!(
        "Environment(include: [{:?}], link: (kind: \"delay\", params: (one_way_s: {one_way_s})))",
        shipped.display().to_string()
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn contact_zones(r: &RunReport) -> impl Iterator<Item = &Zone> {
    r.zones.iter().filter(|z| z.zone != "Free")
}

/// Within the JND per axis, or 1.5x the noise floor where the zone hardly
/// moves along the axis (as `assert_rendered` asks of the same-instant one).
fn within_jnd(n: f64, floor: f64) -> bool {
    n < 0.10 || n <= 1.5 * floor
}

// One test per delay, so that the suite's threads share the nine runs.
#[test]
fn with_the_exact_map_the_paired_contact_nrmse_stays_within_the_jnd_at_250_ms() {
    paired_contact_within_the_jnd_at(0.25);
}

#[test]
fn with_the_exact_map_the_paired_contact_nrmse_stays_within_the_jnd_at_500_ms() {
    paired_contact_within_the_jnd_at(0.5);
}

#[test]
fn with_the_exact_map_the_paired_contact_nrmse_stays_within_the_jnd_at_1_s() {
    paired_contact_within_the_jnd_at(1.0);
}

/// Seeds 1-3 over `one_way_s`: no false detection, both contact zones
/// found, right paired ≥ 99 %, every contact zone's paired NRMSE within the
/// JND where the same-instant one is not, device steps ≤ 0.2 N.
fn paired_contact_within_the_jnd_at(one_way_s: f64) {
    for seed in 1..=3 {
        let name = format!("proactive-over-delay at {one_way_s} s, seed {seed}");
        let (records, r) = scored_run_of(&over_delay(one_way_s), &name, seed);
        assert_within_masters_limit(&name, &records);
        assert!(
            r.false_detections.is_empty(),
            "{name}: {:?}",
            r.false_detections
        );
        assert_eq!(contact_zones(&r).count(), 2, "{name}: {:?}", r.zones);
        // Paired by command the selection is right as without delay; the
        // same instant scores the delay (below 99 % from 500 ms on).
        let paired = r.correct_fraction_paired.unwrap();
        assert!(paired >= 0.99, "{name}: right {paired:.3} paired");
        for z in contact_zones(&r) {
            for axis in 0..3 {
                let (paired, floor) = (z.nrmse_paired[axis].unwrap(), z.noise_floor[axis].unwrap());
                assert!(
                    within_jnd(paired, floor),
                    "{name}, {} axis {axis}: paired NRMSE {paired:.3} (floor {floor:.3})",
                    z.zone
                );
            }
            // The same instant scores the delay: above the JND on some axis.
            let same: Vec<f64> = z.nrmse.iter().map(|n| n.unwrap()).collect();
            assert!(
                same.iter().any(|n| *n > 0.10),
                "{name}, {}: {same:?}",
                z.zone
            );
            assert!(z.max_device_step <= 0.2 + 1e-9, "{name}: {z:?}");
        }
    }
}

#[test]
fn waiting_for_both_sites_to_agree_renders_free_space_a_round_trip_into_the_table() {
    // The shipped improved system over 250 ms: the first touch is rendered
    // only when the remote detection has come back, 0.5 s after the command
    // that made it; the table's normal is then the paired figure's worst.
    let (_, waits) = scored_run("improved/proactive-250ms.ron", 1);
    let (_, leads) = scored_run_of(&over_delay(0.25), "over delay", 1);
    let table = |r: &RunReport| {
        r.zones
            .iter()
            .find(|z| z.zone == "Surface")
            .unwrap()
            .clone()
    };
    let (w, l) = (table(&waits), table(&leads));
    // Free space selected for the round trip: right less often, paired.
    let right = |r: &RunReport| r.correct_fraction_paired.unwrap();
    assert!(
        right(&waits) + 0.01 < right(&leads),
        "{} {}",
        right(&waits),
        right(&leads)
    );
    let z = |t: &Zone| t.nrmse_paired[2].unwrap();
    assert!(z(&w) > 0.10, "{w:?}");
    assert!(z(&l) < 0.02, "{l:?}");
    // Later in the zone both render the same table: the difference is the
    // round trip at its start.
    let surface = |t: &Zone| t.convergence_from_entry.unwrap();
    assert!((surface(&w) - surface(&l)).abs() < 0.05, "{w:?} {l:?}");
}
