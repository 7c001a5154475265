use super::*;
use crate::geometry::Placement;
use crate::plugin::{GroundTruth, ParameterSpec, ReportMsg, RobotState, Selection, MAX_PARAMETERS};
use crate::record::SubmodelNames;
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
        belief: crate::plugin::Belief::default(),
        command: 0,
        remote: ReportMsg {
            seq: 0,
            sent: t,
            command: 0,
            state: RobotState {
                t,
                position: Vec3::zeros(),
                velocity: Vec3::zeros(),
                wrench: Wrench {
                    force: Vec3::new(t.sin(), t.cos(), 1.0 + t),
                    torque: Vec3::zeros(),
                },
            },
            detection: None,
            estimates: [None; crate::record::MAX_ESTIMATES],
            truth: Some(GroundTruth {
                zone,
                object: (zone != TrueZone::Free).then_some(1),
                mass: 0.35,
                kinetic_friction: 0.28,
                static_friction: 0.35,
            }),
            map: None,
        },
    }
}

/// Free for 1.5 s, then 1.5 s in the cavity (submodel 2), one tick a
/// millisecond made by `at(k, t, zone)`, scored as the report scores a run
/// of free, table and cavity.
fn free_then_cavity(mut at: impl FnMut(usize, f64, TrueZone) -> TickRecord) -> RunReport {
    let records: Vec<TickRecord> = (0..3000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let zone = if t < 1.5 {
                TrueZone::Free
            } else {
                TrueZone::Cavity
            };
            at(k, t, zone)
        })
        .collect();
    let names = names_of(&[
        ("free", &["m"]),
        ("table", &["m", "mu"]),
        ("cavity", &["m", "mu"]),
    ]);
    report("synthetic", &names, cavity_truth, &records)
}

/// [`free_then_cavity`] with the given switches; a selection holds until
/// the next switch, as in a run.
fn run(switches: &[(f64, SubmodelId, SwitchMode)]) -> RunReport {
    let mut current = None;
    free_then_cavity(|_, t, zone| {
        let switch = switches
            .iter()
            .find(|(at, _, _)| (*at - t).abs() < 1e-9)
            .map(|(_, s, m)| (*s, *m));
        if switch.is_some() {
            current = switch;
        }
        tick(t, zone, current, switch.is_some())
    })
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

#[test]
fn parameters_are_scored_by_name_and_their_convergence_timed() {
    // The cavity detected at 1.6 s with μ0, updated at 2.0 s within 0.02 of
    // the truth (0.28), refined out of it at 2.5 s and back at 2.7 s.
    let mut r = run(&[
        (0.2, 0, SwitchMode::Detection),
        (1.6, 2, SwitchMode::Detection),
        (2.0, 2, SwitchMode::Update),
        (2.5, 2, SwitchMode::Update),
        (2.7, 2, SwitchMode::Update),
    ]);
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    assert_eq!(cavity.object.as_deref(), Some("block"));
    assert_eq!(cavity.parameters.len(), 2);
    assert_eq!(cavity.parameters[1].name, "mu");
    assert_eq!(cavity.parameters[1].truth, Some(0.28));
    // θ = [0.35, 0.4] throughout: the mass is right, μ never is.
    assert_eq!(cavity.mass_error, Some(0.0));
    assert!((cavity.friction_error.unwrap() - 0.12).abs() < 1e-12);
    assert_eq!(cavity.parameter_convergence, None);
    // With μ as updated: converged for good at 2.7 s, 1.2 s after entry.
    let records: Vec<TickRecord> = (0..3000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut rec = tick(
                t,
                if t < 1.5 {
                    TrueZone::Free
                } else {
                    TrueZone::Cavity
                },
                Some(if t < 1.6 {
                    (0, SwitchMode::Detection)
                } else {
                    (2, SwitchMode::Update)
                }),
                false,
            );
            let mu = match t {
                t if t < 2.0 => 0.4,
                t if t < 2.5 => 0.29,
                t if t < 2.7 => 0.31,
                _ => 0.285,
            };
            if let Some(sel) = rec.selection.as_mut() {
                sel.theta[1] = mu;
            }
            rec
        })
        .collect();
    let names = names_of(&[
        ("free", &["m"]),
        ("table", &["m", "mu"]),
        ("cavity", &["m", "mu"]),
    ]);
    let report = report("synthetic", &names, cavity_truth, &records);
    let cavity = report.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    let ct = cavity.parameter_convergence.unwrap();
    assert!((ct - 1.2).abs() < 1e-9, "{ct}");
    // A plugin that orders its θ [k, m] is scored on its m, not on θ[0].
    let names = names_of(&[
        ("free", &["m"]),
        ("table", &["m", "mu"]),
        ("cavity", &["k", "m"]),
    ]);
    r = super::report("synthetic", &names, cavity_truth, &records);
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    assert!((cavity.mass_error.unwrap() - (0.285 - 0.35)).abs() < 1e-12);
    assert_eq!(cavity.friction_error, None);
    assert_eq!(cavity.parameters[0].truth, None);
}

