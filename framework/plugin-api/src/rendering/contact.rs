//! Constraint and friction forces on the proxy ([`super::proxy`]): what a
//! submodel's [`crate::plugin::Submodel::environment`] is built from.
//!
//! Each force is solved for the proxy's next-tick velocity, as a rigid-body
//! engine solves a contact: a surface pushes just hard enough that the
//! proxy does not pass through it (and only pushes), and friction is the
//! force that would stop the tangential motion within the tick, projected
//! onto the friction disk `|F_t| ≤ μ N`. That is Coulomb friction in
//! implicit, discrete time (Kikuuwe et al. 2006, "Proxy-based sliding mode
//! control" and their implicit Coulomb friction): it opposes the tangential
//! velocity as a vector, isotropic, holds a resting object exactly still,
//! and cannot limit-cycle at any rate, where `μ N sign(v)` per axis buzzes.

use super::proxy::ProxyStep;
use crate::geometry::{Cavity, Plane};
use crate::signals::Vec3;

/// Depth below a surface that the proxy is pushed back out of per second,
/// as a fraction of the depth (1/s): a proxy that is inside a surface when
/// the surface is engaged leaves it over tens of milliseconds, not at once.
const RECOVERY_RATE: f64 = 50.0;
/// Fastest speed at which a penetrating proxy is pushed out, m/s.
const MAX_RECOVERY_SPEED: f64 = 0.05;

/// Coulomb friction with a static limit (Hayward & Armstrong 2000's stick
/// and slip, without the elastic bristle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Friction coefficient while sticking (the static limit μ_s).
    pub stick: f64,
    /// Friction coefficient while sliding (μ_k).
    pub slip: f64,
}

impl Friction {
    /// One coefficient for stick and slip.
    pub fn coulomb(mu: f64) -> Self {
        Friction {
            stick: mu,
            slip: mu,
        }
    }

    /// The coefficients made physical: finite, non-negative, and slip not
    /// above stick (a negative μ would push energy into the hand).
    fn physical(self) -> (f64, f64) {
        let clean = |m: f64| if m.is_finite() { m.max(0.0) } else { 0.0 };
        let stick = clean(self.stick);
        (stick, clean(self.slip).min(stick))
    }
}

/// Normal force of a one-sided constraint along unit `normal`, where the
/// proxy's gap to the surface is `gap` (negative: inside) and its free
/// next-tick velocity along the normal `vn`. Returns the force's size
/// along `normal` (never negative) for an object of `mass`.
fn normal_force(step: &ProxyStep, mass: f64, gap: f64, vn: f64) -> f64 {
    // Allowed normal velocity next tick: close the gap exactly, or leave a
    // penetration at a bounded speed.
    let allowed = if gap >= 0.0 {
        -gap / step.dt
    } else {
        (-gap * RECOVERY_RATE).min(MAX_RECOVERY_SPEED)
    };
    if vn >= allowed {
        0.0
    } else {
        (allowed - vn) * step.effective_mass(mass) / step.dt
    }
}

/// Friction on the tangential free velocity `vt` under normal load `load`.
fn friction_force(step: &ProxyStep, mass: f64, vt: Vec3, load: f64, friction: Friction) -> Vec3 {
    let (stick, slip) = friction.physical();
    if load <= 0.0 {
        return Vec3::zeros();
    }
    let stop = step.force_for(mass, -vt);
    let size = stop.norm();
    if size <= stick * load {
        stop
    } else {
        stop * (slip * load / size)
    }
}

/// The force of a bounded plane on the proxy of an object of `mass`:
/// normal contact and friction. The plane is where the object's centre is
/// when it rests on the surface ([`Plane`]); outside its bounds nothing acts.
pub fn plane(step: &ProxyStep, mass: f64, plane: &Plane, friction: Friction) -> Vec3 {
    if !plane.within_bounds(&step.position) {
        return Vec3::zeros();
    }
    let gap = plane.local_position(&step.position).z;
    let free = step.free_velocity(mass);
    let n = plane.normal;
    let vn = free.dot(&n);
    let load = normal_force(step, mass, gap, vn);
    if load == 0.0 {
        return Vec3::zeros();
    }
    let vt = free - n * vn;
    n * load + friction_force(step, mass, vt, load, friction)
}

