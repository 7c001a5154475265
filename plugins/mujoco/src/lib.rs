//! `mujoco_franka`: the MuJoCo rig, a second and independent physics
//! engine beside the rapier rig of `mmt-sim` (design §11, "two engines").
//!
//! - The whole FR3 arm (MuJoCo Menagerie's fr3v2 parameters, mesh-free:
//!   joint damping, armature and friction included), gravity-compensated as
//!   the real arm is: its links and the configured load (the gripper), not
//!   the grasped object, whose weight the sensor and the table feel.
//! - Driven by the real Franka driver's Cartesian impedance law
//!   (`mmt_franka::law`: `τ = Jᵀ(−K e − D J q̇) + c`), from MuJoCo's
//!   Jacobian at the flange, with the grasp offset, the wrench cap and the
//!   torque-rate limit of that driver.
//! - The grasped object welded below the flange, an F/T sensor site between
//!   flange and gripper read through MuJoCo's force sensor and passed
//!   through the rapier rig's sensor model (bias at start, noise,
//!   quantisation), so both engines' readings are made alike.
//! - The world from the same `world` section ([`mjcf`]): every object's
//!   boxes as geoms with its kinetic μ as MuJoCo's sliding friction. MuJoCo
//!   has one friction coefficient per contact: the world's static μ does
//!   not act here, and the truth reports μk for both.
//! - Ground truth from MuJoCo's contact list (which world geom the object
//!   touches with force), judged by the same rule as on the rapier rig
//!   ([`mmt_sim::truth`]).
//!
//! The engine is linked with the `mujoco` cargo feature. Without it the kind
//! exists, its scene is built and checked by `mmt check`, and configuring it
//! says how to get the engine.

#![warn(missing_docs)]

#[cfg(feature = "mujoco")]
pub mod engine;
pub mod mjcf;

#[cfg(not(feature = "mujoco"))]
use mmt_framework::plugin::{Fault, RobotArgs, RobotCommand, RobotDriver, RobotState};
#[cfg(not(feature = "mujoco"))]
use mmt_framework::registry::{Configure, RobotFamily};
use mmt_framework::{check, params::PluginConfig};
use mmt_sim::sensor::SensorConfig;
use serde::{Deserialize, Serialize};

pub use mjcf::Cone;

/// Config of [`MujocoFranka`]: the real Franka driver's impedance settings
/// (same names, same defaults), the sensor model of the rapier rig, and
/// the one contact setting of the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[plugin_config(impedance = robot_impedance, preflight = check_preflight)]
#[serde(default, deny_unknown_fields)]
pub struct MujocoFrankaConfig {
    /// Impedance controller translational stiffness K.
    ///
    /// Translational stiffness K, N/m (the Franka driver's default).
    #[param(unit = "N/m")]
    #[serde(deserialize_with = "check::positive")]
    pub stiffness: f64,
    /// Impedance controller rotational stiffness.
    ///
    /// Rotational stiffness, N·m/rad.
    #[param(unit = "N m/rad")]
    #[serde(deserialize_with = "check::positive")]
    pub rotational_stiffness: f64,
    /// Damping ratio ζ of the impedance law (D = 2 ζ √K per axis).
    ///
    /// Damping ratio ζ, D = 2 ζ √K.
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::positive")]
    pub damping_ratio: f64,
    /// Object centre in the flange frame.
    ///
    /// Object centre in the flange frame, m.
    #[param(unit = "m", range = "-")]
    #[serde(deserialize_with = "check::finite_vec3")]
    pub grasp_offset: [f64; 3],
    /// Largest force the impedance law asks for.
    ///
    /// Largest Cartesian force the law commands, N.
    #[param(unit = "N")]
    #[serde(deserialize_with = "check::positive")]
    pub max_force: f64,
    /// Largest moment the impedance law asks for.
    ///
    /// Largest Cartesian moment the law commands, N·m.
    #[param(unit = "N m")]
    #[serde(deserialize_with = "check::positive")]
    pub max_moment: f64,
    /// Fastest change of a commanded joint torque.
    ///
    /// Fastest change of a joint torque, N·m/s (the Franka driver's).
    #[param(unit = "N m/s")]
    #[serde(deserialize_with = "check::positive")]
    pub max_torque_rate: f64,
    /// Start position without a scenario.
    ///
    /// Object centre at start when the environment has no scenario, m.
    #[param(unit = "m", range = "within reach")]
    #[serde(deserialize_with = "check::finite_vec3")]
    pub home: [f64; 3],
    /// Friction cone of every contact.
    ///
    /// MuJoCo friction cone: Elliptic (Coulomb in every direction) or
    /// Pyramidal (MuJoCo's default, direction-dependent).
    #[param(unit = "-", range = "Elliptic | Pyramidal")]
    pub cone: Cone,
    /// Time constant of the contacts' friction rows (solreffriction).
    ///
    /// Friction rows' time constant (MuJoCo's `solreffriction`), s: long
    /// enough that a sliding object does not hop (see `mjcf::pairs`).
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::positive")]
    pub friction_timeconst: f64,
    /// Friction-to-normal impedance ratio of the contacts (impratio).
    ///
    /// MuJoCo's `impratio`: high, so that a held object does not creep.
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::positive")]
    pub impratio: f64,
    /// Dry friction of each arm joint that the law's torques meet.
    ///
    /// Joint dry friction, N·m. Under FCI torque control the robot
    /// compensates its joints' friction itself (libfranka's torque command
    /// is "without gravity and friction"), so the default is 0; the arm
    /// model's mechanical 0.2 N·m (Menagerie) shows what an uncompensated
    /// arm would do: a dead band of several millimetres under 400 N/m.
    #[param(unit = "N m")]
    #[serde(deserialize_with = "check::non_negative")]
    pub joint_friction: f64,
    /// F/T model: noise_std (N), resolution (N), bias, drift_rate (rad/s).
    #[param(unit = "-", range = "-")]
    pub sensor: SensorConfig,
}

