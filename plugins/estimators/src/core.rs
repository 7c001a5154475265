//! The RLS recursion shared by the estimators, on fixed-size storage so that
//! an update never allocates.

// Index loops mirror the matrix algebra of the recursion one to one.
#![allow(clippy::needless_range_loop)]

use mmt_framework::plugin::MAX_PARAMETERS;

const N: usize = MAX_PARAMETERS;

/// Largest covariance entry kept, far above any that carries information
/// (P grows ×2.7 a second without excitation at λ = 0.999 and would reach
/// f64's range after 12 minutes); past it P is scaled back.
const MAX_COVARIANCE: f64 = 1e100;

/// Recursive least squares with forgetting factor λ (§5.2.3):
///
/// ```text
/// e = y - φᵀ θ_{k-1}                   (a-priori error)
/// κ = P φ / (λ + φᵀ P φ)
/// θ_k = θ_{k-1} + κ e
/// P_k = (P - κ φᵀ P) / λ
/// ```
#[derive(Clone, Debug)]
pub struct RlsCore {
    n: usize,
    lambda: f64,
    initial_covariance: f64,
    theta: [f64; N],
    p: [[f64; N]; N],
}

impl RlsCore {
    /// An estimator of `n <= MAX_PARAMETERS` parameters, forgetting factor
    /// `lambda` and initial covariance `initial_covariance · I`, from θ = 0.
    pub fn new(n: usize, lambda: f64, initial_covariance: f64) -> Result<Self, String> {
        if n == 0 || n > N {
            return Err(format!(
                "RLS supports 1 to {N} parameters, {n} were asked for"
            ));
        }
        let mut core = RlsCore {
            n,
            lambda,
            initial_covariance,
            theta: [0.0; N],
            p: [[0.0; N]; N],
        };
        core.reset(&[0.0; N][..n]);
        Ok(core)
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: an estimator has at least one parameter.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Restarts from `theta0` with `P = initial_covariance · I`.
    pub fn reset(&mut self, theta0: &[f64]) {
        self.theta = [0.0; N];
        for (t, v) in self.theta.iter_mut().zip(theta0).take(self.n) {
            *t = *v;
        }
        self.p = [[0.0; N]; N];
        for i in 0..self.n {
            self.p[i][i] = self.initial_covariance;
        }
    }

    /// One update; returns the a-priori error.
    pub fn update(&mut self, phi: &[f64], y: f64) -> f64 {
        let n = self.n;
        let mut x = [0.0; N];
        x[..n].copy_from_slice(&phi[..n]);
        let prediction: f64 = (0..n).map(|i| x[i] * self.theta[i]).sum();
        let e = y - prediction;
        if !e.is_finite() || x.iter().any(|v| !v.is_finite()) {
            // A non-finite sample carries no information; keep the estimate.
            return e;
        }
        let theta_before = self.theta;
        let mut px = [0.0; N];
        for (i, pxi) in px.iter_mut().enumerate().take(n) {
            *pxi = (0..n).map(|j| self.p[i][j] * x[j]).sum();
        }
        let denom = self.lambda + (0..n).map(|i| x[i] * px[i]).sum::<f64>();
        let mut kappa = [0.0; N];
        for i in 0..n {
            kappa[i] = px[i] / denom;
            self.theta[i] += kappa[i] * e;
        }
        // P φ is the transpose of φᵀ P because P is symmetric; the update is
        // written symmetrically so that P stays symmetric in floating point.
        for i in 0..n {
            for j in 0..n {
                self.p[i][j] = (self.p[i][j] - kappa[i] * px[j]) / self.lambda;
            }
        }
        for i in 0..n {
            for j in 0..i {
                let m = 0.5 * (self.p[i][j] + self.p[j][i]);
                self.p[i][j] = m;
                self.p[j][i] = m;
            }
        }
        self.keep_healthy(&theta_before);
        e
    }

    /// After a long excitation gap P is astronomically large and the
    /// update's cancellation can leave it indefinite (a negative or zero
    /// variance, which freezes or inverts a parameter), or overflow it. Such
    /// an update is undone and the covariance restarts at P₀ (θ kept); a
    /// covariance past [`MAX_COVARIANCE`] is scaled back. Neither happens
    /// while P carries information.
    fn keep_healthy(&mut self, theta_before: &[f64; N]) {
        let n = self.n;
        let broken = self.theta[..n].iter().any(|t| !t.is_finite())
            || (0..n).any(|i| self.p[i][i] <= 0.0 || !self.p[i][i].is_finite())
            || (0..n).any(|i| (0..n).any(|j| !self.p[i][j].is_finite()));
        if broken {
            self.theta = *theta_before;
            self.p = [[0.0; N]; N];
            for i in 0..n {
                self.p[i][i] = self.initial_covariance;
            }
            return;
        }
        let largest = (0..n).map(|i| self.p[i][i]).fold(0.0, f64::max);
        if largest > MAX_COVARIANCE {
            self.scale_covariance(MAX_COVARIANCE / largest);
        }
    }

    /// θ_k.
    pub fn theta(&self) -> &[f64] {
        &self.theta[..self.n]
    }

    /// The variance P_ii of parameter `i` (NaN past θ's length).
    pub fn variance(&self, i: usize) -> f64 {
        if i < self.n {
            self.p[i][i]
        } else {
            f64::NAN
        }
    }

    /// Trace of P.
    pub fn trace(&self) -> f64 {
        (0..self.n).map(|i| self.p[i][i]).sum()
    }

    /// Scales P by `factor` (used to bound the covariance).
    pub fn scale_covariance(&mut self, factor: f64) {
        for row in self.p.iter_mut().take(self.n) {
            for v in row.iter_mut().take(self.n) {
                *v *= factor;
            }
        }
    }

    /// Element (i, j) of P.
    pub fn covariance(&self, i: usize, j: usize) -> f64 {
        self.p[i][j]
    }
}