/// The force of a vertical cavity's walls and floor on the proxy of an
/// object of `mass`, with friction against the walls and floor in contact
/// (its limit is μ times the sum of their normal loads: pressed into a
/// corner, each wall adds its own). Nothing acts above the cavity's top.
pub fn cavity(step: &ProxyStep, mass: f64, cavity: &Cavity, friction: Friction) -> Vec3 {
    let p = step.position;
    if p.z >= cavity.top {
        return Vec3::zeros();
    }
    // Walls are solved across the pocket's own axes (it may be turned).
    let free = cavity.to_pocket(&step.free_velocity(mass));
    let offset = cavity.offset(&p);
    let offset = [offset.x, offset.y];
    let clearance = [cavity.clearance.x, cavity.clearance.y];
    let mut force = Vec3::zeros();
    let mut constrained = [false; 3];
    let mut load = 0.0;
    for axis in 0..2 {
        // The wall on the + side pushes toward −, the one on the − side toward +.
        let up = normal_force(step, mass, clearance[axis] - offset[axis], -free[axis]);
        let down = normal_force(step, mass, clearance[axis] + offset[axis], free[axis]);
        let f = down - up;
        if f != 0.0 {
            force[axis] = f;
            constrained[axis] = true;
            load += f.abs();
        }
    }
    let floor = normal_force(step, mass, p.z - cavity.floor, free.z);
    if floor > 0.0 {
        force.z = floor;
        constrained[2] = true;
        load += floor;
    }
    let mut vt = free;
    for (axis, c) in constrained.iter().enumerate() {
        if *c {
            vt[axis] = 0.0;
        }
    }
    // Friction is isotropic: solved in the world frame for the tangential
    // free velocity.
    cavity.to_world(&force) + friction_force(step, mass, cavity.to_world(&vt), load, friction)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rendering::{Coupling, Proxy, ProxyLoad};
    use crate::signals::Vec2;

    const K: Coupling = Coupling {
        stiffness: 400.0,
        damping: 40.0,
    };

    fn table() -> Plane {
        Plane::horizontal(Vec3::new(0.5, 0.0, 0.04), Vec2::new(0.4, 0.3))
    }

    /// Runs the proxy on the table toward `target(t)`, returning the
    /// rendered forces.
    fn on_table(mu: f64, ticks: usize, target: impl Fn(f64) -> Vec3) -> (Vec<Vec3>, Proxy) {
        let m = 0.35;
        let start = target(0.0);
        let mut p = Proxy::new(Vec3::new(0.3, start.y, 0.04), K, 0.7, 1e-3);
        let mut out = Vec::new();
        for k in 0..ticks {
            let s = p.step(target(k as f64 * 1e-3));
            let f = plane(&s, m, &table(), Friction::coulomb(mu));
            out.push(p.advance(&s, ProxyLoad { mass: m, force: f }));
        }
        (out, p)
    }

    #[test]
    fn pressing_renders_the_push_and_the_surface_carries_the_weight() {
        // Target 5 mm below the contact height: the F/T reads −K·5 mm.
        let (f, p) = on_table(0.3, 2000, |_| Vec3::new(0.3, 0.0, 0.035));
        let last = f.last().unwrap();
        assert!((last.z + 2.0).abs() < 1e-3, "{last:?}");
        assert!((p.position().z - 0.04).abs() < 1e-6);
    }

    #[test]
    fn a_slide_renders_mu_times_weight_plus_push_opposite_the_motion() {
        let (mu, m, push) = (0.25, 0.35, 2.0);
        // Pressing 2 N while the target moves diagonally at 40 mm/s.
        let dir = Vec3::new(1.0, 1.0, 0.0).normalize();
        let (f, p) = on_table(mu, 3000, |t| {
            Vec3::new(0.3, 0.0, 0.04 - push / 400.0) + dir * (0.04 * t)
        });
        let last = f.last().unwrap();
        let lateral = Vec3::new(last.x, last.y, 0.0);
        assert!(
            (lateral.norm() - mu * (m * 9.81 + push)).abs() < 0.02,
            "{last:?}"
        );
        assert!(
            lateral.normalize().dot(&dir) > 0.999,
            "friction along the motion"
        );
        assert!((p.velocity().norm() - 0.04).abs() < 1e-3);
    }

    #[test]
    fn holding_still_on_the_surface_has_no_limit_cycle() {
        // A small lateral pull below the static limit: stick, and no tick
        // differs from the last by more than numerical noise.
        let (f, _) = on_table(0.3, 3000, |_| Vec3::new(0.301, 0.0, 0.035));
        let late = &f[2000..];
        for w in late.windows(2) {
            assert!((w[1] - w[0]).norm() < 1e-9, "{:?} -> {:?}", w[0], w[1]);
        }
        assert!(
            (late[0].x - 0.4).abs() < 1e-3,
            "the spring's pull is held by friction"
        );
    }

    #[test]
    fn off_the_plane_nothing_acts() {
        let step = Proxy::new(Vec3::new(2.0, 0.0, 0.0), K, 0.7, 1e-3).step(Vec3::zeros());
        assert_eq!(
            plane(&step, 0.35, &table(), Friction::coulomb(0.3)),
            Vec3::zeros()
        );
    }

    #[test]
    fn a_corner_of_the_cavity_holds_with_the_friction_of_both_walls() {
        let c = Cavity {
            centre: Vec2::new(0.55, 0.2),
            clearance: Vec2::new(0.001, 0.001),
            top: 0.09,
            floor: 0.06,
            yaw: 0.0,
        };
        let (m, mu) = (0.35, 0.28);
        // Target pressed 3 N into the +x wall and 3 N into the +y wall and
        // moving down slowly: friction on z is μ (N_x + N_y).
        let mut p = Proxy::new(Vec3::new(0.55, 0.2, 0.085), K, 0.7, 1e-3);
        let mut last = Vec3::zeros();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let target = Vec3::new(0.551 + 3.0 / 400.0, 0.201 + 3.0 / 400.0, 0.085 - 0.005 * t);
            let s = p.step(target);
            let f = cavity(&s, m, &c, Friction::coulomb(mu));
            last = p.advance(&s, ProxyLoad { mass: m, force: f });
        }
        assert!(
            (last.x - 3.0).abs() < 0.01 && (last.y - 3.0).abs() < 0.01,
            "{last:?}"
        );
        // Moving down: friction acts up on the object, the hand pushes down
        // less than the weight would need: F_z = m g − μ (N_x + N_y).
        assert!((last.z - (m * 9.81 - mu * 6.0)).abs() < 0.05, "{last:?}");
    }
}