impl Default for MujocoFrankaConfig {
    fn default() -> Self {
        MujocoFrankaConfig {
            stiffness: 400.0,
            rotational_stiffness: 20.0,
            damping_ratio: 1.0,
            grasp_offset: [0.0, 0.0, 0.1034],
            max_force: 30.0,
            max_moment: 5.0,
            max_torque_rate: 500.0,
            home: [0.35, -0.15, 0.44],
            cone: Cone::Elliptic,
            friction_timeconst: 1.0,
            impratio: 100.0,
            joint_friction: 0.0,
            sensor: SensorConfig::default(),
        }
    }
}

/// Why a build without the `mujoco` feature cannot run this rig.
#[cfg(not(feature = "mujoco"))]
const NOT_BUILT: &str = "this mmt was built without the `mujoco` feature, so it has no MuJoCo engine: run `bash .ci/mujoco` once, then build with `--features mujoco`";

impl MujocoFrankaConfig {
    /// `mmt check` says what `mmt run` would: a build without the engine
    /// cannot run the rig, however well its scene is written.
    fn check_preflight(&self) -> Result<(), String> {
        #[cfg(not(feature = "mujoco"))]
        return Err(NOT_BUILT.into());
        #[cfg(feature = "mujoco")]
        Ok(())
    }

    /// The translational impedance of the law, D = 2 ζ √K: the local
    /// proxy's coupling.
    fn robot_impedance(&self) -> Option<mmt_framework::rendering::Coupling> {
        Some(mmt_framework::rendering::Coupling {
            stiffness: self.stiffness,
            damping: mmt_franka::law::damping(self.stiffness, self.damping_ratio),
        })
    }

    /// The scene settings at tick rate `rate_hz`.
    pub fn scene_settings(&self, rate_hz: f64) -> mjcf::SceneSettings {
        mjcf::SceneSettings {
            timestep: 1.0 / rate_hz,
            cone: self.cone,
            friction_timeconst: self.friction_timeconst,
            impratio: self.impratio,
            joint_friction: self.joint_friction,
            grasp_offset: self.grasp_offset,
        }
    }
}

#[cfg(feature = "mujoco")]
mod rig;
#[cfg(feature = "mujoco")]
pub use rig::MujocoFranka;

/// The MuJoCo rig, in a build without the engine: it refuses to configure.
#[cfg(not(feature = "mujoco"))]
pub struct MujocoFranka;

#[cfg(not(feature = "mujoco"))]
impl Configure<RobotFamily> for MujocoFranka {
    type Config = MujocoFrankaConfig;
    fn configure(config: MujocoFrankaConfig, args: &RobotArgs) -> Result<Self, String> {
        mjcf::scene(&args.rig.world, &config.scene_settings(args.rate_hz))?;
        Err(NOT_BUILT.into())
    }
}

#[cfg(not(feature = "mujoco"))]
impl RobotDriver for MujocoFranka {
    fn exchange(&mut self, _: &RobotCommand) -> Result<RobotState, Fault> {
        Err(Fault::device("built without the mujoco feature"))
    }
}

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}

mmt_framework::register_plugin!(
    RobotFamily,
    "mujoco_franka",
    MujocoFranka,
    "MuJoCo rig: the whole FR3 arm under the Franka driver's Cartesian impedance law, the object welded at the flange, an F/T sensor site (feature `mujoco`)"
);
