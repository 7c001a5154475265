//! An example out-of-tree plugin: a viscous-friction submodel, built as a
//! shared object and loaded from an environment file's `plugins` list.
//!
//! Per axis, `F = m a + b v` (linear viscous damping instead of the thesis's
//! Coulomb friction, §4.3), θ = [m, b]. It depends only on `mmt-framework`:
//! it registers its kind with [`mmt_framework::register_plugin!`] and exports
//! itself with [`mmt_framework::declare_plugin!`].

use mmt_framework::geometry::Placement;
use mmt_framework::plugin::{ParameterSpec, Regression, Submodel, SubmodelArgs};
use mmt_framework::registry::{Configure, SubmodelFamily};
use mmt_framework::rendering::contact::{self, Friction};
use mmt_framework::rendering::{ProxyLoad, ProxyStep};
use mmt_framework::sensor::without_gripper_inertia;
use mmt_framework::signals::{MasterMotion, RemoteSample, Vec3, Wrench};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`ViscousFriction`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct ViscousFrictionConfig {
    /// Mass rendered before any estimate.
    #[param(unit = "kg")]
    #[serde(deserialize_with = "check::non_negative")]
    pub initial_mass: f64,
    /// Damping rendered before any estimate.
    ///
    /// Damping rendered before any estimate, N·s/m.
    #[param(unit = "N s/m")]
    #[serde(deserialize_with = "check::non_negative")]
    pub initial_damping: f64,
}

impl Default for ViscousFrictionConfig {
    fn default() -> Self {
        ViscousFrictionConfig {
            initial_mass: 0.5,
            initial_damping: 1.0,
        }
    }
}

/// Viscous friction in the horizontal plane: `F = m a + b v` along x and y.
#[derive(Clone, Debug)]
pub struct ViscousFriction {
    gripper_mass: f64,
    theta0: [f64; 2],
    /// Regressions so far (the `panic-on-tick` build panics on the 100th).
    ticks: u64,
}

impl Configure<SubmodelFamily> for ViscousFriction {
    type Config = ViscousFrictionConfig;
    fn configure(c: ViscousFrictionConfig, args: &SubmodelArgs) -> Result<Self, String> {
        Ok(ViscousFriction {
            gripper_mass: args.gripper_mass,
            theta0: [c.initial_mass, c.initial_damping],
            ticks: 0,
        })
    }
}

const PARAMETERS: [ParameterSpec; 2] = [
    ParameterSpec {
        name: "m",
        unit: "kg",
        doc: "object mass",
        min: 0.0,
        max: f64::INFINITY,
    },
    ParameterSpec {
        name: "b",
        unit: "N s/m",
        doc: "viscous damping",
        min: 0.0,
        max: f64::INFINITY,
    },
];

impl Submodel for ViscousFriction {
    fn parameters(&self) -> &[ParameterSpec] {
        &PARAMETERS
    }
    fn channels(&self) -> &[&'static str] {
        &["x", "y"]
    }
    fn initial_parameters(&self) -> &[f64] {
        &self.theta0
    }
    fn regress(&mut self, s: &RemoteSample, _: &Placement, rows: &mut [Regression]) {
        self.ticks += 1;
        if cfg!(fault = "panic_on_tick") && self.ticks == 100 {
            panic!("the example plugin was built to panic on its 100th tick");
        }
        for (axis, row) in rows.iter_mut().enumerate().take(2) {
            row.phi[0] = s.acceleration[axis];
            row.phi[1] = s.velocity[axis];
            // The F/T reading less the gripper's inertia (B.1).
            row.y = without_gripper_inertia(
                s.wrench.force[axis],
                s.acceleration[axis],
                self.gripper_mass,
            );
        }
    }
    fn render(&mut self, motion: &MasterMotion, _: &Placement, theta: &[f64]) -> Wrench {
        let (m, b) = (theta[0], theta[1]);
        let f = motion.acceleration * m + motion.velocity * b;
        Wrench {
            force: Vec3::new(f.x, f.y, 0.0),
            torque: Vec3::zeros(),
        }
    }
    /// For the runtime's proxy: the plane carries the object without Coulomb
    /// friction, and the drag `−b v` opposes the in-plane velocity. `b` is
    /// floored at zero: negative drag would push energy into the hand.
    /// The drag uses the proxy's free next-tick velocity, so a large `b`
    /// stays stable.
    fn environment(
        &mut self,
        step: &ProxyStep,
        placement: &Placement,
        theta: &[f64],
    ) -> Option<ProxyLoad> {
        let (m, b) = (theta[0], theta[1].max(0.0));
        let plane = placement.plane();
        let v = step.free_velocity(m);
        let tangential = v - plane.normal * v.dot(&plane.normal);
        // Implicit drag: the force that leaves v/(1 + b dt / M_eff).
        let k = b * step.dt / step.effective_mass(m);
        let drag = step.force_for(m, -tangential * (k / (1.0 + k)));
        Some(ProxyLoad {
            mass: m,
            force: contact::plane(step, m, &plane, Friction::coulomb(0.0)) + drag,
        })
    }
}

mmt_framework::register_plugin!(
    SubmodelFamily,
    "viscous_friction",
    ViscousFriction,
    "example shared-object plugin: viscous friction F = m a + b v in x and y"
);

// One declaration per build; `MMT_EXAMPLE_FAULT` (build.rs) picks a broken
// one for the host's tests.
#[cfg(not(any(fault = "abi_mismatch", fault = "panic_on_load")))]
mmt_framework::declare_plugin!();

// An init that panics, for the host's containment test.
#[cfg(fault = "panic_on_load")]
fn panicking_init() -> Result<(), String> {
    panic!("the example plugin was built to panic while loading")
}

#[cfg(fault = "panic_on_load")]
mmt_framework::declare_plugin!(init = panicking_init);

// A deliberately wrong declaration, for the host's refusal test.
#[cfg(fault = "abi_mismatch")]
mmt_framework::declare_plugin!(@versions
    mmt_framework::registry::PLUGIN_ABI_VERSION + 100,
    mmt_framework::RUSTC_VERSION,
    "0.0.0-mismatch");
