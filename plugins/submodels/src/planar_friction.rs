//! The planar friction submodel (3DOF, §4.3): in the surface's x and y,
//! `F = m (a − g) + μ F_n sign(v)` (eq. 4.1 with the measured normal force,
//! B.2; on the thesis's level table the weight has no share in x and y, on a
//! wall it is all there and the normal load is the push alone), θ = [m, μ]. Rendering: eq. 5.2-5.4 inside the plane's bounds, and the
//! constraint forces of eq. 5.5-5.7 against the plane.

use crate::common::*;
use mmt_framework::geometry::Placement;
use mmt_framework::plugin::{ParameterSpec, Regression, Submodel, SubmodelArgs};
use mmt_framework::registry::{Configure, SubmodelFamily};
use mmt_framework::rendering::contact::{self, Friction};
use mmt_framework::rendering::{ProxyLoad, ProxyStep};
use mmt_framework::signals::{
    sign_with_deadband, MasterMotion, RemoteSample, Vec3, Wrench, G, GRAVITY,
};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`PlanarFriction`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct PlanarFrictionConfig {
    /// Friction coefficient rendered before any estimate (0.4 in the thesis,
    /// §5.3.5).
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::non_negative")]
    pub mu0: f64,
    /// Mass rendered before any estimate, θ0's m.
    #[param(unit = "kg")]
    #[serde(deserialize_with = "check::non_negative")]
    pub initial_mass: f64,
    /// |v| below which sign(v) is 0, so noise at rest does not flip the
    /// friction term.
    ///
    /// Dead band of sign(v), m/s.
    #[param(unit = "m/s")]
    #[serde(deserialize_with = "check::non_negative")]
    pub velocity_deadband: f64,
    /// Constraint spring, the impedance controller's K (eq. 5.5).
    ///
    /// Constraint stiffness K, N/m (eq. 5.5).
    #[param(unit = "N/m")]
    #[serde(deserialize_with = "check::positive")]
    pub stiffness: f64,
    /// Constraint damper, the impedance controller's B (eq. 5.5).
    ///
    /// Constraint damping B, N·s/m (eq. 5.5).
    #[param(unit = "N s/m")]
    #[serde(deserialize_with = "check::non_negative")]
    pub damping: f64,
    /// Constraint torque spring about the in-plane axes (eq. 5.6-5.7).
    ///
    /// Rotational stiffness, N·m/rad (eq. 5.6-5.7).
    #[param(unit = "N m/rad")]
    #[serde(deserialize_with = "check::non_negative")]
    pub rotational_stiffness: f64,
    /// Constraint torque damper about the in-plane axes (eq. 5.6-5.7).
    ///
    /// Rotational damping, N·m·s/rad (eq. 5.6-5.7).
    #[param(unit = "N m s/rad")]
    #[serde(deserialize_with = "check::non_negative")]
    pub rotational_damping: f64,
    /// Inertia I about the normal (eq. 5.4); not estimated.
    ///
    /// Rotational inertia I about the normal, kg·m² (eq. 5.4).
    #[param(unit = "kg m^2")]
    #[serde(deserialize_with = "check::non_negative")]
    pub rotational_inertia: f64,
    /// Coulomb torque e about the normal (eq. 5.4); not estimated.
    ///
    /// Rotational Coulomb friction e about the normal, N·m (eq. 5.4).
    #[param(unit = "N m")]
    #[serde(deserialize_with = "check::non_negative")]
    pub rotational_friction: f64,
    /// Friction regressor's normal load: -F.n (B.2, the thesis) or -(F + m g).n
    /// with the handed-over mass.
    #[param(unit = "-", range = "Measured or WithWeight")]
    pub normal_load: NormalLoad,
    /// The mass in contact: estimated jointly with mu (B.2/B.3, the thesis) or
    /// the handed-over mass taken as known.
    #[param(unit = "-", range = "Estimated or Known")]
    pub mass: ContactMass,
    /// Friction regressor's direction: sign(v) per axis (B.2, the thesis) or
    /// the unit tangential velocity (isotropic Coulomb).
    ///
    /// The direction of the friction term in the regression.
    #[param(unit = "-", range = "PerAxis or Velocity")]
    pub friction_direction: FrictionDirection,
    /// Which samples inform μ: every one (the thesis) or those where the
    /// object is not slowing down along its sliding direction.
    #[param(unit = "-", range = "All or NotDecelerating")]
    pub friction_samples: FrictionSamples,
}

