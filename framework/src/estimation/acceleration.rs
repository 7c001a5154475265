//! The acceleration estimate of Appendix A.1: neither the Franka nor the
//! omega.6 measures acceleration, so velocity is low-pass filtered (first
//! order, cut-off `f_c`) and then differentiated with the tick period.

use crate::signals::Vec3;

/// Low-pass-then-differentiate acceleration estimator (Appendix A.1).
#[derive(Clone, Debug)]
pub struct AccelerationEstimator {
    alpha: f64,
    dt: f64,
    filtered: Option<Vec3>,
    acceleration: Vec3,
}

impl AccelerationEstimator {
    /// An estimator for samples every `dt` seconds with cut-off `cutoff_hz`.
    /// The filter is `v_f ← v_f + α (v - v_f)`, `α = dt / (dt + 1 / (2π f_c))`.
    pub fn new(cutoff_hz: f64, dt: f64) -> Self {
        let tau = 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz);
        AccelerationEstimator {
            alpha: dt / (dt + tau),
            dt,
            filtered: None,
            acceleration: Vec3::zeros(),
        }
    }

    /// Feeds one velocity sample, m/s; returns the acceleration estimate, m/s².
    /// The first sample initialises the filter (estimate zero).
    pub fn update(&mut self, velocity: &Vec3) -> Vec3 {
        match self.filtered {
            None => {
                self.filtered = Some(*velocity);
                self.acceleration = Vec3::zeros();
            }
            Some(previous) => {
                let next = previous + (velocity - previous) * self.alpha;
                self.acceleration = (next - previous) / self.dt;
                self.filtered = Some(next);
            }
        }
        self.acceleration
    }

    /// The filtered velocity, m/s.
    pub fn filtered_velocity(&self) -> Vec3 {
        self.filtered.unwrap_or_else(Vec3::zeros)
    }

    /// Forgets the filter state.
    pub fn reset(&mut self) {
        self.filtered = None;
        self.acceleration = Vec3::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_acceleration_is_recovered_after_the_transient() {
        let dt = 0.001;
        let mut est = AccelerationEstimator::new(1.0, dt);
        let a = Vec3::new(0.5, -0.2, 0.1);
        let mut last = Vec3::zeros();
        for k in 0..10_000 {
            last = est.update(&(a * (k as f64 * dt)));
        }
        assert!((last - a).norm() < 1e-6, "{last:?}");
    }

    #[test]
    fn noise_is_attenuated() {
        let dt = 0.001;
        let mut est = AccelerationEstimator::new(1.0, dt);
        let mut worst: f64 = 0.0;
        for k in 0..5000 {
            // ±1 mm/s alternating noise on a still object.
            let v = Vec3::new(if k % 2 == 0 { 0.001 } else { -0.001 }, 0.0, 0.0);
            let acc = est.update(&v);
            if k > 10 {
                worst = worst.max(acc.x.abs());
            }
        }
        // Raw differentiation would give 2 m/s²; the filter must cut it by > 100.
        assert!(worst < 0.02, "{worst}");
    }
}
