//! The inertial submodel (6DOF, §4.4): `F = m (a - g)` (eq. 4.3), one RLS
//! channel per axis with φ = [a - g] (B.1).

use crate::common::*;
use mmt_framework::geometry::Placement;
use mmt_framework::plugin::{ParameterSpec, Regression, Submodel, SubmodelArgs};
use mmt_framework::registry::{Configure, SubmodelFamily};
use mmt_framework::rendering::{ProxyLoad, ProxyStep};
use mmt_framework::signals::{MasterMotion, RemoteSample, Vec3, Wrench, GRAVITY};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`Inertial`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct InertialConfig {
    /// Mass rendered before any estimate, θ0's m.
    #[param(unit = "kg")]
    #[serde(deserialize_with = "check::non_negative")]
    pub initial_mass: f64,
}

impl Default for InertialConfig {
    fn default() -> Self {
        InertialConfig { initial_mass: 0.5 }
    }
}

/// Free-space inertia (§4.4).
#[derive(Clone, Debug)]
pub struct Inertial {
    gripper_mass: f64,
    theta0: [f64; 1],
}

impl Configure<SubmodelFamily> for Inertial {
    type Config = InertialConfig;
    fn configure(c: InertialConfig, args: &SubmodelArgs) -> Result<Self, String> {
        Ok(Inertial {
            gripper_mass: args.gripper_mass,
            theta0: [c.initial_mass],
        })
    }
}

impl Submodel for Inertial {
    fn parameters(&self) -> &[ParameterSpec] {
        &[MASS]
    }
    fn channels(&self) -> &[&'static str] {
        &["x", "y", "z"]
    }
    /// Free space only: no map object is modelled by the free submodel.
    fn fits(&self, geometry: &mmt_framework::geometry::Geometry) -> bool {
        matches!(geometry, mmt_framework::geometry::Geometry::Free)
    }
    fn initial_parameters(&self) -> &[f64] {
        &self.theta0
    }
    fn regress(&mut self, s: &RemoteSample, _: &Placement, rows: &mut [Regression]) {
        for (axis, row) in rows.iter_mut().enumerate().take(3) {
            row.phi[0] = s.acceleration[axis] - GRAVITY[axis];
            row.y = without_gripper_inertia(
                s.wrench.force[axis],
                s.acceleration[axis],
                self.gripper_mass,
            );
        }
    }
    fn render(&mut self, motion: &MasterMotion, _: &Placement, theta: &[f64]) -> Wrench {
        let m = theta[0];
        Wrench {
            force: (motion.acceleration - GRAVITY) * m,
            torque: Vec3::zeros(),
        }
    }
    /// Free space: the object's mass, nothing else acts on it.
    fn environment(&mut self, _: &ProxyStep, _: &Placement, theta: &[f64]) -> Option<ProxyLoad> {
        Some(ProxyLoad::free(theta[0]))
    }
}

mmt_framework::register_plugin!(
    SubmodelFamily,
    "inertial",
    Inertial,
    "free-space inertia F = m (a - g), eq. 4.3, per-axis regression B.1"
);
