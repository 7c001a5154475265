//! An example out-of-tree plugin: planar friction **with stiction**, built as
//! a shared object and loaded from an environment file's `plugins` list
//! (`environments/thesis/proactive-stiction.ron`). It depends only on
//! `mmt-framework`.
//!
//! The thesis names the missing static friction as the main cause of its
//! planar and cavity NRMSE above 10 % (§7.4.2, §8.2). This submodel adds it
//! in the two places it matters:
//!
//! * **Identification, sliding.** Along each in-plane axis t of the surface
//!   frame the friction coefficient follows the Stribeck curve
//!   (Armstrong-Hélouvry, Dupont and Canudas de Wit 1994; Olsson et al. 1998,
//!   eq. 6 with δ = 2):
//!
//!   `μ(v) = μk + (μs − μk) e(v)`, `e(v) = exp(−(v / v_s)²)`,
//!
//!   so eq. 4.1 / B.2 become `F_t − m_g a_t = m a_t + μk s F_n (1 − e) + μs s F_n e`
//!   with `s = sign(v_t)` (dead band as in the built-in planar submodel) and
//!   the measured normal load `F_n`. With the Stribeck velocity `v_s` fixed
//!   this is linear in θ = [m, μk, μs]: regressor
//!   `φ = [a_t, s F_n (1 − e), s F_n e]`, which any RLS-family estimator takes.
//!   The kinetic coefficient keeps the name `mu`, so hand-over between
//!   submodels (§5.3.6) and the report's friction error treat it as the
//!   built-in planar submodel's μ.
//!
//! * **Rendering, stick phase.** Below the dead band the object sticks
//!   (Karnopp 1985): the force the operator needs is whatever holds it, up to
//!   the breakaway level `μs m g`. A haptic device can only render that as an
//!   elastic anchor (Hayward and Armstrong 2000): `F_t = k_stick (x_t − x_anchor)`,
//!   and when `|F_t|` would exceed `μs m g` the anchor is dragged so that it
//!   does not. While sliding the anchor follows the object and the force is
//!   `m a_t + μ(v) m g sign(v)` as eq. 5.2-5.3 with the Stribeck μ. The
//!   default `k_stick` is the remote impedance controller's stiffness: while
//!   the remote object sticks, what its F/T sensor reads is that spring
//!   stretched between the commanded and the held position.
//!
//! Normal direction: the constraint spring-damper of eq. 5.5 below the
//! plane, the object's weight above it. No rotational terms (eq. 5.4, 5.6-5.7
//! are left at zero, as the thesis's own configuration does).

#![warn(missing_docs)]

use mmt_framework::geometry::Placement;
use mmt_framework::plugin::{ParameterSpec, Regression, Submodel, SubmodelArgs};
use mmt_framework::registry::{Configure, SubmodelFamily};
use mmt_framework::rendering::contact::{self, Friction};
use mmt_framework::rendering::{ProxyLoad, ProxyStep};
use mmt_framework::sensor::object_force;
use mmt_framework::signals::{
    sign_with_deadband, MasterMotion, RemoteSample, Vec2, Vec3, Wrench, G,
};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`StribeckFriction`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct StribeckFrictionConfig {
    /// Kinetic friction coefficient rendered before any estimate (0.4 in the
    /// thesis).
    ///
    /// Kinetic μ rendered before any estimate (the thesis's μ0, §5.3.5).
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::non_negative")]
    pub mu0: f64,
    /// Static friction coefficient rendered before any estimate.
    ///
    /// Static μ rendered before any estimate; at least `mu0`.
    #[param(unit = "-", range = "[mu0, inf)")]
    #[serde(deserialize_with = "check::non_negative")]
    pub mu_s0: f64,
    /// Mass rendered before any estimate.
    #[param(unit = "kg")]
    #[serde(deserialize_with = "check::non_negative")]
    pub initial_mass: f64,
    /// v_s of the Stribeck curve mu(v) = mu_k + (mu_s - mu_k) exp(-(v/v_s)^2).
    ///
    /// Stribeck velocity v_s, m/s.
    #[param(unit = "m/s")]
    #[serde(deserialize_with = "check::positive")]
    pub stribeck_velocity: f64,
    /// |v| below which the object sticks.
    ///
    /// |v| below which the object sticks (sign(v) = 0 in the regression), m/s.
    #[param(unit = "m/s")]
    #[serde(deserialize_with = "check::non_negative")]
    pub velocity_deadband: f64,
    /// Elastic anchor rendered in the stick phase (the remote impedance
    /// stiffness).
    ///
    /// Elastic anchor of the stick phase, N/m.
    #[param(unit = "N/m")]
    #[serde(deserialize_with = "check::positive")]
    pub stick_stiffness: f64,
    /// Constraint spring against the plane (eq. 5.5).
    ///
    /// Constraint stiffness K, N/m (eq. 5.5).
    #[param(unit = "N/m")]
    #[serde(deserialize_with = "check::positive")]
    pub stiffness: f64,
    /// Constraint damper against the plane (eq. 5.5).
    ///
    /// Constraint damping B, N·s/m (eq. 5.5).
    #[param(unit = "N s/m")]
    #[serde(deserialize_with = "check::non_negative")]
    pub damping: f64,
}

