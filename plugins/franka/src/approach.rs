//! The moves the driver makes on its own: the approach from wherever the
//! arm is to the scenario's start before a run, and the rate limit on the
//! tracked target during it. Pure functions, so they are tested without a
//! robot.
//!
//! The approach is a minimum-jerk path (Flash & Hogan 1985),
//! `p(s) = p0 + (p1 − p0)(10 s³ − 15 s⁴ + 6 s⁵)`, `s = t / T`: zero speed
//! and acceleration at both ends, so the impedance law's torques start and
//! end without a step. Its peak speed is `1.875 d / T` and its peak
//! acceleration `5.774 d / T²`; `T` is the shortest that keeps both within
//! the declared limits.

use mmt_framework::signals::Vec3;

/// Peak speed of a minimum-jerk path per unit of `d / T`.
const PEAK_SPEED: f64 = 1.875;
/// Peak acceleration of a minimum-jerk path per unit of `d / T²` (10 / √3).
const PEAK_ACCELERATION: f64 = 5.773_502_691_896_258;

/// A minimum-jerk straight-line path between two object-centre positions,
/// world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinimumJerk {
    from: Vec3,
    to: Vec3,
    duration: f64,
}

impl MinimumJerk {
    /// The fastest path from `from` to `to` whose speed stays within
    /// `max_speed` (m/s) and acceleration within `max_acceleration` (m/s²),
    /// lasting at least `min_duration` (s).
    pub fn new(
        from: Vec3,
        to: Vec3,
        max_speed: f64,
        max_acceleration: f64,
        min_duration: f64,
    ) -> MinimumJerk {
        let d = (to - from).norm();
        let duration = (PEAK_SPEED * d / max_speed)
            .max((PEAK_ACCELERATION * d / max_acceleration).sqrt())
            .max(min_duration);
        MinimumJerk { from, to, duration }
    }

    /// How long the path takes, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Where the path is `t` seconds after it began (held at its ends).
    pub fn at(&self, t: f64) -> Vec3 {
        let s = (t / self.duration).clamp(0.0, 1.0);
        let blend = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
        self.from + (self.to - self.from) * blend
    }
}

/// Moves `current` towards `target` by at most `max_step` (m): the tracked
/// target's speed limit, so that a jump in the commanded target (a first
/// command away from the arm, a link that delivers late) becomes a bounded
/// motion instead of a torque step.
pub fn step_towards(current: &Vec3, target: &Vec3, max_step: f64) -> Vec3 {
    let gap = target - current;
    let d = gap.norm();
    if d <= max_step || !d.is_finite() {
        if d.is_finite() {
            *target
        } else {
            *current
        }
    } else {
        current + gap * (max_step / d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_path_starts_and_ends_at_rest_within_its_limits() {
        let from = Vec3::new(0.3, 0.0, 0.5);
        let to = Vec3::new(0.5, 0.1, 0.3);
        let path = MinimumJerk::new(from, to, 0.1, 0.5, 0.5);
        let d = (to - from).norm();
        assert!((path.duration() - 1.875 * d / 0.1).abs() < 1e-12);
        assert_eq!(path.at(0.0), from);
        assert!((path.at(path.duration()) - to).norm() < 1e-15);
        assert_eq!(path.at(path.duration() + 5.0), to);
        let dt = 1e-3;
        let (mut v_max, mut a_max, mut v_prev) = (0.0f64, 0.0f64, 0.0);
        let steps = (path.duration() / dt).ceil() as usize;
        for k in 1..=steps {
            let t = k as f64 * dt;
            let v = (path.at(t) - path.at(t - dt)).norm() / dt;
            v_max = v_max.max(v);
            if k > 1 {
                a_max = a_max.max((v - v_prev).abs() / dt);
            }
            v_prev = v;
        }
        assert!(v_max <= 0.1 + 1e-6 && v_max > 0.099, "{v_max}");
        assert!(a_max <= 0.5, "{a_max}");
        // At rest at both ends: the first and last millisecond move by
        // micrometres only.
        assert!((path.at(dt) - from).norm() < 1e-6);
        assert!((path.at(path.duration() - dt) - to).norm() < 1e-6);
    }

    #[test]
    fn a_short_path_is_bounded_by_acceleration_then_by_the_minimum() {
        let from = Vec3::zeros();
        let path = MinimumJerk::new(from, Vec3::new(0.2, 0.0, 0.0), 10.0, 0.5, 0.0);
        assert!((path.duration() - (5.773_502_691_896_258f64 * 0.2 / 0.5).sqrt()).abs() < 1e-12);
        let none = MinimumJerk::new(from, from, 0.1, 0.5, 0.5);
        assert_eq!(none.duration(), 0.5);
        assert_eq!(none.at(0.25), from);
    }

    #[test]
    fn the_target_moves_at_most_one_step_and_never_to_a_non_finite_point() {
        let here = Vec3::new(0.4, 0.0, 0.3);
        let far = Vec3::new(0.4, 0.0, 0.8);
        let next = step_towards(&here, &far, 0.001);
        assert!((next - Vec3::new(0.4, 0.0, 0.301)).norm() < 1e-12);
        let near = Vec3::new(0.4, 0.0, 0.3005);
        assert_eq!(step_towards(&here, &near, 0.001), near);
        let nan = Vec3::new(f64::NAN, 0.0, 0.3);
        assert_eq!(step_towards(&here, &nan, 0.001), here);
    }
}
