//! The simulated rig's physics against the laws it is built from: sliding
//! friction at μk·N with a static peak near μs·N, wall friction in the
//! cavity, and the sensor's weight reading and drift offset (A.2).

use common::{quiet, Run};
use mmt_framework::plugin::{RobotState, SimulatedRobot, TrueZone};
use mmt_framework::signals::{Vec3, G};
use mmt_framework::world::{Friction, Grasped, Shape, World, WorldObject, FRANKA_REACH};
use mmt_sim::sensor::SensorConfig;

mod common;

const TABLE: Friction = Friction {
    mu_s: 0.30,
    mu_k: 0.23,
};
const WALL: Friction = Friction {
    mu_s: 0.35,
    mu_k: 0.28,
};
const M: f64 = 0.35;

fn world() -> World {
    World {
        objects: vec![
            WorldObject {
                id: "table".into(),
                submodel: "table".into(),
                shape: Shape::Surface {
                    top_centre: [0.5, 0.0, 0.0],
                    size: [0.8, 0.6],
                    thickness: 0.04,
                    normal: [0.0, 0.0, 1.0],
                    yaw: 0.0,
                },
                friction: TABLE,
            },
            WorldObject {
                id: "block".into(),
                submodel: "cavity".into(),
                shape: Shape::CavityBlock {
                    base_centre: [0.55, 0.2, 0.0],
                    size: [0.1, 0.1, 0.1],
                    pocket: [0.082, 0.082, 0.03],
                    yaw: 0.0,
                },
                friction: WALL,
            },
        ],
        grasped: Grasped::default(),
        robot_reach: FRANKA_REACH,
    }
}

/// A run in the thesis lab.
fn lab_run(start: Vec3, sensor: SensorConfig) -> Run {
    Run::new(world(), start, sensor)
}

#[test]
fn held_still_in_free_space_the_biased_sensor_reads_the_object_weight() {
    let start = Vec3::new(0.35, -0.15, 0.4);
    let mut run = lab_run(start, SensorConfig::default());
    let r = run.go(start, 0.05, 3.0);
    let f = run.mean_force(r.start + 2000..r.end);
    // Noise 0.02/0.04 N averaged over 1000 samples, quantisation 0.04/0.08 N.
    assert!((f.z - M * G).abs() < 0.01, "{f:?}");
    assert!(f.x.abs() < 0.005 && f.y.abs() < 0.005, "{f:?}");
    assert_eq!(run.robot.ground_truth().unwrap().zone, TrueZone::Free);
}

#[test]
fn with_drift_the_gripper_weight_reappears_as_the_offset_a2_predicts() {
    let start = Vec3::new(0.35, -0.15, 0.4);
    let sensor = SensorConfig {
        noise_std: [0.0; 3],
        resolution: [0.0; 3],
        bias: true,
        drift_rate: 0.01,
    };
    let mut run = lab_run(start, sensor);
    let r = run.go(start, 0.05, 10.0);
    let last = &run.log[r.end - 1];
    // A.2: F*(t) = R(t) R(0)^-1 F(0), applied to the whole pre-bias flange
    // force (object and gripper weight); the offset is F* - F(0).
    let flange = Vec3::new(0.0, 0.0, (M + 0.7) * G);
    let predicted = run
        .robot
        .sensor()
        .predicted_drift_offset(&flange, last.t - 1e-3);
    let offset = last.wrench.force - Vec3::new(0.0, 0.0, M * G);
    assert!(
        predicted.norm() > 0.5,
        "a 0.1 rad drift must show: {predicted:?}"
    );
    assert!(
        (offset - predicted).norm() < 0.01,
        "offset {offset:?}, predicted {predicted:?}"
    );
}

#[test]
fn sliding_on_the_table_the_sensor_measures_kinetic_friction() {
    let rest = 0.04; // object centre when resting on the table top at z = 0
    let press = 5.0 / 400.0; // 5 N through the impedance spring
    let mut run = lab_run(Vec3::new(0.3, -0.1, 0.08), SensorConfig::default());
    run.go(Vec3::new(0.3, -0.1, rest - press), 0.05, 1.0);
    assert_eq!(run.robot.ground_truth().unwrap().zone, TrueZone::Surface);
    let slide = run.go(Vec3::new(0.5, -0.1, rest - press), 0.04, 0.0);
    // Steady sliding: the middle of the stroke.
    let window = slide.start + 2000..slide.end - 500;
    let f = run.mean_force(window.clone());
    let normal = M * G - f.z; // the table carries the object's weight and the press
    let expected = TABLE.mu_k * normal;
    assert!(
        (f.x - expected).abs() < 0.03 * expected,
        "F_x {} vs mu_k N {expected} (N = {normal})",
        f.x
    );
    let v = run.log[window.clone()]
        .iter()
        .map(|s| s.velocity.x)
        .sum::<f64>()
        / window.len() as f64;
    assert!((v - 0.04).abs() < 0.004, "{v}");
}

