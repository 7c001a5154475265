//! The physical ranges the submodels declare for their parameters
//! ([`mmt_framework::plugin::ParameterSpec`]): a policy renders and stores
//! nothing outside them.

use mmt_framework::plugin::MAX_PARAMETERS;

/// Each submodel's `[min, max]` per parameter, from the policy's args.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bounds {
    ranges: Vec<Vec<(f64, f64)>>,
}

impl Bounds {
    /// Bounds of submodels with these ranges.
    pub fn new(ranges: &[Vec<(f64, f64)>]) -> Self {
        Bounds {
            ranges: ranges.to_vec(),
        }
    }

    fn of(&self, s: u16) -> &[(f64, f64)] {
        self.ranges.get(s as usize).map_or(&[], Vec::as_slice)
    }

    /// True when every parameter of submodel `s` in `theta` is finite and
    /// within its range: an estimate a system may select.
    pub fn contains(&self, s: u16, theta: &[f64; MAX_PARAMETERS]) -> bool {
        self.of(s)
            .iter()
            .zip(theta)
            .all(|((lo, hi), v)| v.is_finite() && *v >= *lo && *v <= *hi)
    }

    /// True when `v` is finite and within the range of parameter `i` of `s`.
    pub fn admits(&self, s: u16, i: usize, v: f64) -> bool {
        self.of(s)
            .get(i)
            .is_some_and(|(lo, hi)| v.is_finite() && v >= *lo && v <= *hi)
    }

    /// `theta` with each parameter of submodel `s` brought into its range (a
    /// NaN becomes the bound nearest zero).
    pub fn clamp(&self, s: u16, mut theta: [f64; MAX_PARAMETERS]) -> [f64; MAX_PARAMETERS] {
        for ((lo, hi), v) in self.of(s).iter().zip(theta.iter_mut()) {
            *v = if v.is_nan() {
                0.0f64.clamp(*lo, *hi)
            } else {
                v.clamp(*lo, *hi)
            };
        }
        theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_and_nan_estimates_are_caught_and_clamped() {
        let b = Bounds::new(&[vec![(0.0, f64::INFINITY), (0.0, 2.0)]]);
        assert!(b.contains(0, &[0.35, 0.23, 0.0, 0.0]));
        assert!(!b.contains(0, &[-0.37, 0.23, 0.0, 0.0]));
        assert!(!b.contains(0, &[0.35, -155.0, 0.0, 0.0]));
        assert!(!b.contains(0, &[0.35, f64::NAN, 0.0, 0.0]));
        assert_eq!(b.clamp(0, [-0.37, 16.0, 9.0, 9.0]), [0.0, 2.0, 9.0, 9.0]);
        assert_eq!(b.clamp(0, [f64::NAN, f64::NAN, 0.0, 0.0])[..2], [0.0, 0.0]);
    }
}
