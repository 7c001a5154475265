//! The estimator family: online linear-in-parameters estimation (§5.2.3).

/// What an estimator is built with besides its own config.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorArgs {
    /// Length of θ, at most [`super::MAX_PARAMETERS`].
    pub parameters: usize,
    /// Tick rate, Hz.
    pub rate_hz: f64,
}

/// An online estimator of θ in `y = φᵀ θ`.
pub trait Estimator: Send {
    /// Restarts the estimation from `theta0` (the hand-over of shared
    /// parameters on a switch, §5.3.6, uses this) with the initial covariance.
    fn reset(&mut self, theta0: &[f64]);
    /// One update with regressor `phi` and output `y`; returns the a-priori
    /// error `e = y - φᵀ θ_{k-1}`. Must not allocate.
    fn update(&mut self, phi: &[f64], y: f64) -> f64;
    /// The current estimate θ_k.
    fn theta(&self) -> &[f64];
    /// Trace of the covariance P (a wind-up indicator), or NaN if the
    /// estimator has none.
    fn covariance_trace(&self) -> f64;
    /// The variance `P_ii` of parameter `i` (its uncertainty, up to the noise
    /// scale), or NaN if the estimator keeps none. Policies weigh channels by
    /// it and tell an excited parameter from one the data has not touched.
    fn variance(&self, i: usize) -> f64 {
        let _ = i;
        f64::NAN
    }
}
