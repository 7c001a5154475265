//! The MuJoCo rig's physics against what the mechanics say: the arm holds
//! the object where it is told with the impedance law's sag, the sensor
//! reads the object's weight, a press on the table reads the press and a
//! slide reads Coulomb friction at the geom's μ.
#![cfg(feature = "mujoco")]

mod common;

use common::table;
use mmt_framework::plugin::{RobotCommand, RobotDriver, RobotState, SimulatedRobot, TrueZone};
use mmt_framework::signals::{Vec3, G};
use mmt_mujoco::{MujocoFranka, MujocoFrankaConfig};

/// The rig with the default config, and the sensor's noise and
/// quantisation off when `quiet`.
fn rig(objects: Vec<mmt_framework::world::WorldObject>, start: Vec3, quiet: bool) -> MujocoFranka {
    rig_with(objects, start, quiet, MujocoFrankaConfig::default())
}

fn rig_with(
    objects: Vec<mmt_framework::world::WorldObject>,
    start: Vec3,
    quiet: bool,
    mut config: MujocoFrankaConfig,
) -> MujocoFranka {
    if quiet {
        config.sensor.noise_std = [0.0; 3];
        config.sensor.resolution = [0.0; 3];
    }
    common::rig(objects, start, config)
}

fn run(r: &mut MujocoFranka, target: Vec3, ticks: usize) -> RobotState {
    let mut s = RobotState::default();
    for _ in 0..ticks {
        s = r
            .exchange(&RobotCommand {
                target,
                hold: false,
            })
            .unwrap();
    }
    s
}

#[test]
fn the_arm_holds_the_object_with_its_weight_on_the_sensor() {
    let start = Vec3::new(0.45, 0.0, 0.3);
    let mut r = rig(vec![], start, true);
    let s = run(&mut r, start, 2000);
    let weight = 0.35 * G;
    assert!(
        (s.wrench.force.z - weight).abs() < 0.02,
        "{}",
        s.wrench.force
    );
    assert!(s.wrench.force.xy().norm() < 0.02, "{}", s.wrench.force);
    // The law's spring carries the weight, K Δz = m g.
    let sag = weight / 400.0;
    assert!(
        (start.z - s.position.z - sag).abs() < 2e-4,
        "{}",
        s.position
    );
    // The flange yields 2 mrad to the rotational stiffness: 0.2 mm at the object.
    assert!(
        (s.position.xy() - start.xy()).norm() < 5e-4,
        "{}",
        s.position
    );
    assert!(s.velocity.norm() < 1e-3, "{}", s.velocity);
    assert_eq!(r.ground_truth().unwrap().zone, TrueZone::Free);
}

#[test]
fn the_joints_friction_uncompensated_leaves_a_dead_band() {
    let start = Vec3::new(0.45, 0.0, 0.3);
    let config = MujocoFrankaConfig {
        joint_friction: mmt_mujoco::mjcf::MODEL_JOINT_FRICTION,
        ..MujocoFrankaConfig::default()
    };
    let mut r = rig_with(vec![], start, true, config);
    // Move 10 cm along y and stop: the arm stops short of the target by
    // what 0.2 N·m a joint holds against a 400 N/m spring.
    let goal = start + Vec3::new(0.0, 0.1, 0.0);
    let s = run(&mut r, goal, 3000);
    let short = (s.position.xy() - goal.xy()).norm();
    assert!(short > 5e-4, "{:.2} mm from the goal", short * 1e3);
    let mut free = rig(vec![], start, true);
    let s = run(&mut free, goal, 3000);
    assert!(
        (s.position.xy() - goal.xy()).norm() < 2e-4,
        "{}",
        s.position
    );
}

#[test]
fn a_press_on_the_table_reads_the_press_and_a_slide_reads_coulomb_friction() {
    let mu = 0.25;
    let start = Vec3::new(0.45, 0.0, 0.045);
    let mut r = rig(vec![table(mu)], start, true);
    // Target 20 mm below the resting centre: the law presses with about
    // K 0.02 = 8 N, the object's weight on top.
    let pressed = Vec3::new(0.45, 0.0, 0.02);
    let s = run(&mut r, pressed, 2000);
    let truth = r.ground_truth().unwrap();
    assert_eq!(truth.zone, TrueZone::Surface);
    assert!((truth.kinetic_friction - mu).abs() < 1e-12);
    let normal = -s.wrench.force.z;
    assert!(normal > 4.0 && normal < 10.0, "{}", s.wrench.force);
    // Slide along x at 5 cm/s: the target runs ahead of the object.
    let (mean, normal) = slide(&mut r, pressed, 0.05);
    assert!(
        (mean - mu).abs() < 0.01,
        "μ measured {mean:.3}, geom μ {mu}"
    );
    // MuJoCo's default friction reference made the object hop at 100 Hz
    // here, its normal force swinging by ±3 N (see mjcf::pairs).
    assert!(
        normal < 0.3,
        "the normal force swings by {normal:.2} N (std)"
    );
}

#[test]
fn a_fast_stroke_slides_without_hopping() {
    let mu = 0.25;
    let start = Vec3::new(0.3, 0.0, 0.045);
    let mut r = rig(vec![table(mu)], start, true);
    let pressed = Vec3::new(0.3, 0.0, 0.02);
    run(&mut r, pressed, 2000);
    let (mean, normal) = slide(&mut r, pressed, 0.15);
    assert!(
        (mean - mu).abs() < 0.01,
        "μ measured {mean:.3}, geom μ {mu}"
    );
    assert!(
        normal < 1.0,
        "the normal force swings by {normal:.2} N (std)"
    );
}

/// Slides the pressed object along +x at `speed` for 2 s; returns the
/// friction ratio and the normal force's standard deviation over the last
/// second, when the stroke is steady.
fn slide(r: &mut MujocoFranka, from: Vec3, speed: f64) -> (f64, f64) {
    let mut ratios = Vec::new();
    let mut normals = Vec::new();
    let mut target = from;
    for k in 0..2000 {
        target.x += speed * 1e-3;
        let s = r
            .exchange(&RobotCommand {
                target,
                hold: false,
            })
            .unwrap();
        if k >= 1000 {
            assert!(s.velocity.x > 0.5 * speed, "stuck at {}", s.velocity);
            // The force the robot exerts on the object along the slide is
            // friction (plus m a, small at steady speed); the table carries
            // the object's weight and the robot's press.
            let normal = 0.35 * G - s.wrench.force.z;
            ratios.push(s.wrench.force.x / normal);
            normals.push(normal);
        }
    }
    let n = ratios.len() as f64;
    let mean = ratios.iter().sum::<f64>() / n;
    let m = normals.iter().sum::<f64>() / n;
    let std = (normals.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt();
    (mean, std)
}

#[test]
fn a_warning_from_mujoco_ends_the_run_with_its_text_and_no_sample() {
    let mut r = rig(vec![table(0.23)], Vec3::new(0.45, 0.0, 0.1), true);
    let hold = RobotCommand {
        target: Vec3::new(0.45, 0.0, 0.1),
        hold: false,
    };
    r.exchange(&hold).unwrap();
    // What MuJoCo does when the solver diverges: count a bad acceleration
    // (and reset its state, which the rig must not report as physics).
    r.engine_mut().warn_as_mujoco_does_for_a_bad_acceleration();
    let fault = r.exchange(&hold).unwrap_err();
    assert_eq!(fault.what, "MuJoCo stopped the simulation");
    assert!(
        fault.detail().unwrap().contains("solver instability"),
        "{:?}",
        fault.detail()
    );
}
