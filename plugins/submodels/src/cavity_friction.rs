//! The cavity friction submodel (1DOF, §4.5): along the world z axis,
//! `F_z = m (a_z − g_z) + μ sign(v_z) √(F_x² + F_y²)` (eq. 4.5, B.3), θ = [m, μ].
//! Rendering adds the constraint forces of the cavity's walls and floor, as
//! spring-dampers like eq. 5.5.

use crate::common::*;
use mmt_framework::geometry::{Geometry, Placement};
use mmt_framework::plugin::{ParameterSpec, Regression, Submodel, SubmodelArgs};
use mmt_framework::registry::{Configure, SubmodelFamily};
use mmt_framework::rendering::contact::{self, Friction};
use mmt_framework::rendering::{ProxyLoad, ProxyStep};
use mmt_framework::signals::{
    sign_with_deadband, MasterMotion, RemoteSample, Vec3, Wrench, GRAVITY,
};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`CavityFriction`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct CavityFrictionConfig {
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
    /// Dead band of sign(v_z), m/s.
    #[param(unit = "m/s")]
    #[serde(deserialize_with = "check::non_negative")]
    pub velocity_deadband: f64,
    /// Constraint spring, the impedance controller's K (eq. 5.5).
    ///
    /// Wall and floor stiffness K, N/m.
    #[param(unit = "N/m")]
    #[serde(deserialize_with = "check::positive")]
    pub stiffness: f64,
    /// Constraint damper, the impedance controller's B (eq. 5.5).
    ///
    /// Wall and floor damping B, N·s/m.
    #[param(unit = "N s/m")]
    #[serde(deserialize_with = "check::non_negative")]
    pub damping: f64,
    /// Friction regressor's wall load: sqrt(Fx^2 + Fy^2) (B.3, the thesis) or
    /// |Fx| + |Fy|, one wall each.
    #[param(unit = "-", range = "Combined or PerWall")]
    pub wall_load: WallLoad,
    /// With PerWall, a lateral force below this leaves its walls untouched;
    /// with the mass known, a sample touching no wall is uninformative (a rim
    /// grazed on the way in read as μ = 2).
    ///
    /// With `PerWall`: the lateral force on an axis below which its walls
    /// count as untouched, N (the sensor's noise bound). A sample with no
    /// wall touched has nothing to say about μ and, with the mass known,
    /// nothing at all: it is uninformative.
    #[param(unit = "N")]
    #[serde(deserialize_with = "check::non_negative")]
    pub wall_noise: f64,
    /// The mass in contact: estimated jointly with mu (B.2/B.3, the thesis) or
    /// the handed-over mass taken as known.
    #[param(unit = "-", range = "Estimated or Known")]
    pub mass: ContactMass,
    /// Which samples inform μ: every one (the thesis) or those where the
    /// object is not slowing down along its sliding direction.
    #[param(unit = "-", range = "All or NotDecelerating")]
    pub friction_samples: FrictionSamples,
}

impl Default for CavityFrictionConfig {
    fn default() -> Self {
        CavityFrictionConfig {
            mu0: 0.4,
            initial_mass: 0.5,
            velocity_deadband: 0.002,
            stiffness: DEFAULT_STIFFNESS,
            damping: DEFAULT_DAMPING,
            wall_load: WallLoad::PerWall,
            wall_noise: 0.2,
            mass: ContactMass::Known,
            friction_samples: FrictionSamples::NotDecelerating,
        }
    }
}

/// Friction in a vertical cavity (§4.5).
#[derive(Clone, Debug)]
pub struct CavityFriction {
    c: CavityFrictionConfig,
    /// Gripper below the F/T sensor, kg (the world's, B.1).
    gripper_mass: f64,
    theta0: [f64; 2],
    /// The mass taken as known (the hand-over's).
    known_mass: f64,
}

