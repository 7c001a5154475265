//! One value of each parameter from the estimates of several channels.
//!
//! A submodel's channels estimate the same θ from different data (the
//! inertial submodel's x, y and z axes, Appendix B.1), and are not equally
//! informed: in free space the z axis sees `a − g ≈ 9.81 m/s²` all the time,
//! the lateral axes only the operator's strokes. Averaging them lets the
//! least informed channel pull the mass around; weighting each by the
//! inverse of its variance `P_ii` (the minimum-variance combination of
//! independent estimates) lets the informed channel speak.

use crate::plugin::MAX_PARAMETERS;

/// Accumulates channel estimates and yields their inverse-variance mean.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fusion {
    weighted: [f64; MAX_PARAMETERS],
    weights: [f64; MAX_PARAMETERS],
    plain: [f64; MAX_PARAMETERS],
    count: [usize; MAX_PARAMETERS],
    uninformed: [bool; MAX_PARAMETERS],
}

impl Fusion {
    /// An empty fusion.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one channel's `theta` with its `variance` per parameter. A
    /// variance that is NaN (an estimator without one), not positive or
    /// infinite makes that parameter fall back to the plain mean.
    pub fn add(&mut self, theta: &[f64], variance: &[f64]) {
        for (i, &t) in theta.iter().enumerate().take(MAX_PARAMETERS) {
            if !t.is_finite() {
                continue;
            }
            self.plain[i] += t;
            self.count[i] += 1;
            match variance.get(i) {
                Some(&v) if v.is_finite() && v > 0.0 => {
                    self.weighted[i] += t / v;
                    self.weights[i] += 1.0 / v;
                }
                _ => self.uninformed[i] = true,
            }
        }
    }

    /// The fused θ (0 for a parameter no channel gave a finite value of).
    pub fn theta(&self) -> [f64; MAX_PARAMETERS] {
        let mut out = [0.0; MAX_PARAMETERS];
        for (i, o) in out.iter_mut().enumerate() {
            *o = if !self.uninformed[i] && self.weights[i] > 0.0 {
                self.weighted[i] / self.weights[i]
            } else if self.count[i] > 0 {
                self.plain[i] / self.count[i] as f64
            } else {
                0.0
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_informed_channel_dominates() {
        let mut f = Fusion::new();
        f.add(&[-1.27], &[10.0]);
        f.add(&[0.9], &[10.0]);
        f.add(&[0.35], &[1e-4]);
        assert!((f.theta()[0] - 0.35).abs() < 1e-3, "{:?}", f.theta());
    }

    #[test]
    fn without_variances_it_is_the_mean() {
        let mut f = Fusion::new();
        f.add(&[1.0, 2.0], &[f64::NAN, f64::NAN]);
        f.add(&[3.0, 4.0], &[f64::NAN, f64::NAN]);
        assert_eq!(&f.theta()[..2], &[2.0, 3.0]);
    }
}