#[test]
fn starting_to_slide_shows_a_static_peak_near_mu_s() {
    let rest = 0.04;
    let press = 5.0 / 400.0;
    let mut run = lab_run(Vec3::new(0.3, 0.1, 0.08), quiet());
    run.go(Vec3::new(0.3, 0.1, rest - press), 0.05, 1.0);
    let normal = M * G + 5.0;
    let slide = run.go(Vec3::new(0.36, 0.1, rest - press), 0.005, 0.0);
    let peak = run.log[slide.clone()]
        .iter()
        .map(|s| s.wrench.force.x)
        .fold(0.0, f64::max);
    let kinetic = TABLE.mu_k * normal;
    let stat = TABLE.mu_s * normal;
    assert!(
        peak > kinetic * 1.15,
        "peak {peak} must stand above mu_k N = {kinetic}"
    );
    assert!(
        (peak - stat).abs() < 0.1 * stat,
        "peak {peak} vs mu_s N = {stat}"
    );
}

#[test]
fn a_vertical_stroke_against_a_cavity_wall_meets_wall_friction() {
    // Above the pocket, then in, then pressed against the +x wall with ~3 N.
    // The object's weight is not compensated: it hangs m g / K = 8.6 mm below
    // the target, so the targets stay high enough to keep off the floor.
    let (cx, cy) = (0.55, 0.2);
    let mut run = lab_run(Vec3::new(cx, cy, 0.19), SensorConfig::default());
    run.go(Vec3::new(cx, cy, 0.145), 0.02, 0.5);
    assert_eq!(run.robot.ground_truth().unwrap().zone, TrueZone::Cavity);
    let push = 3.0 / 400.0;
    let wall = cx + 0.001;
    run.go(Vec3::new(wall + push, cy, 0.145), 0.01, 0.5);
    for (to, sign) in [(0.125, -1.0), (0.145, 1.0)] {
        let stroke = run.go(Vec3::new(wall + push, cy, to), 0.005, 0.0);
        // Steady sliding only: the stick phase at the stroke's start is the static peak.
        let sliding: Vec<&RobotState> = run.log[stroke]
            .iter()
            .filter(|s| (s.velocity.z - sign * 0.005).abs() < 0.001)
            .collect();
        assert!(sliding.len() > 1000, "{} steady samples", sliding.len());
        let n = sliding.len() as f64;
        let f = sliding.iter().map(|s| s.wrench.force).sum::<Vec3>() / n;
        assert!(f.x > 2.5 && f.x < 3.5, "wall force {}", f.x);
        // Moving down the wall's friction pushes up: the robot holds less than the weight.
        let expected = M * G + sign * WALL.mu_k * f.x.abs();
        assert!(
            (f.z - expected).abs() < 0.05,
            "F_z {} vs m g {sign:+} mu_k N = {expected}",
            f.z
        );
        assert_eq!(run.robot.ground_truth().unwrap().zone, TrueZone::Cavity);
    }
}

#[test]
fn the_same_seed_gives_bit_identical_signals() {
    let go = || {
        let mut run = lab_run(Vec3::new(0.3, -0.1, 0.08), SensorConfig::default());
        run.go(Vec3::new(0.3, -0.1, 0.03), 0.05, 0.2);
        run.go(Vec3::new(0.35, -0.1, 0.03), 0.04, 0.0);
        run.log
    };
    let (a, b) = (go(), go());
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).all(|(x, y)| x == y));
}

#[test]
fn the_truth_touches_the_table_when_it_carries_force_and_leaves_it_2_mm_above() {
    let rest = 0.04; // object centre when resting on the table top at z = 0
    let sag = M * G / 400.0; // the object hangs below the target in free space
    let mut run = lab_run(Vec3::new(0.3, -0.1, 0.08), quiet());
    // Hover 1 cm above the table, inside rapier's 2 cm prediction distance.
    let hover = run.go(Vec3::new(0.3, -0.1, rest + 0.01 + sag), 0.05, 1.0);
    let zone = |run: &mut Run| run.robot.ground_truth().unwrap().zone;
    assert_eq!(zone(&mut run), TrueZone::Free);
    assert!(run.log[hover.end - 1].position.z > rest + 0.009);
    // Down onto it: Surface only once the object is on the table.
    let mut labels = Vec::new();
    for _ in 0..600 {
        run.target.z -= 0.05 / 1000.0;
        run.tick();
        labels.push((run.log.last().unwrap().position.z, zone(&mut run)));
    }
    let touched = labels
        .iter()
        .find(|(_, z)| *z == TrueZone::Surface)
        .expect("the object reached the table");
    assert!(touched.0 - rest < 5e-4, "Surface from {:.4} m", touched.0);
    // Slowly up: still on it within 2 mm, off it beyond.
    let mut rising = Vec::new();
    for _ in 0..8000 {
        run.target.z += 0.005 / 1000.0;
        run.tick();
        rising.push((run.log.last().unwrap().position.z - rest, zone(&mut run)));
    }
    for (gap, z) in &rising {
        if (1e-4..1.5e-3).contains(gap) {
            assert_eq!(*z, TrueZone::Surface, "{gap:.4} m above");
        }
        if *gap > 2.5e-3 {
            assert_eq!(*z, TrueZone::Free, "{gap:.4} m above");
        }
    }
    assert!(rising.last().unwrap().0 > 3e-3, "{:?}", rising.last());
}
