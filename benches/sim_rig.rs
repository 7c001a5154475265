//! The simulated rig on the thesis protocol, open loop (physics, sensor and
//! scripted operator; no estimation): wall time and real-time factor
//! (`cargo bench --bench sim_rig`). Target: at least 100x real time. With
//! the `mujoco` feature the MuJoCo rig too (`cargo bench --features mujoco
//! --bench sim_rig`; target: at least 20x).

use mmt_framework::config;
use mmt_framework::plugin::RobotCommand;
use mmt_framework::registry::{HapticFamily, RobotFamily};
use mmt_framework::signals::{Vec3, Wrench};
use mmt_framework::teleop::TeleopMap;
use std::path::Path;
use std::time::Instant;

fn main() {
    measure("simulated rig", "thesis/reactive.ron");
    #[cfg(feature = "mujoco")]
    measure("MuJoCo rig", "mujoco/thesis-reactive.ron");
}

/// Five open-loop runs of the rig of `file` (under `environments/`).
fn measure(label: &str, file: &str) {
    let mut registry = mmt_all::registry().expect("built-in registry");
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments")
        .join(file);
    let env = config::load(&path, &mut registry).unwrap_or_else(|e| panic!("{}", e.render()));
    let rig = env.rig.as_ref().expect("a rig");
    let start = Vec3::from(env.scenario.as_ref().expect("a scenario").start.value);
    let mut factors = Vec::new();
    let mut sim_seconds = 0.0;
    for run in 0..5 {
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
        let mut map = TeleopMap::new(env.run.scaling, Vec3::zeros(), start);
        let ticks = 75_000; // the protocol's length at 1 kHz, with its clutch pauses
        let begin = Instant::now();
        for _ in 0..ticks {
            let m = master.exchange(&Wrench::ZERO).unwrap();
            let target = map.update(&m).unwrap_or(map.target());
            std::hint::black_box(
                robot
                    .exchange(&RobotCommand {
                        target,
                        hold: false,
                    })
                    .unwrap(),
            );
        }
        let wall = begin.elapsed().as_secs_f64();
        sim_seconds = ticks as f64 / env.run.rate_hz;
        factors.push(sim_seconds / wall);
        println!(
            "run {run}: {sim_seconds:.1} s simulated in {wall:.3} s wall, {:.1} us per tick",
            wall / ticks as f64 * 1e6
        );
    }
    factors.sort_by(f64::total_cmp);
    println!(
        "{label}, thesis protocol ({sim_seconds:.0} s), open loop: real-time factor median {:.0}x (min {:.0}x, max {:.0}x)",
        factors[2], factors[0], factors[4]
    );
}
