//! How the local model turns the selected submodel into the force on the
//! operator's hand (design §10, "transparency first").
//!
//! Two models, chosen per system in the environment file (`system.rendering`):
//!
//! - [`RenderModel::Direct`], the thesis's (§5.2.2, eq. 5.2-5.7): the
//!   submodel's own [`crate::plugin::Submodel::render`] of the master motion.
//! - [`RenderModel::Proxy`]: a local proxy of the grasped object, coupled to
//!   the virtual position through the remote robot's own Cartesian impedance
//!   ([`proxy`]), with the placement's constraints and friction acting on it
//!   ([`contact`]). What it renders is what the remote F/T sensor measures for
//!   the same commanded motion, `K (x_v − x) − D ẋ`.
//!
//! Whatever the model, the device force's rate of change is bounded
//! ([`ForceRateLimiter`]), so a switch of submodel or a clutch release never
//! steps the force on the hand.

pub mod contact;
pub mod proxy;
mod rate_limit;

pub use proxy::{Coupling, Proxy, ProxyLoad, ProxyStep};
pub use rate_limit::ForceRateLimiter;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

/// Where the proxy's coupling (the remote impedance K, D) comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum CouplingSource {
    /// The robot driver's own configuration (its
    /// [`crate::params::PluginConfig::impedance`]): one source of truth.
    #[default]
    FromRobot,
    /// Given here, for a rig whose robot driver declares no impedance.
    Given(Coupling),
}

/// The model that turns the selection into a rendered force.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum RenderModel {
    /// The submodel renders the master motion itself (eq. 5.2-5.7, the thesis).
    Direct,
    /// A proxy of the grasped object under the remote impedance (design §10).
    Proxy {
        /// Where K and D come from.
        #[serde(default)]
        coupling: CouplingSource,
    },
}

impl Default for RenderModel {
    fn default() -> Self {
        RenderModel::Proxy {
            coupling: CouplingSource::FromRobot,
        }
    }
}

/// The local site's rendering settings (`system.rendering`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Rendering {
    /// The rendering model.
    pub model: RenderModel,
    /// Largest rate of change of the device force, N/s (`None`: unbounded,
    /// as in the thesis). The default, 200 N/s, is 0.2 N per tick at 1 kHz:
    /// a 3.4 N weight returns within 17 ms of a clutch release, and a wall
    /// met at 0.5 m/s under K = 400 N/m still rises unhindered.
    #[serde(deserialize_with = "positive_rate")]
    pub max_force_rate: Option<f64>,
}

/// The default bound of the device force's rate, N/s.
pub const DEFAULT_MAX_FORCE_RATE: f64 = 200.0;

impl Default for Rendering {
    fn default() -> Self {
        Rendering {
            model: RenderModel::default(),
            max_force_rate: Some(DEFAULT_MAX_FORCE_RATE),
        }
    }
}

fn positive_rate<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    match Option::<f64>::deserialize(d)? {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(D::Error::custom(format!(
            "{v} is out of range: allowed (0, inf) N/s, or None for no bound"
        ))),
        other => Ok(other),
    }
}