impl Default for PlanarFrictionConfig {
    fn default() -> Self {
        PlanarFrictionConfig {
            mu0: 0.4,
            initial_mass: 0.5,
            velocity_deadband: 0.002,
            stiffness: DEFAULT_STIFFNESS,
            damping: DEFAULT_DAMPING,
            rotational_stiffness: 0.0,
            rotational_damping: 0.0,
            rotational_inertia: 0.0,
            rotational_friction: 0.0,
            normal_load: NormalLoad::WithWeight,
            mass: ContactMass::Known,
            friction_direction: FrictionDirection::Velocity,
            friction_samples: FrictionSamples::NotDecelerating,
        }
    }
}

/// Friction on a bounded plane (§4.3).
#[derive(Clone, Debug)]
pub struct PlanarFriction {
    c: PlanarFrictionConfig,
    /// Gripper below the F/T sensor, kg (the world's, B.1).
    gripper_mass: f64,
    theta0: [f64; 2],
    /// The mass taken as known in the normal load (the hand-over's).
    known_mass: f64,
}

impl Configure<SubmodelFamily> for PlanarFriction {
    type Config = PlanarFrictionConfig;
    fn configure(c: PlanarFrictionConfig, args: &SubmodelArgs) -> Result<Self, String> {
        Ok(PlanarFriction {
            gripper_mass: args.gripper_mass,
            theta0: [c.initial_mass, c.mu0],
            known_mass: c.initial_mass,
            c,
        })
    }
}

impl Submodel for PlanarFriction {
    fn parameters(&self) -> &[ParameterSpec] {
        &[MASS, FRICTION]
    }
    fn channels(&self) -> &[&'static str] {
        &["x", "y"]
    }
    /// A planar surface.
    fn fits(&self, geometry: &mmt_framework::geometry::Geometry) -> bool {
        matches!(geometry, mmt_framework::geometry::Geometry::Plane(_))
    }
    fn initial_parameters(&self) -> &[f64] {
        &self.theta0
    }
    fn restart(&mut self, theta0: &[f64]) {
        self.known_mass = restarted_mass(theta0, self.known_mass);
    }

    /// B.2 in the surface frame: φ = [(a − g)_t, d_t F_n], y = F_t − m_g a_t,
    /// with the weight's tangential share in the mass term (zero on a level
    /// table, as B.2 has it; the whole weight on a wall), with
    /// d_t = sign(v_t) per axis (`PerAxis`) or v_t / |v_t| (`Velocity`),
    /// with F_n = max(0, −F·n) the measured force pressing into the surface
    /// (`Measured`) or max(0, −(F + m g)·n), the push and the weight
    /// (`WithWeight`, m the mass handed over at the detection).
    fn regress(&mut self, s: &RemoteSample, placement: &Placement, rows: &mut [Regression]) {
        let plane = placement.plane();
        let a = plane.to_surface(&s.acceleration);
        let a_minus_g = plane.to_surface(&(s.acceleration - GRAVITY));
        let v = plane.to_surface(&s.velocity);
        let f = plane.to_surface(&s.wrench.force);
        let normal_load = match self.c.normal_load {
            NormalLoad::Measured => (-f.z).max(0.0),
            NormalLoad::WithWeight => {
                let weight = plane.to_surface(&(GRAVITY * self.known_mass.max(0.0)));
                (-(f.z + weight.z)).max(0.0)
            }
        };
        if !self.c.friction_samples.informs(&[v.x, v.y], &[a.x, a.y]) {
            rows.iter_mut().for_each(|r| *r = Regression::UNINFORMATIVE);
            return;
        }
        let direction = friction_direction(
            self.c.friction_direction,
            v.x,
            v.y,
            self.c.velocity_deadband,
        );
        for (axis, row) in rows.iter_mut().enumerate().take(2) {
            let y = without_gripper_inertia(f[axis], a[axis], self.gripper_mass);
            (row.y, row.phi[0]) =
                contact_mass_term(self.c.mass, y, a_minus_g[axis], self.known_mass);
            row.phi[1] = direction[axis] * normal_load;
        }
    }