impl Configure<SubmodelFamily> for CavityFriction {
    type Config = CavityFrictionConfig;
    fn configure(c: CavityFrictionConfig, args: &SubmodelArgs) -> Result<Self, String> {
        Ok(CavityFriction {
            gripper_mass: args.gripper_mass,
            theta0: [c.initial_mass, c.mu0],
            known_mass: c.initial_mass,
            c,
        })
    }
}

/// Height above the floor's contact height within which the object's centre
/// counts as resting on the floor, m: the rig's contact compliance and the
/// position's noise are below a millimetre.
const FLOOR_CONTACT: f64 = 0.002;

/// Spring-damper of a one-sided wall: `penetration > 0` means the operator
/// pushes through it along +axis. Returns the interaction force along the axis.
fn wall(penetration: f64, velocity: f64, k: f64, b: f64) -> f64 {
    if penetration > 0.0 {
        k * penetration + b * velocity
    } else {
        0.0
    }
}

impl Submodel for CavityFriction {
    fn parameters(&self) -> &[ParameterSpec] {
        &[MASS, FRICTION]
    }
    fn channels(&self) -> &[&'static str] {
        &["z"]
    }
    /// A cavity.
    fn fits(&self, geometry: &Geometry) -> bool {
        matches!(geometry, Geometry::Cavity(_))
    }
    fn initial_parameters(&self) -> &[f64] {
        &self.theta0
    }
    fn restart(&mut self, theta0: &[f64]) {
        self.known_mass = restarted_mass(theta0, self.known_mass);
    }

    /// B.3: φ = [a_z − g_z, sign(v_z) L], y = F_z − m_g a_z, with the walls'
    /// load L = √(F_x² + F_y²) (`Combined`) or |F_x| + |F_y| (`PerWall`).
    /// Resting on the pocket's floor, F_z holds the floor's reaction, which
    /// B.3 does not model (fitted, it reads as friction: μ far above any
    /// material's): those samples are uninformative.
    fn regress(&mut self, s: &RemoteSample, placement: &Placement, rows: &mut [Regression]) {
        if let Geometry::Cavity(c) = placement.geometry {
            if s.position.z <= c.floor + FLOOR_CONTACT {
                rows.iter_mut().for_each(|r| *r = Regression::UNINFORMATIVE);
                return;
            }
        }
        // The walls are across the pocket's own axes (it may be turned).
        let f = &match placement.geometry {
            Geometry::Cavity(c) => c.to_pocket(&s.wrench.force),
            _ => s.wrench.force,
        };
        let lateral = match self.c.wall_load {
            WallLoad::Combined => (f.x * f.x + f.y * f.y).sqrt(),
            WallLoad::PerWall => {
                let touched = |f: f64| {
                    if f.abs() > self.c.wall_noise {
                        f.abs()
                    } else {
                        0.0
                    }
                };
                let load = touched(f.x) + touched(f.y);
                if load == 0.0 && self.c.mass == ContactMass::Known {
                    rows.iter_mut().for_each(|r| *r = Regression::UNINFORMATIVE);
                    return;
                }
                load
            }
        };
        if !self
            .c
            .friction_samples
            .informs(&[s.velocity.z], &[s.acceleration.z])
        {
            rows.iter_mut().for_each(|r| *r = Regression::UNINFORMATIVE);
            return;
        }
        if let Some(row) = rows.first_mut() {
            let y = without_gripper_inertia(f.z, s.acceleration.z, self.gripper_mass);
            let phi_m = s.acceleration.z - GRAVITY.z;
            (row.y, row.phi[0]) = contact_mass_term(self.c.mass, y, phi_m, self.known_mass);
            row.phi[1] = sign_with_deadband(s.velocity.z, self.c.velocity_deadband) * lateral;
        }
    }

