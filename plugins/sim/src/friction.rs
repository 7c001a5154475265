//! Contact friction with a static peak above the kinetic level, applied
//! through rapier's contact-modification hook.
//!
//! The law is Stribeck's with a Gaussian decay (Olsson et al. 1998, the
//! thesis's ref. [11]):
//!
//! ```text
//! μ(v_t) = μk + (μs − μk) · exp(−(|v_t| / v_s)²)
//! ```
//!
//! with `v_t` the tangential sliding speed at the contact and `v_s` the
//! Stribeck velocity. rapier's solver bounds the friction impulse by
//! `μ · normal impulse` and otherwise holds the contact still, so at rest the
//! contact sticks until the tangential force exceeds `μs N`, and once sliding
//! faster than a few `v_s` it resists with `μk N`.

use mmt_framework::world::Friction;
use rapier3d_f64::prelude::*;

/// The friction coefficient at tangential sliding speed `speed`, m/s.
pub fn stribeck(friction: &Friction, speed: f64, stribeck_velocity: f64) -> f64 {
    let r = speed / stribeck_velocity;
    friction.mu_k + (friction.mu_s - friction.mu_k) * (-r * r).exp()
}

/// The hook: every contact with a fixed object gets that object's friction
/// law, evaluated at the grasped body's current tangential speed.
pub struct StribeckHooks {
    /// Friction law of each fixed collider, by collider handle.
    pub laws: Vec<(ColliderHandle, Friction)>,
    /// The grasped body (the only moving one).
    pub tool: RigidBodyHandle,
    /// Stribeck velocity v_s, m/s.
    pub stribeck_velocity: f64,
}

impl StribeckHooks {
    fn law(&self, c: ColliderHandle) -> Option<&Friction> {
        self.laws.iter().find(|(h, _)| *h == c).map(|(_, f)| f)
    }
}

impl PhysicsHooks for StribeckHooks {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let Some(law) = self
            .law(context.collider1)
            .or_else(|| self.law(context.collider2))
            .copied()
        else {
            return;
        };
        let v = context
            .bodies
            .get(self.tool)
            .map(|b| b.linvel())
            .unwrap_or_default();
        if let Some(rigid) = context.rigid_mut() {
            let n = *rigid.normal;
            let tangential = v - n * v.dot(n);
            *rigid.friction = stribeck(&law, tangential.length(), self.stribeck_velocity);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_peak_at_rest_kinetic_level_when_sliding() {
        let f = Friction {
            mu_s: 0.30,
            mu_k: 0.23,
        };
        assert!((stribeck(&f, 0.0, 0.002) - 0.30).abs() < 1e-12);
        assert!((stribeck(&f, 0.02, 0.002) - 0.23).abs() < 1e-9);
        let mid = stribeck(&f, 0.002, 0.002);
        assert!(mid > 0.23 && mid < 0.30);
    }
}