fn cavity_truth(z: TrueZone, _: Option<u16>) -> Option<SubmodelId> {
    match z {
        TrueZone::Free => Some(0),
        TrueZone::Cavity => Some(2),
        _ => None,
    }
}

fn names_of(submodels: &[(&str, &[&'static str])]) -> Names {
    Names {
        submodels: submodels
            .iter()
            .map(|(id, params)| SubmodelNames {
                id: (*id).into(),
                parameters: params
                    .iter()
                    .map(|&name| ParameterSpec {
                        name,
                        unit: "-",
                        doc: "",
                        min: f64::NEG_INFINITY,
                        max: f64::INFINITY,
                    })
                    .collect(),
            })
            .collect(),
        objects: vec!["table".into(), "block".into()],
    }
}

/// A free-space estimate of channel `channel` with a-priori error `error`.
fn free_estimate(channel: u8, error: f64) -> Option<crate::plugin::EstimateReport> {
    Some(crate::plugin::EstimateReport {
        submodel: 0,
        channel,
        theta: [0.35, 0.0, 0.0, 0.0][..MAX_PARAMETERS].try_into().unwrap(),
        parameters: 1,
        error,
        variance: [0.0; MAX_PARAMETERS],
        regression: crate::plugin::Regression::UNINFORMATIVE,
    })
}

/// A remote detection of `submodel` at `t`.
fn remote(t: f64, submodel: SubmodelId) -> Option<crate::plugin::Detection> {
    Some(crate::plugin::Detection {
        t,
        site: crate::plugin::Site::Remote,
        submodel,
        object: None,
        position: Vec3::zeros(),
        transition: crate::plugin::Transition::FreeToCavity,
    })
}

/// [`free_then_cavity`] with free space rendered; `fill` adds what tick
/// `k` at `t` carries besides.
fn free_rendered(fill: impl Fn(usize, f64, &mut TickRecord)) -> RunReport {
    free_then_cavity(|k, t, zone| {
        let mut r = tick(t, zone, Some((0, SwitchMode::Update)), false);
        fill(k, t, &mut r);
        r
    })
}

#[test]
fn remote_detection_is_timed_from_the_forces_departure_and_false_ones_are_listed() {
    // Free until 1.5 s, then the cavity. The free model's z residual is
    // noise (0.3 N) until the wall is touched at 1.700 s (-2 N from then);
    // the remote site detects the cavity at 1.730 s; a remote detection of
    // the cavity at 0.8 s, in free space, is false.
    let r = free_rendered(|k, t, r| {
        if t < 1.73 {
            // A 3-tick 0.8 N spike at 1.6 s is a mispredicted
            // acceleration, not a departure.
            let z = match t {
                t if (1.6..1.6025).contains(&t) => 0.8,
                t if t < 1.7 => 0.3 * (t * 37.0).sin(),
                _ => -2.0,
            };
            r.remote.estimates[0] = free_estimate(0, 0.0);
            r.remote.estimates[1] = free_estimate(2, z);
        }
        if k == 800 || k == 1730 {
            r.remote.detection = remote(t, 2);
        }
    });
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    assert_eq!(cavity.force_departure, Some(1.7));
    assert_eq!(cavity.remote_detection, Some(1.73));
    assert!((cavity.detection_latency.unwrap() - 0.03).abs() < 1e-9);
    let free = r.zones.iter().find(|z| z.zone == "Free").unwrap();
    assert_eq!(free.force_departure, None, "free zones are not timed");
    assert_eq!(r.false_detections.len(), 1, "{:?}", r.false_detections);
    assert_eq!(r.false_detections[0].t, 0.8);
    assert_eq!(r.false_detections[0].truth, "Free");
    let md = to_markdown(&r);
    assert!(md.contains("| Cavity | 1.700 | 1.730 | 0.030 |"), "{md}");
    assert!(md.contains("0.800 s: cavity (truth Free)"), "{md}");
}

#[test]
fn a_departure_cut_short_by_the_detection_still_counts_and_a_spike_does_not() {
    // Free until 1.5 s, then the cavity. The free model's residual leaves
    // the bound at 1.700 s and the remote site switches estimators 2 ms
    // later (no free estimates from 1.702 s); a 2-tick spike at 1.6 s
    // while the free model runs on is no departure.
    let r = free_rendered(|k, _, r| {
        if k < 1702 {
            let z = if k == 1600 || k == 1601 || k >= 1700 {
                -1.0
            } else {
                0.1
            };
            r.remote.estimates[0] = free_estimate(2, z);
        }
    });
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    assert_eq!(cavity.force_departure, Some(1.7));
}

#[test]
fn a_run_without_zones_says_so_instead_of_scoring_zero_and_a_stop_comes_first() {
    // A robot driver that reports no ground truth (hardware): no zones.
    let records: Vec<TickRecord> = (0..100)
        .map(|k| {
            let mut r = tick(k as f64 * 1e-3, TrueZone::Free, None, false);
            r.remote.truth = None;
            r
        })
        .collect();
    let mut r = report(
        "rehearsal",
        &names_of(&[("free", &["m"])]),
        |_, _| None,
        &records,
    );
    assert!(r.zones.is_empty());
    let md = to_markdown(&r);
    assert!(md.contains("no ground-truth zones to score"), "{md}");
    assert!(!md.contains("0.0 %"), "{md}");
    assert!(md.contains("s simulated"), "{md}");
    // A real-time run that ended in its safe state says so at the top.
    r.deadlines.push(crate::runtime::Deadlines::default());
    r.stop = Some(StopSummary {
        tick: 42,
        t: 0.041,
        plugin: "robot franka".into(),
        message: "robot franka failed in tick 42: franka: the robot ended the control loop (reflex)\nsafe state: zero force on the master".into(),
        detail: Some("reflex".into()),
    });
    let md = to_markdown(&r);
    let first = md.lines().nth(2).unwrap();
    assert!(
        first.starts_with(
            "**The run ended in its safe state at tick 42 (t = 0.041 s): robot franka failed"
        ),
        "{md}"
    );
    assert!(
        first.contains("; safe state: zero force on the master"),
        "{first}"
    );
    assert!(md.contains("s in real time"), "{md}");
}

#[test]
fn dropped_records_are_itemised_by_gap_and_the_zones_they_touch_are_marked() {
    // Free until 1.5 s, then the cavity; the writer drops 0.2-0.3 s (in
    // free space, a switch among them) and 1.45-1.6 s (across the entry).
    let mut meter = DropMeter::default();
    let mut kept = Vec::new();
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let zone = if t < 1.5 {
            TrueZone::Free
        } else {
            TrueZone::Cavity
        };
        let r = tick(t, zone, Some((0, SwitchMode::Update)), k == 250);
        if (200..300).contains(&k) || (1450..1600).contains(&k) {
            meter.dropped(&r);
        } else {
            meter.kept();
            kept.push(r);
        }
    }
    let names = names_of(&[
        ("free", &["m"]),
        ("table", &["m", "mu"]),
        ("cavity", &["m", "mu"]),
    ]);
    let mut r = report("synthetic", &names, cavity_truth, &kept);
    let dropped = meter.finish().unwrap();
    assert_eq!(dropped.ticks, 250);
    assert_eq!(dropped.gaps.len(), 2);
    let (a, b) = (&dropped.gaps[0], &dropped.gaps[1]);
    assert_eq!((a.from, a.to, a.ticks, a.switches), (0.2, 0.299, 100, 1));
    assert_eq!(a.zones, ["Free"]);
    assert_eq!(
        (b.ticks, b.zones.clone()),
        (150, vec!["Free".to_string(), "Cavity".to_string()])
    );
    r.set_dropped(Some(dropped));
    let free = r.zones.iter().find(|z| z.zone == "Free").unwrap();
    assert_eq!(free.dropped_ticks, 250, "{free:?}");
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    assert_eq!(cavity.dropped_ticks, 150);
    let md = to_markdown(&r);
    assert!(md.contains("**250 tick records were not logged"), "{md}");
    assert!(
        md.contains("| 0.200 | 0.299 | 100 | Free | 1 | 0 |"),
        "{md}"
    );
    assert!(md.contains("(250 records not logged)"), "{md}");
    // Nothing dropped: nothing said.
    assert!(DropMeter::default().finish().is_none());
}

#[test]
fn gaps_past_the_itemised_ones_are_still_counted() {
    let mut meter = DropMeter::default();
    for k in 0..(2 * MAX_GAPS) {
        let r = tick(k as f64 * 1e-3, TrueZone::Free, None, false);
        if k % 2 == 0 {
            meter.dropped(&r);
        } else {
            meter.kept();
        }
    }
    let d = meter.finish().unwrap();
    assert_eq!(d.ticks, MAX_GAPS as u64);
    assert_eq!(d.gaps.len(), MAX_GAPS);
    let mut many = DropMeter::default();
    for k in 0..(4 * MAX_GAPS) {
        let r = tick(k as f64 * 1e-3, TrueZone::Free, None, false);
        if k % 2 == 0 {
            many.dropped(&r);
        } else {
            many.kept();
        }
    }
    let d = many.finish().unwrap();
    assert_eq!(d.ticks, 2 * MAX_GAPS as u64);
    assert_eq!(d.gaps.len(), MAX_GAPS);
}

/// The force the robot measures executing command `k` in the
/// pairing tests: a stroke's force, different every tick.
fn stroke_force(k: usize) -> Vec3 {
    let s = k as f64 * 1e-3;
    Vec3::new((6.0 * s).sin(), 2.0 * (4.0 * s).cos(), -3.0 - s)
}

/// Ticks of [`free_then_cavity`] where tick `k` sends command `k + 1` and
/// renders exactly what the robot will measure executing it, and the robot
/// executes at tick `k` the command `executed(k)` (0: none yet).
fn delayed(executed: impl Fn(usize) -> usize) -> RunReport {
    free_then_cavity(|k, t, zone| {
        let mut r = tick(t, zone, None, false);
        r.command = k as u64 + 1;
        r.rendered.force = stroke_force(k + 1);
        let done = executed(k);
        r.remote.command = done as u64;
        r.remote.state.wrench.force = if done > 0 {
            stroke_force(done)
        } else {
            Vec3::zeros()
        };
        r
    })
}

/// The cavity zone of `r` scores 0 paired by command on every axis, and
/// above `same_instant` at the same instant.
fn assert_paired_only_is_zero(r: &RunReport, same_instant: f64) {
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    for i in 0..3 {
        let paired = cavity.nrmse_paired[i].unwrap();
        assert!(paired < 1e-12, "{:?}", cavity.nrmse_paired);
        assert!(
            cavity.nrmse[i].unwrap() > same_instant,
            "{:?}",
            cavity.nrmse
        );
    }
}

#[test]
fn a_perfect_model_under_delay_scores_zero_paired_not_same_instant() {
    // 250 ms one way: command k is executed 250 ticks after it was sent.
    let r = delayed(|k| (k + 1).saturating_sub(250));
    assert_paired_only_is_zero(&r, 0.05);
    // Without delay the two figures are one.
    let r = delayed(|k| k + 1);
    let cavity = r.zones.iter().find(|z| z.zone == "Cavity").unwrap();
    assert_eq!(cavity.nrmse, cavity.nrmse_paired);
    assert!(cavity.nrmse[0].unwrap() < 1e-12);
    assert!(to_markdown(&r).contains("| zone | x (%) | y (%) | z (%) | mass"));
}

#[test]
fn the_right_submodel_paired_by_command_is_the_selection_that_sent_it() {
    // The local site selects 250 ms ahead of the robot, as a system with
    // the exact map does under 250 ms of delay: at the same instant the
    // free zone's last 250 ms read the cavity selected, a miss; paired by
    // command, every command the robot executed was sent with the
    // submodel of the zone it executed it in.
    let r = free_then_cavity(|k, t, zone| {
        let mut r = tick(t, zone, None, false);
        r.command = k as u64 + 1;
        r.remote.command = (k + 1).saturating_sub(250) as u64;
        // The local site's selection is that of the zone the robot will be
        // in when it executes this tick's command.
        let ahead = if t + 0.25 < 1.5 { 0 } else { 2 };
        r.selection = Some(Selection {
            submodel: ahead,
            theta: [0.35, 0.28, 0.0, 0.0][..MAX_PARAMETERS].try_into().unwrap(),
            placement: Placement::FREE,
            mode: SwitchMode::Detection,
        });
        r
    });
    let free = &r.zones[0];
    assert!(
        (free.correct_fraction - 1.25 / 1.5).abs() < 0.01,
        "{free:?}"
    );
    assert_eq!(free.correct_fraction_paired, Some(1.0));
    assert_eq!(r.correct_fraction_paired, Some(1.0));
    assert!(r.correct_fraction < 0.95, "{}", r.correct_fraction);
}

#[test]
fn jitter_and_loss_pair_each_executed_command_with_its_own_render() {
    // A jittery, lossy link: the delay wanders between 80 and 120 ticks, so
    // the robot sometimes takes a newer command and skips the ones it
    // overtook, and every 7th command is lost (the robot holds the last one).
    let delay = |k: usize| 80 + (k * 37 % 41);
    let executed = move |k: usize| {
        (1..=k + 1)
            .rev()
            .find(|&c| c % 7 != 0 && c + delay(c) <= k + 1)
            .unwrap_or(0)
    };
    let r = delayed(executed);
    assert_paired_only_is_zero(&r, 0.02);
    let md = to_markdown(&r);
    assert!(md.contains("| paired x (%) |"), "{md}");
}

#[test]
fn a_contact_submodel_selected_where_the_object_is_not_is_not_right() {
    // The cavity selected from its entry, placed on a pocket whose column
    // holds the object (at its centre), or on one 20 mm beside it.
    let pocket = |x: f64| crate::geometry::Cavity {
        centre: crate::signals::Vec2::new(x, 0.0),
        clearance: crate::signals::Vec2::new(0.001, 0.001),
        top: 0.05,
        floor: 0.0,
        yaw: 0.0,
    };
    let right_with = |x: f64| {
        let r = free_then_cavity(|_, t, zone| {
            let mut r = tick(t, zone, None, false);
            r.remote.state.position = Vec3::new(0.0, 0.0, 0.02);
            if zone == TrueZone::Cavity {
                r.selection = Some(Selection {
                    submodel: 2,
                    theta: [0.35, 0.28, 0.0, 0.0][..MAX_PARAMETERS].try_into().unwrap(),
                    placement: Placement {
                        geometry: crate::geometry::Geometry::Cavity(pocket(x)),
                        anchor: r.remote.state.position,
                    },
                    mode: SwitchMode::Detection,
                });
            }
            r
        });
        r.zones
            .iter()
            .find(|z| z.zone == "Cavity")
            .unwrap()
            .correct_fraction
    };
    assert_eq!(right_with(0.0), 1.0);
    // Within the slack of the walls it still renders them where they are.
    assert_eq!(right_with(0.001 + RENDERED_SLACK * 0.9), 1.0);
    assert_eq!(right_with(0.02), 0.0);
}
