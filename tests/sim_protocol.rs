//! The thesis protocol on the simulated rig, open loop (no rendered force):
//! the ground truth passes free → surface → free → cavity → free, and the
//! operator uses the clutch during the 200 mm slide.

use mmt_framework::config;
use mmt_framework::plugin::{HapticDriver, RobotCommand, RobotDriver, ScriptedOperator, TrueZone};
use mmt_framework::registry::{Configure, HapticFamily, RobotFamily};
use mmt_framework::signals::{Vec3, Wrench};
use mmt_framework::teleop::TeleopMap;
use mmt_sim::{SimOmega6, SimOmega6Config};
use std::path::Path;

#[test]
fn the_open_loop_protocol_visits_the_zones_in_order_and_clutches_on_the_slide() {
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("environments/thesis/reactive.ron");
    let env = config::load(&path, &mut registry).unwrap_or_else(|e| panic!("{}", e.render()));
    let rig = env.rig.as_ref().unwrap();
    let mut robot: Box<dyn RobotDriver> = registry
        .build::<RobotFamily>(&rig.robot.kind, &rig.robot.params, &env.robot_args())
        .unwrap()
        .into_inner()
        .unwrap();
    // The concrete operator, to read its plan and clutch use.
    assert!(registry.get::<HapticFamily>(&rig.haptic.kind).is_some());
    let mut master = SimOmega6::configure(SimOmega6Config::default(), &env.haptic_args()).unwrap();
    let duration = master.plan_duration();
    assert!(
        (60.0..=90.0).contains(&duration),
        "the protocol lasts {duration:.1} s"
    );

    let start = Vec3::from(env.scenario.as_ref().unwrap().start.value);
    let mut map = TeleopMap::new(env.run.scaling, Vec3::zeros(), start);
    let mut zones: Vec<(TrueZone, usize)> = Vec::new();
    let mut clutch_in_slide = 0;
    let mut was_clutched = false;
    let mut ticks = 0;
    while !master.finished() {
        ticks += 1;
        assert!(ticks < 200_000, "the protocol must end");
        let m = master.exchange(&Wrench::ZERO).unwrap();
        let target = map.update(&m).unwrap_or(map.target());
        robot
            .exchange(&RobotCommand {
                target,
                hold: false,
            })
            .unwrap();
        let truth = robot.simulated().and_then(|s| s.ground_truth()).unwrap();
        // Step 8 of the scenario is the 200 mm slide.
        if m.clutch && !was_clutched && master.current_step() == Some(8) {
            clutch_in_slide += 1;
            assert_eq!(
                truth.zone,
                TrueZone::Surface,
                "clutching while the object stays on the table"
            );
        }
        if m.clutch != was_clutched && std::env::var("MMT_DEBUG").is_ok() {
            println!(
                "t {:.3} clutch {} step {:?} master {:?} target {:?}",
                m.t,
                m.clutch,
                master.current_step(),
                m.position,
                target
            );
        }
        was_clutched = m.clutch;
        match zones.last_mut() {
            Some((z, n)) if *z == truth.zone => *n += 1,
            _ => zones.push((truth.zone, 1)),
        }
    }
    // Zones held for at least 50 ms, transitions left out.
    let settled: Vec<TrueZone> = zones
        .iter()
        .filter(|(z, n)| *z != TrueZone::Transition && *n >= 50)
        .map(|(z, _)| *z)
        .fold(Vec::new(), |mut acc, z| {
            if acc.last() != Some(&z) {
                acc.push(z);
            }
            acc
        });
    assert_eq!(
        settled,
        [
            TrueZone::Free,
            TrueZone::Surface,
            TrueZone::Free,
            TrueZone::Cavity,
            TrueZone::Free
        ],
        "{zones:?}"
    );
    assert!(clutch_in_slide >= 1, "no clutch during the slide");
    assert!(master.clutch_presses() >= clutch_in_slide);
}

/// Runs the first `ticks` of the protocol and returns every robot state.
fn signals(seed: u64, ticks: usize) -> Vec<mmt_framework::plugin::RobotState> {
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("environments/thesis/reactive.ron");
    let mut env = config::load(&path, &mut registry).unwrap();
    env.run.seed = seed;
    let rig = env.rig.clone().unwrap();
    let mut master = registry
        .build::<HapticFamily>(&rig.haptic.kind, &rig.haptic.params, &env.haptic_args())
        .unwrap()
        .into_inner()
        .unwrap();
    let mut robot = registry
        .build::<RobotFamily>(&rig.robot.kind, &rig.robot.params, &env.robot_args())
        .unwrap()
        .into_inner()
        .unwrap();
    let start = Vec3::from(env.scenario.as_ref().unwrap().start.value);
    let mut map = TeleopMap::new(env.run.scaling, Vec3::zeros(), start);
    (0..ticks)
        .map(|_| {
            let m = master.exchange(&Wrench::ZERO).unwrap();
            let target = map.update(&m).unwrap_or(map.target());
            robot
                .exchange(&RobotCommand {
                    target,
                    hold: false,
                })
                .unwrap()
        })
        .collect()
}

#[test]
fn one_environment_and_seed_give_bit_identical_signals() {
    let (a, b) = (signals(1, 20_000), signals(1, 20_000));
    assert!(a == b, "same seed, different signals");
    let c = signals(2, 20_000);
    assert!(a != c, "another seed must change the sensor noise");
    // Only the noise differs: the motion is the same to within the noise's effect.
    let drift = a
        .iter()
        .zip(&c)
        .map(|(x, y)| (x.position - y.position).norm())
        .fold(0.0, f64::max);
    assert!(drift < 1e-3, "{drift}");
}
