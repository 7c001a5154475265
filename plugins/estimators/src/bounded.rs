//! RLS with forgetting and a bound on the covariance.
//!
//! With forgetting and no excitation (the object held still, φ ≈ 0), RLS
//! divides P by λ every tick: P grows as λ⁻ᵏ (×2.7 per second at λ = 0.999,
//! 1 kHz) and the next excitation makes θ jump — covariance wind-up. Bounding
//! trace(P) (Salgado, Goodwin & Middleton 1988, "modified least squares with
//! bounded covariance") keeps the gain finite; while the bound is not reached
//! the estimator is exactly [`crate::Rls`].

use crate::core::RlsCore;
use mmt_framework::plugin::{Estimator, EstimatorArgs};
use mmt_framework::registry::{Configure, EstimatorFamily};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`BoundedRls`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct BoundedRlsConfig {
    /// Forgetting factor λ (§5.2.3).
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::forgetting_factor")]
    pub lambda: f64,
    /// Initial covariance P0 = p0 I.
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::positive")]
    pub initial_covariance: f64,
    /// Bound on trace(P) against wind-up without excitation.
    ///
    /// Upper bound of trace(P), > 0.
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::positive")]
    pub max_trace: f64,
}

impl Default for BoundedRlsConfig {
    fn default() -> Self {
        BoundedRlsConfig {
            lambda: 0.999,
            initial_covariance: 1000.0,
            max_trace: 1.0e4,
        }
    }
}

/// RLS with forgetting whose covariance trace is bounded.
#[derive(Clone, Debug)]
pub struct BoundedRls {
    core: RlsCore,
    max_trace: f64,
}

impl Configure<EstimatorFamily> for BoundedRls {
    type Config = BoundedRlsConfig;
    fn configure(config: BoundedRlsConfig, args: &EstimatorArgs) -> Result<Self, String> {
        Ok(BoundedRls {
            core: RlsCore::new(args.parameters, config.lambda, config.initial_covariance)?,
            max_trace: config.max_trace,
        })
    }
}

impl Estimator for BoundedRls {
    fn reset(&mut self, theta0: &[f64]) {
        self.core.reset(theta0);
    }
    fn update(&mut self, phi: &[f64], y: f64) -> f64 {
        let e = self.core.update(phi, y);
        let trace = self.core.trace();
        if trace > self.max_trace {
            self.core.scale_covariance(self.max_trace / trace);
        }
        e
    }
    fn theta(&self) -> &[f64] {
        self.core.theta()
    }
    fn covariance_trace(&self) -> f64 {
        self.core.trace()
    }
    fn variance(&self, i: usize) -> f64 {
        self.core.variance(i)
    }
}

mmt_framework::register_plugin!(
    EstimatorFamily,
    "rls_bounded",
    BoundedRls,
    "RLS with forgetting and a bounded covariance trace, no wind-up without excitation"
);
