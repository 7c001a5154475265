use super::*;
use crate::geometry::Placement;
use crate::plugin::{GroundTruth, Selection, MAX_PARAMETERS};
use crate::signals::{Vec3, Wrench};

/// A tick at `t` in `zone` with the selection `selected`, `switched` if it
/// was made this tick.
fn tick(
    t: f64,
    zone: TrueZone,
    selected: Option<(SubmodelId, SwitchMode)>,
    switched: bool,
) -> TickRecord {
    TickRecord {
        t,
        master: Vec3::zeros(),
        master_velocity: Vec3::zeros(),
        clutch: false,
        virtual_position: Vec3::zeros(),
        slave_t: t,
        slave_position: Vec3::zeros(),
        slave_velocity: Vec3::zeros(),
        measured: Wrench {
            force: Vec3::new(t.sin(), t.cos(), 1.0 + t),
            torque: Vec3::zeros(),
        },
        rendered: Wrench::ZERO,
        device: Wrench::ZERO,
        selection: selected.map(|(submodel, mode)| Selection {
            submodel,
            theta: [0.35, 0.4, 0.0, 0.0][..MAX_PARAMETERS].try_into().unwrap(),
            placement: Placement::FREE,
            mode,
        }),
        switched,
        local_detection: None,
        remote_detection: None,
        estimates: [None; crate::runtime::MAX_ESTIMATES],
        truth: Some(GroundTruth {
            zone,
            object: (zone != TrueZone::Free).then_some(1),
            mass: 0.35,
            kinetic_friction: 0.28,
            static_friction: 0.35,
        }),
    }
}

/// Free for 1.5 s, then 1.5 s in the cavity (submodel 2), with the given
/// switches; a selection holds until the next switch, as in a run.
fn run(switches: &[(f64, SubmodelId, SwitchMode)]) -> RunReport {
    let mut current = None;
    let records: Vec<TickRecord> = (0..3000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let zone = if t < 1.5 {
                TrueZone::Free
            } else {
                TrueZone::Cavity
            };
            let switch = switches
                .iter()
                .find(|(at, _, _)| (*at - t).abs() < 1e-9)
                .map(|(_, s, m)| (*s, *m));
            if switch.is_some() {
                current = switch;
            }
            tick(t, zone, current, switch.is_some())
        })
        .collect();
    let ids = ["free".to_string(), "table".into(), "cavity".into()];
    report(
        "synthetic",
        &ids,
        |z, _| match z {
            TrueZone::Free => Some(0),
            TrueZone::Cavity => Some(2),
            _ => None,
        },
        &records,
    )
}

#[test]
fn a_recall_of_the_right_submodel_converges_on_entry() {
    // The free model was selected long before (outside the zone's 1 s lead).
    let r = run(&[
        (0.2, 0, SwitchMode::Detection),
        (1.501, 2, SwitchMode::Recall),
    ]);
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    assert_eq!(cavity.convergence_from_entry, Some(0.0));
}

#[test]
fn a_recall_of_another_submodel_is_not_convergence() {
    // The sweep's 50 ms case: entering the cavity with a wrong recall, the
    // cavity detected 0.5 s after entry and updated 0.25 s after that.
    let r = run(&[
        (1.6, 0, SwitchMode::Recall),
        (2.0, 2, SwitchMode::Detection),
        (2.25, 2, SwitchMode::Update),
    ]);
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    let entry = cavity.convergence_from_entry.unwrap();
    assert!((entry - 0.75).abs() < 1e-9, "{entry}");
    let from_detection = cavity.convergence_from_detection.unwrap();
    assert!((from_detection - 0.25).abs() < 1e-9, "{from_detection}");
    // Selected right only from 2.0 s of the 1.5 s zone starting at 1.5 s.
    assert!(
        (cavity.correct_fraction - 2.0 / 3.0).abs() < 0.01,
        "{}",
        cavity.correct_fraction
    );
}
