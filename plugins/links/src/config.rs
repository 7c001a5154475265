//! The delay link's configuration: the impairment of both directions.

use mmt_framework::plugin::Impairment;
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`DelayLink`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct DelayLinkConfig {
    /// one-way delay in each direction.
    ///
    /// One-way delay, s (the thesis ran at 0).
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::non_negative")]
    pub one_way_s: f64,
    /// Uniform extra delay in [0, jitter_s].
    ///
    /// Extra delay drawn uniformly from [0, jitter_s], s.
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::non_negative")]
    pub jitter_s: f64,
    /// Probability that a message is lost.
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::probability")]
    pub loss: f64,
}

impl Default for DelayLinkConfig {
    fn default() -> Self {
        DelayLinkConfig {
            one_way_s: 0.0,
            jitter_s: 0.0,
            loss: 0.0,
        }
    }
}

impl DelayLinkConfig {
    /// One direction's impairment, seeded with `seed`.
    pub fn impairment(&self, seed: u64) -> Impairment {
        Impairment::new(self.one_way_s, self.jitter_s, self.loss, seed)
    }
}
