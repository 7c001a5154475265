//! What the rig's physics tests share: a robot in a world, driven along
//! straight target moves.
#![allow(dead_code)]

use mmt_framework::plugin::{RobotArgs, RobotCommand, RobotDriver, RobotState};
use mmt_framework::registry::Configure;
use mmt_framework::signals::Vec3;
use mmt_framework::world::World;
use mmt_sim::sensor::SensorConfig;
use mmt_sim::{SimFranka, SimFrankaConfig};

/// The simulated robot in `world` with the object at `start`.
pub fn robot(world: World, start: Vec3, sensor: SensorConfig) -> SimFranka {
    let config = SimFrankaConfig {
        sensor,
        ..SimFrankaConfig::default()
    };
    SimFranka::configure(
        config,
        &RobotArgs {
            rate_hz: 1000.0,
            seed: 7,
            start: Some(start),
            rig: mmt_framework::plugin::RigArgs {
                world,
                scenario: None,
            },
        },
    )
    .unwrap()
}

/// A robot driven along straight target moves, its states logged.
pub struct Run {
    pub robot: SimFranka,
    pub target: Vec3,
    pub log: Vec<RobotState>,
}

impl Run {
    /// A run in `world` from `start`.
    pub fn new(world: World, start: Vec3, sensor: SensorConfig) -> Self {
        Run {
            robot: robot(world, start, sensor),
            target: start,
            log: Vec::new(),
        }
    }

    /// Moves the target towards `to` at `speed` (m/s), then holds for `settle` s.
    pub fn go(&mut self, to: Vec3, speed: f64, settle: f64) -> std::ops::Range<usize> {
        let start = self.log.len();
        let step = speed / 1000.0;
        loop {
            let d = to - self.target;
            if d.norm() <= step {
                self.target = to;
                break;
            }
            self.target += d.normalize() * step;
            self.tick();
        }
        for _ in 0..(settle * 1000.0) as usize {
            self.tick();
        }
        start..self.log.len()
    }

    pub fn tick(&mut self) {
        let s = self
            .robot
            .exchange(&RobotCommand {
                target: self.target,
                hold: false,
            })
            .unwrap();
        self.log.push(s);
    }

    /// Mean measured force over `range` of the log, N.
    pub fn mean_force(&self, range: std::ops::Range<usize>) -> Vec3 {
        let n = range.len() as f64;
        self.log[range].iter().map(|s| s.wrench.force).sum::<Vec3>() / n
    }
}

/// A sensor without noise or quantisation.
pub fn quiet() -> SensorConfig {
    SensorConfig {
        noise_std: [0.0; 3],
        resolution: [0.0; 3],
        ..SensorConfig::default()
    }
}