impl Default for StribeckFrictionConfig {
    fn default() -> Self {
        StribeckFrictionConfig {
            mu0: 0.4,
            mu_s0: 0.5,
            initial_mass: 0.5,
            stribeck_velocity: 0.002,
            velocity_deadband: 0.002,
            stick_stiffness: 400.0,
            stiffness: 1000.0,
            damping: 63.2,
        }
    }
}

/// θ = [m, μk, μs].
pub const PARAMETERS: [ParameterSpec; 3] = [
    ParameterSpec {
        name: "m",
        unit: "kg",
        doc: "mass of the grasped object (gripper excluded, B.1)",
        min: 0.0,
        max: f64::INFINITY,
    },
    ParameterSpec {
        name: "mu",
        unit: "-",
        doc: "kinetic friction coefficient",
        min: 0.0,
        max: 2.0,
    },
    ParameterSpec {
        name: "mu_s",
        unit: "-",
        doc: "static friction coefficient (breakaway level)",
        min: 0.0,
        max: 2.0,
    },
];

/// A jump of the rendered position larger than this between two renderings
/// means the submodel was not selected in between: the anchor starts afresh.
const ANCHOR_RESET_JUMP: f64 = 0.005;

/// Planar friction with a Stribeck curve and a stick phase.
#[derive(Clone, Debug)]
pub struct StribeckFriction {
    c: StribeckFrictionConfig,
    theta0: [f64; 3],
    /// Gripper below the F/T sensor, kg (the world's, B.1).
    pub(crate) gripper_mass: f64,
    /// Stick anchor in the surface frame (x, y), m.
    anchor: Option<Vec2>,
    /// Surface-frame position of the last rendering, m.
    last: Vec2,
}

impl Configure<SubmodelFamily> for StribeckFriction {
    type Config = StribeckFrictionConfig;
    fn configure(c: StribeckFrictionConfig, args: &SubmodelArgs) -> Result<Self, String> {
        if c.mu_s0 < c.mu0 {
            return Err(format!(
                "mu_s0 = {} is below mu0 = {}: static friction is at least the kinetic one",
                c.mu_s0, c.mu0
            ));
        }
        Ok(StribeckFriction {
            theta0: [c.initial_mass, c.mu0, c.mu_s0],
            gripper_mass: args.gripper_mass,
            c,
            anchor: None,
            last: Vec2::zeros(),
        })
    }
}

impl StribeckFriction {
    /// `e(v)` with this submodel's Stribeck velocity.
    pub fn stribeck_weight(&self, v: f64) -> f64 {
        stribeck_weight(v, self.c.stribeck_velocity)
    }
}

/// `e(v) = exp(−(v / v_s)²)`, the Stribeck weight of the static level.
pub fn stribeck_weight(v: f64, stribeck_velocity: f64) -> f64 {
    let r = v / stribeck_velocity;
    (-r * r).exp()
}

impl Submodel for StribeckFriction {
    fn parameters(&self) -> &[ParameterSpec] {
        &PARAMETERS
    }
    fn channels(&self) -> &[&'static str] {
        &["x", "y"]
    }
    fn initial_parameters(&self) -> &[f64] {
        &self.theta0
    }