    /// Eq. 5.2-5.7 as interaction forces (the thesis writes eq. 5.5 as the
    /// device force; its negation is used here, see `mmt_framework::signals`).
    fn render(&mut self, motion: &MasterMotion, placement: &Placement, theta: &[f64]) -> Wrench {
        let (m, mu) = (theta[0], theta[1]);
        let plane = placement.plane();
        let p = plane.local_position(&motion.position);
        let v = plane.to_surface(&motion.velocity);
        // The weight splits along and across the surface: its normal share
        // loads friction, its tangential share (all of it on a wall) is
        // carried by the hand like inertia.
        let a = plane.to_surface(&(motion.acceleration - GRAVITY));
        let db = self.c.velocity_deadband;
        let level = plane.normal.z.max(0.0);
        let friction = mu * m * G * level;
        // Eq. 5.2-5.3: friction only within the plane's bounds.
        let fx = m * a.x
            + if p.x.abs() < plane.half_extents.x {
                friction * sign_with_deadband(v.x, db)
            } else {
                0.0
            };
        let fy = m * a.y
            + if p.y.abs() < plane.half_extents.y {
                friction * sign_with_deadband(v.y, db)
            } else {
                0.0
            };
        // Eq. 5.5: below the plane a spring-damper pushes back; above it the
        // operator carries the weight.
        let fz = if p.z <= 0.0 {
            -(self.c.stiffness * (-p.z) - self.c.damping * v.z)
        } else {
            m * G * level
        };
        let force = plane.to_world(&Vec3::new(fx, fy, fz));
        // Eq. 5.4, 5.6-5.7 in the surface frame.
        let th = plane.to_surface(&motion.orientation);
        let w = plane.to_surface(&motion.angular_velocity);
        let wd = plane.to_surface(&motion.angular_acceleration);
        let constraint = |angle: f64, rate: f64| {
            if rate == 0.0 {
                0.0
            } else {
                -(self.c.rotational_stiffness * (-angle) - self.c.rotational_damping * rate)
            }
        };
        let tau = Vec3::new(
            constraint(th.x, w.x),
            constraint(th.y, w.y),
            self.c.rotational_inertia * wd.z
                + self.c.rotational_friction * sign_with_deadband(w.z, 0.0),
        );
        Wrench {
            force,
            torque: plane.to_world(&tau),
        }
    }

    /// The bounded plane carries the object (its weight and the push) and
    /// resists sliding with Coulomb friction μ N as a vector.
    fn environment(
        &mut self,
        step: &ProxyStep,
        placement: &Placement,
        theta: &[f64],
    ) -> Option<ProxyLoad> {
        let (m, mu) = (theta[0], theta[1]);
        Some(ProxyLoad {
            mass: m,
            force: contact::plane(step, m, &placement.plane(), Friction::coulomb(mu)),
        })
    }
}

mmt_framework::register_plugin!(
    SubmodelFamily,
    "planar_friction",
    PlanarFriction,
    "friction on a bounded plane F = m a + mu F_n sign(v), eq. 4.1/B.2, rendering eq. 5.2-5.7"
);
