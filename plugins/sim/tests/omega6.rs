//! The simulated omega.6: forces are limited and non-finite forces never
//! reach the handle; the handle stays inside the workspace.

use mmt_framework::plugin::{HapticArgs, HapticDriver, RigArgs, ScriptedOperator};
use mmt_framework::registry::Configure;
use mmt_framework::signals::{Vec3, Wrench};
use mmt_framework::world::{Grasped, World, FRANKA_REACH};
use mmt_sim::{SimOmega6, SimOmega6Config};

fn device() -> SimOmega6 {
    let args = HapticArgs {
        rate_hz: 1000.0,
        seed: 1,
        scaling: 1.0,
        rig: RigArgs::default(),
    };
    SimOmega6::configure(SimOmega6Config::default(), &args).unwrap()
}

fn push(force: Vec3) -> Wrench {
    Wrench {
        force,
        torque: Vec3::new(1.0, 0.0, 0.0),
    }
}

#[test]
fn a_force_above_the_limit_moves_the_handle_as_twelve_newtons_do() {
    let (mut a, mut b) = (device(), device());
    let sa = a.exchange(&push(Vec3::new(100.0, 0.0, 0.0))).unwrap();
    let sb = b.exchange(&push(Vec3::new(12.0, 0.0, 0.0))).unwrap();
    assert!(sa.velocity.x > 0.0);
    assert_eq!(sa, sb);
}

#[test]
fn a_non_finite_force_never_reaches_the_handle() {
    let mut d = device();
    let s = d.exchange(&push(Vec3::new(f64::NAN, 0.0, 0.0))).unwrap();
    assert_eq!(s.position, Vec3::zeros());
    assert_eq!(s.velocity, Vec3::zeros());
    let s = d
        .exchange(&push(Vec3::new(0.0, f64::INFINITY, 0.0)))
        .unwrap();
    assert_eq!(s.position, Vec3::zeros());
}

#[test]
fn the_handle_stops_at_the_workspace_limit() {
    let mut d = device();
    let mut last = Vec3::zeros();
    for _ in 0..3000 {
        last = d
            .exchange(&push(Vec3::new(12.0, 0.0, 0.0)))
            .unwrap()
            .position;
    }
    assert!((last.norm() - 0.075).abs() < 1e-9, "{last:?}");
}

/// The scripted session's planned length (the run's progress bar): none
/// without a scenario, the sum of its steps with one; the operator is not
/// done before it, and is soon after (a re-centring may add to it).
#[test]
fn a_scripted_session_knows_its_length_and_a_bare_device_does_not() {
    assert_eq!(device().session_length(), None);
    let world = World {
        objects: vec![],
        grasped: Grasped::default(),
        robot_reach: FRANKA_REACH,
    };
    let scenario: mmt_framework::world::Scenario = ron::from_str(
        "(start: (0.4, 0.0, 0.3), steps: [Hold(duration: 1.5), MoveTo(target: (0.4, 0.0, 0.2), speed: 0.05)])",
    )
    .unwrap();
    let args = HapticArgs {
        rate_hz: 1000.0,
        seed: 1,
        scaling: 1.0,
        rig: RigArgs {
            world,
            scenario: Some(scenario),
        },
    };
    let mut d = SimOmega6::configure(SimOmega6Config::default(), &args).unwrap();
    let length = d.session_length().unwrap();
    // 1.5 s of hold and 0.1 m at 0.05 m/s.
    assert!((length - 3.5).abs() < 0.2, "{length}");
    let ticks = (length * 1000.0) as usize;
    for _ in 0..ticks - 10 {
        d.exchange(&Wrench::ZERO).unwrap();
    }
    assert!(!d.finished());
    for _ in 0..ticks {
        d.exchange(&Wrench::ZERO).unwrap();
    }
    assert!(d.finished());
}
