//! The Franka driver against franka-sim, an independent implementation of
//! the robot's network protocol (FCI) over MuJoCo, with the control box's
//! checks on (`--enforce`: a torque-rate, motion-limit or communication
//! violation aborts the motion as a real robot does). A fresh simulator per
//! test. `.ci/run` installs franka-sim; see `sim_server`.
#![cfg(feature = "franka")]

mod sim_server;

use mmt_framework::plugin::{RigArgs, RobotArgs, RobotCommand, RobotDriver};
use mmt_framework::registry::Configure;
use mmt_framework::signals::Vec3;
use mmt_franka::{Franka, FrankaConfig, Realtime, ROBOT_TORQUE_RATE_LIMIT};
use sim_server::{Options, SimServer};
use std::time::{Duration, Instant};

/// The worst tracking error allowed on a 0.1 m/s free-space stroke under
/// the default 400 N/m impedance, m. An impedance controller lags: D v / K
/// alone is 10 mm at 0.1 m/s, and the model's joint friction (0.2 N m per
/// joint) and armature add to it; measured 33 mm worst, 16 mm median, all
/// of it along the stroke.
const TRACKING_TOLERANCE: f64 = 0.04;

/// The median tracking error allowed on that stroke, m.
const TRACKING_MEDIAN_TOLERANCE: f64 = 0.02;

fn args(start: Option<Vec3>) -> RobotArgs {
    RobotArgs {
        rate_hz: 1000.0,
        seed: 1,
        start,
        // A real robot: no world to simulate.
        rig: RigArgs::default(),
    }
}

fn config(sim: &SimServer) -> FrankaConfig {
    FrankaConfig {
        address: sim.address.clone(),
        realtime: Realtime::Ignore,
        ..Default::default()
    }
}

fn enforcing() -> SimServer {
    SimServer::start(Options {
        enforce: true,
        ..Default::default()
    })
}

/// The driver configured and activated (connected, at `start`), as the
/// host does before the first tick.
fn activated(config: FrankaConfig, start: Option<Vec3>) -> Franka {
    let mut robot = Franka::configure(config, &args(start)).unwrap();
    robot
        .activate()
        .unwrap_or_else(|f| panic!("{}: {:?}", f.what, f.detail()));
    robot
}

/// Where franka-sim's arm holds the object centre before anything moves it.
fn home(sim: &SimServer) -> Vec3 {
    let mut robot = activated(config(sim), None);
    let approach = robot.approach().unwrap();
    robot.deactivate().unwrap();
    approach.from
}

/// Tracks a 5 cm cosine stroke along x at up to 0.1 m/s from `from`;
/// returns the worst and the median tracking error.
fn stroke(robot: &mut Franka, from: Vec3) -> (f64, f64) {
    let mut errors = Vec::new();
    let mut target = from;
    for k in 0..3000 {
        target.x = from.x + 0.05 * (1.0 - (k as f64 * 0.002).cos());
        let state = robot
            .exchange(&RobotCommand {
                target,
                hold: false,
            })
            .unwrap_or_else(|f| panic!("{}: {:?}", f.what, f.detail()));
        errors.push((state.position - target).norm());
    }
    errors.sort_by(f64::total_cmp);
    (errors[errors.len() - 1], errors[errors.len() / 2])
}

#[test]
fn a_start_away_from_the_arm_is_approached_without_a_reflex_then_tracked() {
    let sim = enforcing();
    let from = home(&sim);
    // 15 cm from where the arm stands: a step there would be a 60 N
    // command and a torque discontinuity (6.6 mm already tripped it).
    let start = from + Vec3::new(0.05, 0.1, -0.1);
    let began = Instant::now();
    let mut robot = activated(config(&sim), Some(start));
    let approach = robot.approach().unwrap();
    eprintln!(
        "approach {:.3} m in {:.2} s (planned {:.2} s, activation {:.2} s), settled {:.1} mm from the start",
        (approach.to - approach.from).norm(),
        approach.took_s,
        approach.planned_s,
        began.elapsed().as_secs_f64(),
        approach.settled_error * 1e3
    );
    assert!((approach.from - from).norm() < 0.005, "{:?}", approach.from);
    assert_eq!(approach.to, start);
    assert!(approach.settled_error <= FrankaConfig::default().approach_tolerance);
    // The planned path keeps the default 0.1 m/s peak speed.
    assert!(approach.planned_s >= 1.875 * 0.15 / 0.1 - 1e-9);
    let first = robot
        .exchange(&RobotCommand {
            target: start,
            hold: false,
        })
        .unwrap();
    assert!(
        (first.position - start).norm() <= 0.01,
        "{:?}",
        first.position
    );
    let (worst, median) = stroke(&mut robot, first.position);
    let peak = robot.peak_torque_rate();
    eprintln!(
        "tracking error median {:.1} mm, worst {:.1} mm; peak torque rate {peak:.0} N m/s",
        median * 1e3,
        worst * 1e3
    );
    assert!(worst < TRACKING_TOLERANCE, "{worst}");
    assert!(median < TRACKING_MEDIAN_TOLERANCE, "{median}");
    assert!(
        peak <= FrankaConfig::default().max_torque_rate + 1e-6,
        "{peak}"
    );
    assert!(peak < ROBOT_TORQUE_RATE_LIMIT);
    // The robot drops a cycle whose answer is not back within its 1 ms,
    // and stops after 20 in a row. Measured 8 us of work per cycle in the
    // test build; unoptimised it was 0.59 ms, and a run on a loaded 2-core
    // machine lost 20 cycles in a row. A quarter of the cycle leaves the
    // network and the scheduler the rest.
    let work = robot.cycle_work();
    eprintln!(
        "control loop work: {:.1} us mean, {:.1} us max over {} cycles",
        work.mean_s * 1e6,
        work.max_s * 1e6,
        work.cycles
    );
    assert!(work.cycles >= 3000, "{work:?}");
    assert!(work.mean_s < 0.25e-3, "{work:?}");
    // The end ramps down and finishes without the robot objecting.
    robot.finish().unwrap();
}

