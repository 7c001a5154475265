//! The bound on the device force's rate of change: the runtime's guarantee
//! that no switch of submodel, parameter update or clutch release steps the
//! force on the operator's hand, whatever the submodel renders.

use crate::signals::{Vec3, Wrench};

/// Moves the device wrench toward each tick's request by at most
/// `max_rate · dt` (force, N) per tick, along the straight line between
/// them, so a limited wrench stays inside any convex set (the device's force
/// ball) that holds both ends. Torque is bounded alike in N·m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceRateLimiter {
    max_step: Option<f64>,
    last: Wrench,
}

impl ForceRateLimiter {
    /// A limiter for `max_rate` N/s at period `dt` s (`None`: pass through).
    pub fn new(max_rate: Option<f64>, dt: f64) -> Self {
        ForceRateLimiter {
            max_step: max_rate.map(|r| r * dt),
            last: Wrench::ZERO,
        }
    }

    /// The wrench to send this tick for the `requested` one (finite, within
    /// the device's limits).
    pub fn limit(&mut self, requested: &Wrench) -> Wrench {
        let out = match self.max_step {
            None => *requested,
            Some(step) => Wrench {
                force: toward(self.last.force, requested.force, step),
                torque: toward(self.last.torque, requested.torque, step),
            },
        };
        self.last = out;
        out
    }

    /// Forgets the last wrench: the device was set to zero outside the
    /// limiter (a safe stop), so the next tick starts from zero.
    pub fn reset(&mut self) {
        self.last = Wrench::ZERO;
    }
}

fn toward(from: Vec3, to: Vec3, step: f64) -> Vec3 {
    let d = to - from;
    let n = d.norm();
    if n <= step {
        to
    } else {
        from + d * (step / n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn force(x: f64, y: f64, z: f64) -> Wrench {
        Wrench {
            force: Vec3::new(x, y, z),
            torque: Vec3::zeros(),
        }
    }

    #[test]
    fn a_step_becomes_a_ramp_of_the_declared_rate() {
        let mut l = ForceRateLimiter::new(Some(200.0), 1e-3);
        let target = force(0.0, 3.0, -4.0);
        let mut out = Vec::new();
        for _ in 0..30 {
            out.push(l.limit(&target));
        }
        assert!((out[0].force.norm() - 0.2).abs() < 1e-12);
        for w in out.windows(2) {
            assert!((w[1].force - w[0].force).norm() <= 0.2 + 1e-12);
        }
        assert_eq!(out[24].force, target.force, "5 N reached in 25 ticks");
    }

    #[test]
    fn unbounded_passes_through() {
        let mut l = ForceRateLimiter::new(None, 1e-3);
        assert_eq!(l.limit(&force(12.0, 0.0, 0.0)), force(12.0, 0.0, 0.0));
    }
}
