//! The thesis's estimator: RLS with exponential forgetting (§5.2.3).

use crate::core::RlsCore;
use mmt_framework::plugin::{Estimator, EstimatorArgs};
use mmt_framework::registry::{Configure, EstimatorFamily};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`Rls`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct RlsConfig {
    /// Forgetting factor λ (§5.2.3, §6.4.1).
    ///
    /// Forgetting factor λ ∈ (0, 1]; the thesis uses 0.999 at 1 kHz (§6.4.1).
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::forgetting_factor")]
    pub lambda: f64,
    /// Initial covariance P0 = p0 I.
    ///
    /// Initial covariance P₀ = p₀ I, > 0; large means "θ₀ is a guess".
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::positive")]
    pub initial_covariance: f64,
}

impl Default for RlsConfig {
    fn default() -> Self {
        RlsConfig {
            lambda: 0.999,
            initial_covariance: 1000.0,
        }
    }
}

/// RLS with forgetting (§5.2.3).
#[derive(Clone, Debug)]
pub struct Rls {
    core: RlsCore,
}

impl Configure<EstimatorFamily> for Rls {
    type Config = RlsConfig;
    fn configure(config: RlsConfig, args: &EstimatorArgs) -> Result<Self, String> {
        Ok(Rls {
            core: RlsCore::new(args.parameters, config.lambda, config.initial_covariance)?,
        })
    }
}

impl Estimator for Rls {
    fn reset(&mut self, theta0: &[f64]) {
        self.core.reset(theta0);
    }
    fn update(&mut self, phi: &[f64], y: f64) -> f64 {
        self.core.update(phi, y)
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
    "rls",
    Rls,
    "recursive least squares with exponential forgetting (§5.2.3)"
);