    /// φ = [a_t, s F_n (1 − e), s F_n e], y = F_t in the surface frame,
    /// F_n = max(0, −F·n) (B.2), with F the reading less the gripper's
    /// inertia (`mmt_framework::sensor::object_force`, B.1).
    fn regress(&mut self, s: &RemoteSample, placement: &Placement, rows: &mut [Regression]) {
        let plane = placement.plane();
        let a = plane.to_surface(&s.acceleration);
        let v = plane.to_surface(&s.velocity);
        let f = plane.to_surface(&object_force(s, self.gripper_mass));
        let normal_load = (-f.z).max(0.0);
        for (axis, row) in rows.iter_mut().enumerate().take(2) {
            let sign = sign_with_deadband(v[axis], self.c.velocity_deadband);
            let e = self.stribeck_weight(v[axis]);
            row.phi[0] = a[axis];
            row.phi[1] = sign * normal_load * (1.0 - e);
            row.phi[2] = sign * normal_load * e;
            row.y = f[axis];
        }
    }

    /// Eq. 5.2-5.3 with the Stribeck μ while sliding, the elastic anchor
    /// while sticking, eq. 5.5 against the plane.
    fn render(&mut self, motion: &MasterMotion, placement: &Placement, theta: &[f64]) -> Wrench {
        let (m, mu_k, mu_s) = (theta[0], theta[1], theta[2]);
        let plane = placement.plane();
        let p = plane.local_position(&motion.position);
        let v = plane.to_surface(&motion.velocity);
        let a = plane.to_surface(&motion.acceleration);
        let here = Vec2::new(p.x, p.y);
        if (here - self.last).norm() > ANCHOR_RESET_JUMP {
            self.anchor = None;
        }
        self.last = here;
        let v_s = self.c.stribeck_velocity;
        let anchor = self.anchor.get_or_insert(here);
        let weight = m * G;
        let breakaway = mu_s.max(0.0) * weight;
        let k = self.c.stick_stiffness;
        let mut tangential = [0.0; 2];
        for (axis, force) in tangential.iter_mut().enumerate() {
            let friction = if p[axis].abs() >= plane.half_extents[axis] {
                // Off the plane: nothing to stick to.
                anchor[axis] = p[axis];
                0.0
            } else if v[axis].abs() > self.c.velocity_deadband {
                anchor[axis] = p[axis];
                let mu = mu_k + (mu_s - mu_k) * stribeck_weight(v[axis], v_s);
                mu * weight * v[axis].signum()
            } else {
                let stretch = p[axis] - anchor[axis];
                if (k * stretch).abs() > breakaway {
                    // Breakaway: the anchor is dragged along at the limit.
                    anchor[axis] = p[axis] - stretch.signum() * breakaway / k;
                }
                k * (p[axis] - anchor[axis])
            };
            *force = m * a[axis] + friction;
        }
        let fz = if p.z <= 0.0 {
            -(self.c.stiffness * (-p.z) - self.c.damping * v.z)
        } else {
            weight
        };
        Wrench {
            force: plane.to_world(&Vec3::new(tangential[0], tangential[1], fz)),
            torque: Vec3::zeros(),
        }
    }

    /// For the runtime's proxy: the plane with stick up to μs N and slip at
    /// μk N, solved implicitly, so no elastic anchor is needed: the proxy
    /// itself sticks, and the coupling spring is what the F/T then reads.
    fn environment(
        &mut self,
        step: &ProxyStep,
        placement: &Placement,
        theta: &[f64],
    ) -> Option<ProxyLoad> {
        let (m, mu_k, mu_s) = (theta[0], theta[1], theta[2]);
        let friction = Friction {
            stick: mu_s.max(mu_k),
            slip: mu_k,
        };
        Some(ProxyLoad {
            mass: m,
            force: contact::plane(step, m, &placement.plane(), friction),
        })
    }
}

mmt_framework::register_plugin!(
    SubmodelFamily,
    "stribeck_friction",
    StribeckFriction,
    "example shared-object plugin: planar friction with stiction, Stribeck curve (Olsson 1998 eq. 6) and Karnopp stick phase"
);

mmt_framework::declare_plugin!();

#[cfg(test)]
mod tests;
