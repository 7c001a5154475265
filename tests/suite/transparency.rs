//! Transparent rendering (design §10): the improved system's proxy renders
//! what the remote F/T measures, and no switch, update or clutch release
//! steps the device force, on the thesis protocol and on worlds and
//! scenarios of this project's own; the thesis's direct rendering does not.
//! With the improved identification (weight in the normal load, the mass
//! known in contact, updates on excitation, refinement) μ and the mass are
//! learned, and no rendered parameter leaves its physical range.

use mmt_framework::record::TickRecord;
use mmt_framework::report::RunReport;

use crate::common::scored_run as run;

/// The largest one-tick change of the device force over the whole run, N.
fn largest_step(records: &[TickRecord]) -> f64 {
    records
        .windows(2)
        .map(|w| (w[1].device.force - w[0].device.force).norm())
        .fold(0.0, f64::max)
}

/// The remote site confirms every contact zone met for the first time
/// within 0.2 s of the measured force's departure from its free-space
/// prediction, and detects nothing the truth does not have.
fn assert_detected_fast(name: &str, r: &RunReport) {
    assert!(
        r.false_detections.is_empty(),
        "{name}: {:?}",
        r.false_detections
    );
    let mut checked = 0;
    for z in r.zones.iter().filter(|z| !z.revisit) {
        if let Some(departure) = z.force_departure {
            let latency = z.detection_latency.unwrap_or(f64::INFINITY);
            assert!(
                (0.0..=0.2).contains(&latency),
                "{name}, {} at {:.2} s: force departed at {departure:.3} s, remote detection {:?}",
                z.zone,
                z.start,
                z.remote_detection
            );
            checked += 1;
        }
    }
    assert!(checked >= 1, "{name}: no contact zone had a departure");
}

/// The bounds every improved run must hold, whatever the world and delay.
fn assert_smooth(name: &str, records: &[TickRecord], r: &RunReport) {
    assert_detected_fast(name, r);
    assert!(records.len() > 10_000, "{name}: {} ticks", records.len());
    for rec in records {
        assert!(rec.device.is_finite(), "{name}: t = {}", rec.t);
        assert!(
            rec.device.force.norm() <= 12.0 + 1e-9,
            "{name}: t = {}",
            rec.t
        );
    }
    let step = largest_step(records);
    assert!(step <= 0.2 + 1e-9, "{name}: a {step:.3} N step");
    assert!(r.zones.len() >= 3, "{name}: {} zones", r.zones.len());
    for z in &r.zones {
        // At most one recall into each zone entry: the local detector's
        // hysteresis holds a position that hovers at an edge.
        let recalls = z
            .switches
            .iter()
            .filter(|s| s.mode == "recall" && s.submodel == z.submodel)
            .count();
        // No refine storm: a cavity confirmed at its rim, before any wall
        // is touched, refined μ 70 times in a second (from 2.0 down) while
        // the lateral force was the sensor's noise.
        let updates = z.switches.iter().filter(|s| s.mode == "update").count();
        assert!(
            updates <= 6,
            "{name}, {} at {:.2} s: {updates} updates, {:?}",
            z.zone,
            z.start,
            z.switches
        );
        assert!(
            recalls <= 1,
            "{name}, {} at {:.2} s: {recalls} recalls, {:?}",
            z.zone,
            z.start,
            z.switches
        );
        assert!(
            z.device_rate_rms <= 2.0 * z.measured_rate_rms,
            "{name}, {} at {:.2} s: rendered rate {:.1} N/s against measured {:.1} N/s",
            z.zone,
            z.start,
            z.device_rate_rms,
            z.measured_rate_rms
        );
    }
}

#[test]
fn the_proxy_renders_contact_as_the_robot_measures_it_on_the_thesis_protocol() {
    for seed in 1..=3 {
        let (records, r) = run("improved/proactive.ron", seed);
        assert_smooth("improved/proactive.ron", &records, &r);
        assert_physical("improved/proactive.ron", &records);
        assert_transparent("improved/proactive.ron", &r, 0.35);
        let zone = |name: &str| r.zones.iter().find(|z| z.zone == name).unwrap();
        // In the cavity and on the table every axis is within the JND.
        let cavity = zone("Cavity");
        for (axis, n) in cavity.nrmse.iter().enumerate() {
            assert!(n.unwrap() < 0.10, "seed {seed}, cavity axis {axis}: {n:?}");
        }
        let surface = zone("Surface");
        assert!(
            surface.nrmse[2].unwrap() < 0.10,
            "seed {seed}: {:?}",
            surface.nrmse
        );
        // In the first free zone the lateral axes are at the sensor's noise.
        let free = zone("Free");
        for axis in 0..2 {
            let (n, floor) = (free.nrmse[axis].unwrap(), free.noise_floor[axis].unwrap());
            assert!(
                n < 0.10 || n <= 1.5 * floor,
                "seed {seed}, free axis {axis}: {n} vs {floor}"
            );
        }
    }
}

