//! `sim_franka`: the simulated Franka under Cartesian impedance control with
//! the F/T sensor at its flange, over the rapier scene.
//!
//! The impedance law is franka_ros's example Cartesian impedance controller's,
//! translational part: `F = K (x_d − x) − D ẋ`, plus compensation of the
//! gripper's weight (the load the robot is configured with); the object's
//! weight is not compensated, as on the real arm. Orientation is held fixed.

use crate::scene::Scene;
use crate::sensor::{ForceSensor, SensorConfig};
use mmt_framework::plugin::{
    Fault, GroundTruth, RobotArgs, RobotCommand, RobotDriver, RobotState, SimulatedRobot, TrueZone,
};
use mmt_framework::registry::{Configure, RobotFamily};
use mmt_framework::signals::{Vec3, Wrench, GRAVITY};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`SimFranka`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[plugin_config(impedance = robot_impedance)]
#[serde(default, deny_unknown_fields)]
pub struct SimFrankaConfig {
    /// Impedance controller translational stiffness K.
    ///
    /// Translational stiffness K, N/m (franka_ros example: up to 400).
    #[param(unit = "N/m")]
    #[serde(deserialize_with = "check::positive")]
    pub stiffness: f64,
    /// Impedance controller translational damping D.
    ///
    /// Translational damping D, N·s/m (franka_ros example: 2 √K).
    #[param(unit = "N s/m")]
    #[serde(deserialize_with = "check::non_negative")]
    pub damping: f64,
    /// Largest commanded flange force.
    ///
    /// Largest flange force the controller commands, N.
    #[param(unit = "N")]
    #[serde(deserialize_with = "check::positive")]
    pub max_force: f64,
    /// Sliding speed over which friction falls from static to kinetic.
    ///
    /// Stribeck velocity of every contact, m/s (see `friction`).
    #[param(unit = "m/s")]
    #[serde(deserialize_with = "check::positive")]
    pub stribeck_velocity: f64,
    /// Start position without a scenario.
    ///
    /// Object centre at start when the environment has no scenario, m.
    #[param(unit = "m", range = "within reach")]
    pub home: [f64; 3],
    /// F/T model: noise_std (N), resolution (N), bias, drift_rate (rad/s).
    #[param(unit = "-", range = "-")]
    pub sensor: SensorConfig,
}

impl Default for SimFrankaConfig {
    fn default() -> Self {
        SimFrankaConfig {
            stiffness: 400.0,
            damping: 40.0,
            max_force: 60.0,
            stribeck_velocity: 0.002,
            home: [0.35, -0.15, 0.44],
            sensor: SensorConfig::default(),
        }
    }
}

impl SimFrankaConfig {
    /// The impedance law's K and D: the local proxy's coupling.
    fn robot_impedance(&self) -> Option<mmt_framework::rendering::Coupling> {
        Some(mmt_framework::rendering::Coupling {
            stiffness: self.stiffness,
            damping: self.damping,
        })
    }
}

/// The simulated slave with its sensor.
pub struct SimFranka {
    config: SimFrankaConfig,
    scene: Scene,
    sensor: ForceSensor,
    gripper_weight: Vec3,
    hold: Option<Vec3>,
    t: f64,
    truth: GroundTruth,
    mass: f64,
    friction: Vec<(f64, f64)>,
}

impl Configure<RobotFamily> for SimFranka {
    type Config = SimFrankaConfig;
    fn configure(config: SimFrankaConfig, args: &RobotArgs) -> Result<Self, String> {
        let start = args.start.unwrap_or_else(|| Vec3::from(config.home));
        let scene = Scene::new(
            &args.rig.world,
            start,
            args.rate_hz,
            config.stribeck_velocity,
        );
        let gripper_weight = -GRAVITY * args.rig.world.grasped.gripper_mass;
        Ok(SimFranka {
            sensor: ForceSensor::new(config.sensor.clone(), args.seed, gripper_weight),
            config,
            scene,
            gripper_weight,
            hold: None,
            t: 0.0,
            truth: GroundTruth {
                zone: TrueZone::Free,
                object: None,
                mass: args.rig.world.grasped.mass,
                kinetic_friction: 0.0,
                static_friction: 0.0,
            },
            mass: args.rig.world.grasped.mass,
            friction: args
                .rig
                .world
                .objects
                .iter()
                .map(|o| (o.friction.mu_k, o.friction.mu_s))
                .collect(),
        })
    }
}

impl SimFranka {
    /// The scene, for tests and ground-truth queries.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The sensor model.
    pub fn sensor(&self) -> &ForceSensor {
        &self.sensor
    }

    /// The flange force the controller applies for `target`, N.
    fn control(&self, target: &Vec3) -> Vec3 {
        let x = self.scene.position();
        let v = self.scene.velocity();
        let f =
            (target - x) * self.config.stiffness - v * self.config.damping + self.gripper_weight;
        let n = f.norm();
        if n > self.config.max_force {
            f * (self.config.max_force / n)
        } else {
            f
        }
    }

    fn update_truth(&mut self) {
        self.truth = crate::truth::ground_truth(self.scene.zone(), self.mass, &self.friction);
    }
}

impl RobotDriver for SimFranka {
    fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        let target = if command.hold {
            *self.hold.get_or_insert_with(|| self.scene.position())
        } else {
            self.hold = None;
            command.target
        };
        if !target.iter().all(|c| c.is_finite()) {
            return Err(Fault::device("non-finite target position"));
        }
        let flange = self.control(&target);
        let measured = self.sensor.measure(&flange, self.t);
        self.scene.step(&flange);
        self.t += self.scene.dt();
        self.update_truth();
        Ok(RobotState {
            t: self.t,
            position: self.scene.position(),
            velocity: self.scene.velocity(),
            wrench: Wrench {
                force: measured,
                torque: Vec3::zeros(),
            },
        })
    }

    fn simulated(&self) -> Option<&dyn SimulatedRobot> {
        Some(self)
    }
}

/// The simulator knows the regime and parameters it is simulating.
impl SimulatedRobot for SimFranka {
    fn ground_truth(&self) -> Option<GroundTruth> {
        Some(self.truth)
    }
}

mmt_framework::register_plugin!(
    RobotFamily,
    "sim_franka",
    SimFranka,
    "simulated Franka: rapier3d-f64 world, Cartesian impedance control, F/T sensor model (docs/design.md §6)"
);
