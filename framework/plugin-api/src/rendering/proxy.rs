//! The local proxy of the grasped object (design §10).
//!
//! On the remote site the object (mass `m`, held by a gripper of mass `m_g`)
//! is driven by the robot's Cartesian impedance toward the commanded target
//! `x_v`, with the gripper's weight compensated and the object's not:
//!
//! ```text
//! (m + m_g) ẍ = K (x_v − x) − D ẋ + m g + F_env
//! ```
//!
//! and the F/T sensor between flange and gripper, biased with the gripper
//! hanging still, measures `K (x_v − x) − D ẋ` (the interaction force of
//! [`crate::signals`]). The proxy integrates the same equation locally, with
//! the submodel's estimate of `m` and its environment force `F_env`, and
//! renders the same force. Resting on a surface, the surface carries
//! `m g` plus whatever the operator presses with, continuously.
//!
//! Integration is semi-implicit at the tick rate: the damping is implicit,
//! so it is stable for any mass, and constraint forces are solved for the
//! next tick's velocity ([`super::contact`]), so contacts and friction
//! cannot chatter.

use crate::signals::{Vec3, GRAVITY};
use serde::{Deserialize, Serialize};

/// Smallest mass the proxy is integrated with, kg: a rig with no gripper
/// and an object estimated at zero mass still has a well-posed proxy.
pub const MIN_PROXY_MASS: f64 = 0.01;

/// The remote robot's translational Cartesian impedance, the proxy's
/// coupling to the virtual position.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    /// Stiffness K, N/m.
    #[serde(deserialize_with = "crate::check::positive")]
    pub stiffness: f64,
    /// Damping D, N·s/m.
    #[serde(deserialize_with = "crate::check::non_negative")]
    pub damping: f64,
}

/// What a submodel sees of the proxy for one tick: its state, the target it
/// is pulled toward, and how it responds to a force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProxyStep {
    /// Proxy (object centre) position now, world frame, m.
    pub position: Vec3,
    /// Proxy velocity now, world frame, m/s.
    pub velocity: Vec3,
    /// Virtual position the coupling pulls toward, world frame, m.
    pub target: Vec3,
    /// The coupling.
    pub coupling: Coupling,
    /// Gripper mass moved with the object, its weight compensated, kg.
    pub gripper_mass: f64,
    /// Tick period, s.
    pub dt: f64,
}

impl ProxyStep {
    /// Mass the coupling moves for an object of `object_mass`, kg (the
    /// object's estimate floored at zero, plus the gripper).
    pub fn moved_mass(&self, object_mass: f64) -> f64 {
        (object_mass.max(0.0) + self.gripper_mass).max(MIN_PROXY_MASS)
    }

    /// Mass that an environment force acts against over one tick, with the
    /// implicit damping folded in, kg: a force `F` held for the tick changes
    /// the next velocity by `F dt / effective_mass`.
    pub fn effective_mass(&self, object_mass: f64) -> f64 {
        self.moved_mass(object_mass) + self.dt * self.coupling.damping
    }

    /// The coupling's spring force `K (x_v − x)`, N.
    pub fn spring(&self) -> Vec3 {
        (self.target - self.position) * self.coupling.stiffness
    }

    /// The velocity the proxy would have next tick with no environment force
    /// (coupling and the object's weight only), m/s.
    pub fn free_velocity(&self, object_mass: f64) -> Vec3 {
        let m = self.moved_mass(object_mass);
        let weight = GRAVITY * object_mass.max(0.0);
        (self.velocity * m + (self.spring() + weight) * self.dt) / self.effective_mass(object_mass)
    }

    /// The environment force that changes next tick's velocity by `dv`, N.
    pub fn force_for(&self, object_mass: f64, dv: Vec3) -> Vec3 {
        dv * (self.effective_mass(object_mass) / self.dt)
    }
}

/// What the environment does to the object this tick, as a submodel models it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProxyLoad {
    /// The object's mass, kg (its weight is applied by the proxy).
    pub mass: f64,
    /// Force of the environment on the object (contact, friction, drag), N.
    pub force: Vec3,
}

impl ProxyLoad {
    /// Free space: an object of `mass` and no environment force.
    pub fn free(mass: f64) -> Self {
        ProxyLoad {
            mass,
            force: Vec3::zeros(),
        }
    }

    fn is_finite(&self) -> bool {
        self.mass.is_finite() && self.force.iter().all(|c| c.is_finite())
    }
}

