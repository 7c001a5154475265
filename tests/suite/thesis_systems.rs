//! Both thesis systems on the simulated rig and the protocol.

use mmt_framework::config;
use mmt_framework::record::TickRecord;
use mmt_framework::runtime::build;
use std::path::Path;

fn run(name: &str) -> Vec<TickRecord> {
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments/thesis")
        .join(name);
    let env = config::load(&path, &mut registry).unwrap_or_else(|e| panic!("{}", e.render()));
    let mut run = build(&env, &registry).unwrap();
    let mut records = Vec::with_capacity(120_000);
    while !run.finished() && records.len() < 120_000 {
        records.push(run.step().unwrap());
    }
    records
}

use mmt_framework::plugin::{SwitchMode, TrueZone};

fn switches(records: &[TickRecord]) -> Vec<(SwitchMode, u16, f64)> {
    records
        .iter()
        .filter(|r| r.switched)
        .map(|r| {
            let s = r.selection.unwrap();
            (s.mode, s.submodel, r.t)
        })
        .collect()
}

#[test]
fn proactive_identifies_every_zone_with_detection_update_and_recall() {
    let records = run("proactive.ron");
    let modes: Vec<(SwitchMode, u16)> = switches(&records)
        .iter()
        .map(|(m, s, _)| (*m, *s))
        .collect();
    use SwitchMode::*;
    // free (first time): detection, update; table: detection, update; free
    // again: one recall; cavity: detection, update; free again: one recall.
    assert_eq!(
        modes,
        [
            (Detection, 0),
            (Update, 0),
            (Detection, 1),
            (Update, 1),
            (Recall, 0),
            (Detection, 2),
            (Update, 2),
            (Recall, 0)
        ]
    );
    // Every ground-truth zone is met by its submodel while the object is in
    // it, two seconds after entering and a second before leaving it (the
    // detectors need to agree; the virtual position leads the object).
    let mut segments: Vec<(TrueZone, f64, f64)> = Vec::new();
    for r in &records {
        let z = r.remote.truth.unwrap().zone;
        match segments.last_mut() {
            Some((zone, _, end)) if *zone == z => *end = r.t,
            _ => segments.push((z, r.t, r.t)),
        }
    }
    let identified = |zone: TrueZone, start: f64, end: f64| {
        let expected = match zone {
            TrueZone::Free => 0,
            TrueZone::Surface => 1,
            TrueZone::Cavity => 2,
            TrueZone::Transition => return true,
        };
        records
            .iter()
            .filter(|r| r.t > start + 2.0 && r.t < end - 1.0)
            .all(|r| r.selection.map(|s| s.submodel) == Some(expected))
    };
    let long: Vec<_> = segments
        .iter()
        .filter(|(z, s, e)| *z != TrueZone::Transition && e - s > 4.0)
        .collect();
    assert_eq!(long.len(), 5, "{segments:?}");
    for (zone, start, end) in long {
        assert!(
            identified(*zone, *start, *end),
            "{zone:?} from {start:.3} to {end:.3} s"
        );
    }
}

#[test]
fn reactive_runs_the_protocol_to_the_end() {
    let records = run("reactive.ron");
    assert!(records.len() > 60_000);
    assert!(switches(&records)
        .iter()
        .all(|(m, _, _)| *m == SwitchMode::Estimation));
    // Forces on the master never exceed the omega.6's limit and are finite.
    assert!(records
        .iter()
        .all(|r| r.device.is_finite() && r.device.force.norm() <= 12.0 + 1e-9));
}

fn run_delayed(name: &str, one_way_s: f64) -> Vec<TickRecord> {
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments/thesis")
        .join(name);
    let mut env = config::load(&path, &mut registry).unwrap();
    let link = env.link.as_mut().unwrap();
    link.params = format!("(one_way_s: {one_way_s}, jitter_s: 0.0, loss: 0.0)");
    let mut run = build(&env, &registry).unwrap();
    let mut records = Vec::with_capacity(150_000);
    while !run.finished() && records.len() < 150_000 {
        records.push(run.step().unwrap());
    }
    assert!(
        run.finished(),
        "{name} at {one_way_s} s delay did not finish"
    );
    records
}

#[test]
fn at_250_ms_delay_both_systems_finish_and_recall_stays_immediate() {
    let reactive = run_delayed("reactive.ron", 0.25);
    assert!(reactive.len() > 60_000);
    let proactive = run_delayed("proactive.ron", 0.25);
    let recalls: Vec<&TickRecord> = proactive
        .iter()
        .filter(|r| r.switched && r.selection.unwrap().mode == SwitchMode::Recall)
        .collect();
    assert!(!recalls.is_empty(), "no recall at 250 ms");
    // A recall happens on the tick of the local detection that triggers it:
    // no remote round trip.
    for r in recalls {
        assert!(
            r.local_detection.is_some(),
            "recall at {:.3} s without a local detection that tick",
            r.t
        );
    }
    // Remote information does arrive late: detections lag by the delay.
    let first_remote_switch = proactive
        .iter()
        .find(|r| {
            r.switched
                && r.selection.unwrap().mode == SwitchMode::Detection
                && r.selection.unwrap().submodel == 1
        })
        .unwrap();
    let remote = proactive
        .iter()
        .find(|r| r.remote.detection.is_some_and(|d| d.submodel == 1))
        .unwrap();
    assert!(
        first_remote_switch.t - remote.t >= 0.25 - 1e-9,
        "{} vs {}",
        first_remote_switch.t,
        remote.t
    );
}

#[test]
fn with_jitter_and_loss_stale_messages_are_dropped_and_counted() {
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/environments/short_proactive.ron");
    let mut env = config::load(&path, &mut registry).unwrap();
    env.link.as_mut().unwrap().params = "(one_way_s: 0.05, jitter_s: 0.02, loss: 0.05)".into();
    let mut run = build(&env, &registry).unwrap();
    let mut ticks = 0;
    while !run.finished() && ticks < 20_000 {
        let r = run.step().unwrap();
        assert!(r.device.is_finite() && r.device.force.norm() <= 12.0 + 1e-9);
        ticks += 1;
    }
    assert!(run.finished());
    let (commands, reports) = run.link_stats();
    assert!(
        commands.lost > 0 && reports.lost > 0,
        "{commands:?} {reports:?}"
    );
    // Jitter reorders messages; the older ones that arrive late are dropped.
    assert!(run.stale() > 0);
    // Nothing overflowed, and what is still in flight at the end is at most
    // one delay-plus-jitter's worth of ticks (70 at 1 kHz).
    assert_eq!(reports.overflowed, 0);
    let in_flight = reports.sent - reports.delivered - reports.lost;
    assert!(in_flight <= 71, "{in_flight} reports in flight");
}
