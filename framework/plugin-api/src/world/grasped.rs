//! The grasped object: the cube the robot holds and moves through the world
//! (design §6; thesis §6.1).

use crate::check;
use serde::{Deserialize, Serialize};

/// The grasped object and the gripper below the F/T sensor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Grasped {
    /// Edge of the cube, m.
    #[serde(deserialize_with = "check::positive")]
    pub size: f64,
    /// Object mass, kg.
    #[serde(deserialize_with = "check::positive")]
    pub mass: f64,
    /// Gripper mass below the sensor, kg (B.1).
    #[serde(deserialize_with = "check::non_negative")]
    pub gripper_mass: f64,
}

impl Default for Grasped {
    fn default() -> Self {
        Grasped {
            size: 0.08,
            mass: 0.35,
            gripper_mass: 0.7,
        }
    }
}