/// The proxy's state and its integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proxy {
    position: Vec3,
    velocity: Vec3,
    coupling: Coupling,
    gripper_mass: f64,
    dt: f64,
}

impl Proxy {
    /// A proxy at rest at `start`.
    pub fn new(start: Vec3, coupling: Coupling, gripper_mass: f64, dt: f64) -> Self {
        Proxy {
            position: start,
            velocity: Vec3::zeros(),
            coupling,
            gripper_mass: gripper_mass.max(0.0),
            dt,
        }
    }

    /// Position, world frame, m.
    pub fn position(&self) -> Vec3 {
        self.position
    }

    /// Velocity, world frame, m/s.
    pub fn velocity(&self) -> Vec3 {
        self.velocity
    }

    /// This tick's view of the proxy for a submodel, pulled toward `target`.
    pub fn step(&self, target: Vec3) -> ProxyStep {
        ProxyStep {
            position: self.position,
            velocity: self.velocity,
            target,
            coupling: self.coupling,
            gripper_mass: self.gripper_mass,
            dt: self.dt,
        }
    }

    /// Renders and integrates one tick: returns the interaction force the
    /// remote F/T would measure, `K (x_v − x) − D ẋ`, and moves the
    /// proxy under `load`. A non-finite load is taken as free space with no
    /// object mass, and a proxy whose state would become non-finite restarts
    /// at rest at the target: a NaN never becomes a rendered force.
    pub fn advance(&mut self, step: &ProxyStep, load: ProxyLoad) -> Vec3 {
        let load = if load.is_finite() {
            load
        } else {
            ProxyLoad::free(0.0)
        };
        let v =
            step.free_velocity(load.mass) + load.force * (self.dt / step.effective_mass(load.mass));
        // The coupling force the implicit step applied: the spring now and
        // the damper at the new velocity.
        let rendered = step.spring() - v * self.coupling.damping;
        let x = self.position + v * self.dt;
        if x.iter().chain(v.iter()).all(|c| c.is_finite()) {
            self.position = x;
            self.velocity = v;
        } else {
            self.position = step.target;
            self.velocity = Vec3::zeros();
        }
        if rendered.iter().all(|c| c.is_finite()) {
            rendered
        } else {
            Vec3::zeros()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: Coupling = Coupling {
        stiffness: 400.0,
        damping: 40.0,
    };

    #[test]
    fn free_object_sags_by_its_weight_over_k_and_renders_it() {
        let target = Vec3::new(0.3, -0.1, 0.4);
        let mut p = Proxy::new(target, K, 0.7, 1e-3);
        let mut f = Vec3::zeros();
        for _ in 0..3000 {
            let s = p.step(target);
            f = p.advance(&s, ProxyLoad::free(0.35));
        }
        // The remote F/T reads m g upward when the object hangs still.
        assert!((f.z - 0.35 * 9.81).abs() < 1e-3, "{f:?}");
        assert!((target.z - p.position().z - 0.35 * 9.81 / 400.0).abs() < 1e-5);
    }

    #[test]
    fn moving_target_renders_total_inertia_plus_weight() {
        // Constant acceleration a: in steady state F = (m + m_g) a − m g.
        let (m, mg, a) = (0.35, 0.7, 0.5);
        let mut p = Proxy::new(Vec3::zeros(), K, mg, 1e-3);
        let mut f = Vec3::zeros();
        for k in 0..4000 {
            let t = k as f64 * 1e-3;
            let s = p.step(Vec3::new(0.5 * a * t * t, 0.0, 0.0));
            f = p.advance(&s, ProxyLoad::free(m));
        }
        assert!((f.x - (m + mg) * a).abs() < 0.01, "{f:?}");
        assert!((f.z - m * 9.81).abs() < 0.01, "{f:?}");
    }

    #[test]
    fn non_finite_load_or_mass_never_renders_a_nan() {
        let mut p = Proxy::new(Vec3::zeros(), K, 0.0, 1e-3);
        for bad in [f64::NAN, f64::INFINITY, -1.0e308] {
            let s = p.step(Vec3::new(0.01, 0.0, 0.0));
            let f = p.advance(
                &s,
                ProxyLoad {
                    mass: bad,
                    force: Vec3::new(bad, 0.0, 0.0),
                },
            );
            assert!(f.iter().all(|c| c.is_finite()));
            assert!(p.position().iter().all(|c| c.is_finite()));
        }
    }
}