    fn render(&mut self, motion: &MasterMotion, placement: &Placement, theta: &[f64]) -> Wrench {
        let (m, mu) = (theta[0], theta[1]);
        let (k, b) = (self.c.stiffness, self.c.damping);
        let p = motion.position;
        let v = motion.velocity;
        let mut force = (motion.acceleration - GRAVITY) * m;
        if let Geometry::Cavity(c) = placement.geometry {
            if p.z < c.top {
                // Across the pocket's own axes (it may be turned).
                let d = c.offset(&p);
                let (dx, dy) = (d.x, d.y);
                let vp = c.to_pocket(&v);
                // Walls at ±clearance: penetration measured outward on each side.
                let wx =
                    wall(dx - c.clearance.x, vp.x, k, b) - wall(-dx - c.clearance.x, -vp.x, k, b);
                let wy =
                    wall(dy - c.clearance.y, vp.y, k, b) - wall(-dy - c.clearance.y, -vp.y, k, b);
                let floor = -wall(c.floor - p.z, -v.z, k, b);
                let lateral = (wx * wx + wy * wy).sqrt();
                force += c.to_world(&Vec3::new(
                    wx,
                    wy,
                    floor + mu * sign_with_deadband(v.z, self.c.velocity_deadband) * lateral,
                ));
            }
        }
        Wrench {
            force,
            torque: Vec3::zeros(),
        }
    }

    /// The pocket's walls and floor hold the object, with friction μ times
    /// the load of every wall and the floor in contact.
    fn environment(
        &mut self,
        step: &ProxyStep,
        placement: &Placement,
        theta: &[f64],
    ) -> Option<ProxyLoad> {
        let (m, mu) = (theta[0], theta[1]);
        let force = match placement.geometry {
            Geometry::Cavity(c) => contact::cavity(step, m, &c, Friction::coulomb(mu)),
            _ => Vec3::zeros(),
        };
        Some(ProxyLoad { mass: m, force })
    }
}

mmt_framework::register_plugin!(
    SubmodelFamily,
    "cavity_friction",
    CavityFriction,
    "friction in a vertical cavity F_z = m (a_z - g) + mu sign(v_z) |F_xy|, eq. 4.5/B.3, with walls and floor"
);

#[cfg(test)]
mod tests {
    use super::*;
    use mmt_framework::geometry::Cavity;
    use mmt_framework::signals::Vec2;

    fn pocket() -> Placement {
        Placement {
            geometry: Geometry::Cavity(Cavity {
                centre: Vec2::new(0.5, 0.2),
                clearance: Vec2::new(0.01, 0.01),
                top: 0.16,
                floor: 0.10,
                yaw: 0.0,
            }),
            anchor: Vec3::new(0.5, 0.2, 0.16),
        }
    }

    /// Pressed against a wall (1 N) and sliding down at 2 cm/s, at `z`.
    fn sample(z: f64, f_z: f64) -> RemoteSample {
        RemoteSample {
            t: 1.0,
            position: Vec3::new(0.51, 0.2, z),
            velocity: Vec3::new(0.0, 0.0, -0.02),
            acceleration: Vec3::zeros(),
            wrench: Wrench {
                force: Vec3::new(1.0, 0.0, f_z),
                torque: Vec3::zeros(),
            },
        }
    }

    #[test]
    fn samples_on_the_floor_are_uninformative_and_above_it_are_b3() {
        let mut c =
            CavityFriction::configure(CavityFrictionConfig::default(), &SubmodelArgs::default())
                .unwrap();
        c.restart(&[0.35, 0.4]);
        let mut rows = [Regression::default()];
        // Between the walls above the floor: y = F_z − m (a − g), φ_μ = sign(v) L.
        c.regress(&sample(0.13, 3.7), &pocket(), &mut rows);
        assert!((rows[0].y - (3.7 - 0.35 * 9.81)).abs() < 1e-9, "{rows:?}");
        assert_eq!(rows[0].phi[1], -1.0);
        // Resting on the floor, F_z holds the floor's reaction.
        c.regress(&sample(0.1005, 12.0), &pocket(), &mut rows);
        assert!(!rows[0].y.is_finite(), "{rows:?}");
        assert_eq!(rows[0].phi, [0.0; mmt_framework::plugin::MAX_PARAMETERS]);
    }
}