#[test]
fn a_jump_in_the_commanded_target_moves_the_arm_without_a_reflex() {
    let sim = enforcing();
    let mut robot = activated(config(&sim), None);
    let here = robot.approach().unwrap().from;
    // 10 cm at once (a link that delivers late, a first command elsewhere):
    // the target's rate limit and the wrench cap make it a bounded motion.
    let jump = here + Vec3::new(0.0, 0.1, 0.0);
    let mut last = here;
    for _ in 0..1500 {
        last = robot
            .exchange(&RobotCommand {
                target: jump,
                hold: false,
            })
            .unwrap_or_else(|f| panic!("{}: {:?}", f.what, f.detail()))
            .position;
    }
    assert!((last - jump).norm() < 0.01, "{last:?}");
    assert!(robot.peak_torque_rate() <= FrankaConfig::default().max_torque_rate + 1e-6);
    robot.finish().unwrap();
}

#[test]
fn the_robots_own_error_ends_the_run_with_its_text() {
    // A control box made stricter than the driver's rate limit: 200 N m/s
    // against the driver's 500.
    let sim = SimServer::start(Options {
        enforce: true,
        torque_rate_limit: Some(200.0),
    });
    let mut robot = activated(config(&sim), None);
    let here = robot.approach().unwrap().from;
    let jump = here + Vec3::new(0.0, 0.1, 0.0);
    let began = Instant::now();
    let fault = loop {
        match robot.exchange(&RobotCommand {
            target: jump,
            hold: false,
        }) {
            Ok(_) => assert!(began.elapsed() < Duration::from_secs(5), "never rejected"),
            Err(f) => break f,
        }
    };
    let detail = fault.detail().unwrap_or_default().to_string();
    eprintln!("{}: {detail}", fault.what);
    assert_eq!(fault.what, "franka: the robot ended the control loop");
    assert!(
        detail.contains("controller_torque_discontinuity"),
        "{detail}"
    );
    // Asked again, it says the same, not a state timeout.
    let again = robot.exchange(&RobotCommand::default()).unwrap_err();
    assert_eq!(again.what, fault.what);
    assert!(robot
        .finish()
        .unwrap_err()
        .contains("controller_torque_discontinuity"));
}

#[test]
fn a_rejected_approach_fails_the_setup_with_the_robots_text() {
    let sim = SimServer::start(Options {
        enforce: true,
        torque_rate_limit: Some(5.0),
    });
    let start = home(&sim) + Vec3::new(0.0, 0.1, 0.0);
    // The control box answers, so the environment is sound; the arm refuses
    // on the way to the start, which is the activation's fault.
    let mut robot = Franka::configure(config(&sim), &args(Some(start))).unwrap();
    let fault = robot.activate().unwrap_err();
    assert_eq!(fault.what, "franka: the arm could not be set up");
    let e = fault.detail().unwrap_or_default();
    assert!(e.contains("controller_torque_discontinuity"), "{e}");
    // Not connected, it is asked nothing: an exchange says so, and
    // deactivating has nothing to release.
    let never = robot.exchange(&RobotCommand::default()).unwrap_err();
    assert!(never.what.contains("not activated"), "{}", never.what);
    assert!(robot.deactivate().is_ok());
}

#[test]
fn a_control_box_that_dies_mid_run_is_a_fault_in_bounded_time() {
    let mut sim = enforcing();
    let mut robot = activated(config(&sim), None);
    let here = robot.approach().unwrap().from;
    for _ in 0..200 {
        robot
            .exchange(&RobotCommand {
                target: here,
                hold: false,
            })
            .unwrap();
    }
    sim.kill();
    let killed = Instant::now();
    let fault = loop {
        if let Err(f) = robot.exchange(&RobotCommand {
            target: here,
            hold: true,
        }) {
            break f;
        }
        assert!(killed.elapsed() < Duration::from_secs(2));
    };
    eprintln!(
        "{} ({:?}) after {:?}",
        fault.what,
        fault.detail(),
        killed.elapsed()
    );
    assert!(killed.elapsed() < Duration::from_secs(1));
    assert!(fault.what.starts_with("franka: "), "{}", fault.what);
    let finished = Instant::now();
    drop(robot);
    assert!(finished.elapsed() < Duration::from_secs(2));
}

#[test]
fn a_stalled_handshake_names_its_step_within_the_timeout() {
    // Accepts and never answers.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let held = std::thread::spawn(move || {
        let mut kept = Vec::new();
        for _ in 0..3 {
            if let Ok((s, _)) = listener.accept() {
                kept.push(s);
            }
        }
        std::thread::sleep(Duration::from_secs(5));
        drop(kept);
    });
    let config = FrankaConfig {
        address,
        realtime: Realtime::Ignore,
        handshake_timeout_s: 1.0,
        ..Default::default()
    };
    let began = Instant::now();
    let mut robot = Franka::configure(config, &args(None)).unwrap();
    let fault = robot.activate().unwrap_err();
    let took = began.elapsed();
    assert!(took < Duration::from_secs(3), "{took:?}");
    let e = fault.detail().unwrap_or_default();
    assert!(e.contains("connecting (the FCI handshake) stalled"), "{e}");
    assert!(e.contains("handshake_timeout_s = 1.0 s"), "{e}");
    drop(held);
}