/// Every zone's every axis within the JND, or (an axis the zone hardly
/// moves, where noise dominates its small range) within 1.5x its noise floor;
/// and μ and the mass identified in every contact zone.
fn assert_transparent(name: &str, r: &RunReport, mass: f64) {
    crate::common::assert_rendered(name, r, true);
    assert_identified(name, r, mass, 0);
}

/// μ within 0.03 and the mass within 3 % in every zone from the
/// `from`-th (0-based) on.
fn assert_identified(name: &str, r: &RunReport, mass: f64, from: usize) {
    for z in r.zones.iter().skip(from) {
        if let Some(mu) = z.friction_error {
            assert!(
                mu.abs() <= 0.03,
                "{name}, {} at {:.2} s: μ error {mu}",
                z.zone,
                z.start
            );
        }
        if let Some(m) = z.mass_error {
            assert!(
                m.abs() <= 0.03 * mass,
                "{name}, {} at {:.2} s: mass error {m}",
                z.zone,
                z.start
            );
        }
    }
}

#[test]
fn a_longer_session_with_revisits_and_fast_strokes_are_rendered_and_identified() {
    for name in [
        // About 104 s: the cavity first, the table, the cavity again, the
        // table again elsewhere, free strokes between.
        "improved/long-session.ron",
        // Free strokes at 0.25 m/s, a 6 N press and rubs at 0.15 m/s far
        // from the thesis's spot.
        "improved/fast-strokes.ron",
    ] {
        let (records, r) = run(name, 1);
        assert_smooth(name, &records, &r);
        assert_physical(name, &records);
        assert_transparent(name, &r, 0.35);
    }
    for (name, mass) in [
        // The thesis protocol on other materials with a 0.60 kg object.
        ("improved/heavy-lab.ron", 0.60),
        // The same world, the cavity first, each zone revisited, the
        // table at both ends.
        ("improved/heavy-lab-tour.ron", 0.60),
        // A raised slippery bench, a wider pocket pressed to its floor, a
        // 0.8 kg object, faster strokes, the bench revisited.
        ("improved/raised-lab.ron", 0.80),
    ] {
        let (records, r) = run(name, 1);
        assert_smooth(name, &records, &r);
        assert_physical(name, &records);
        assert_transparent(name, &r, mass);
    }
}

#[test]
fn the_thesis_rendering_steps_the_force_where_the_proxy_does_not() {
    let (thesis, _) = run("thesis/proactive.ron", 1);
    let (improved, _) = run("improved/proactive.ron", 1);
    assert!(largest_step(&thesis) > 1.0, "{}", largest_step(&thesis));
    assert!(largest_step(&improved) <= 0.2 + 1e-9);
}

#[test]
fn the_bounds_hold_on_other_worlds_scenarios_and_with_delay() {
    let mut reports = Vec::new();
    for name in [
        // The thesis protocol with 250 ms one-way delay.
        "improved/proactive-250ms.ron",
        // The thesis protocol on a grippy table with a 0.20 kg object.
        "improved/rubber-lab.ron",
        // Starting at rest on the table, the cavity before the table again.
        "improved/start-on-table.ron",
    ] {
        let (records, r) = run(name, 1);
        assert_smooth(name, &records, &r);
        assert_physical(name, &records);
        reports.push(r);
    }
    // The grippy table and light object: identified everywhere, and
    // rendered within the JND in every zone but the first, quiet free one,
    // which scores the 0.19 s of θ0 (0.5 kg) before the 0.20 kg is
    // identified (z 12.7 % against a 1.7 % floor; see docs/guide/transparent-rendering.md).
    let r = &reports[1];
    assert_identified("improved/rubber-lab.ron", r, 0.20, 0);
    let rest = RunReport {
        zones: r.zones[1..].to_vec(),
        ..r.clone()
    };
    crate::common::assert_rendered("improved/rubber-lab.ron", &rest, true);
    // A run that starts resting on the table: the surface carries the
    // weight, so the mass is unobservable there and μ is identified under
    // the assumed 0.5 kg (its product with the load, what is rendered, is
    // right); once lifted, the mass is learned and every later zone, the
    // table's revisit included, is identified.
    let r = &reports[2];
    let first = &r.zones[0];
    assert_eq!(first.zone, "Surface");
    assert!(first.friction_error.unwrap().abs() <= 0.08, "{first:?}");
    assert_identified("improved/start-on-table.ron", r, 0.35, 1);
}

/// No rendered parameter is ever out of its declared range or non-finite
/// (masses and friction coefficients of the built-ins are non-negative, μ at
/// most 2).
fn assert_physical(name: &str, records: &[TickRecord]) {
    for rec in records {
        if let Some(sel) = rec.selection {
            assert!(sel.theta.iter().all(|v| v.is_finite()), "{name}: {sel:?}");
            assert!(sel.theta[0] >= 0.0, "{name}, t = {}: {sel:?}", rec.t);
            if sel.submodel != 0 {
                assert!(
                    (0.0..=2.0).contains(&sel.theta[1]),
                    "{name}, t = {}: {sel:?}",
                    rec.t
                );
            }
        }
    }
}
