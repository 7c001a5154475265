//! The delay link's configuration: the impairment of both directions.

use mmt_framework::config::{check, ParamDoc, PluginConfig};
use mmt_framework::plugin::Impairment;
use serde::{Deserialize, Serialize};

/// Config of [`DelayLink`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DelayLinkConfig {
    /// One-way delay, s (the thesis ran at 0).
    #[serde(deserialize_with = "check::non_negative")]
    pub one_way_s: f64,
    /// Extra delay drawn uniformly from [0, jitter_s], s.
    #[serde(deserialize_with = "check::non_negative")]
    pub jitter_s: f64,
    /// Probability that a message is lost, [0, 1).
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

impl PluginConfig for DelayLinkConfig {
    const PARAMS: &'static [ParamDoc] = &[
        ParamDoc {
            name: "one_way_s",
            unit: "s",
            range: "[0, inf)",
            doc: "one-way delay in each direction",
        },
        ParamDoc {
            name: "jitter_s",
            unit: "s",
            range: "[0, inf)",
            doc: "uniform extra delay in [0, jitter_s]",
        },
        ParamDoc {
            name: "loss",
            unit: "-",
            range: "[0, 1)",
            doc: "probability that a message is lost",
        },
    ];
}

impl DelayLinkConfig {
    /// One direction's impairment, seeded with `seed`.
    pub fn impairment(&self, seed: u64) -> Impairment {
        Impairment::new(self.one_way_s, self.jitter_s, self.loss, seed)
    }
}
