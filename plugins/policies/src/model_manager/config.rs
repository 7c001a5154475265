//! The model manager's config: its switches and their ranges.

use mmt_framework::params::PluginConfig;
use serde::{Deserialize, Serialize};

/// Config of [`super::ModelManager`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct ModelManagerConfig {
    /// Switch at once from the map on re-entering an identified object (§5.3.5
    /// recall mode).
    ///
    /// Recall stored parameters on re-entry (§5.3.5); off, every entry is a detection.
    #[param(unit = "-", range = "true or false")]
    pub recall: bool,
    /// Update only once every parameter's variance shrank to this fraction of
    /// its peak (None: REE alone, the thesis).
    ///
    /// Send an update only once the data has informed every parameter: its
    /// variance shrunk to this fraction of its peak since the detection.
    /// `None`: REE alone decides (the thesis), so μ is "identified" while
    /// the object still sticks.
    #[param(unit = "-", range = "None or (0, 1)")]
    #[serde(deserialize_with = "crate::options::fraction_option")]
    pub excitation: Option<f64>,
    /// After an update, send a refined one when an estimate moves by more than
    /// this fraction (None: one update, the thesis).
    ///
    /// Keep estimating after the first update, and send (and store) a refined
    /// one whenever the windowed estimate of a parameter moves from the
    /// stored one by more than this fraction of it; on a revisit the stored
    /// values are refined too. `None`: one update per detection (the thesis).
    #[param(unit = "-", range = "None or (0, 1)")]
    #[serde(deserialize_with = "crate::options::fraction_option")]
    pub refine: Option<f64>,
    /// An estimate is also ready when every channel's RMS a-priori error over
    /// the REE window is at most this (None: REE alone, the thesis).
    ///
    /// An estimate is also ready when every channel's RMS a-priori error
    /// over the REE window is at most this, N (about the F/T sensor's noise
    /// and quantisation): it predicts the force as well as the sensor
    /// measures it. `None`: REE alone (the thesis), which noise meets or
    /// misses by chance.
    #[param(unit = "N", range = "None or (0, inf)")]
    #[serde(deserialize_with = "residual_option")]
    pub residual: Option<f64>,
    /// Render a map object's submodel as soon as the local detector finds
    /// the modelled object on it, without waiting for the remote detection
    /// (false: both sites agree first, the thesis).
    ///
    /// A first visit of an object the map holds is rendered from the local
    /// detection alone, with the submodel's initial parameters, placed from
    /// the map; the remote site's detection, when it comes, restarts the
    /// estimation as it always does. Under a delay d the first contact is
    /// then felt when the command that makes it is sent, not a round trip
    /// (2d) after the robot made it. `false`: the thesis's detection mode
    /// (§5.3.5), which waits for both detectors to agree.
    #[param(unit = "-", range = "true or false")]
    pub render_on_local_detection: bool,
}

impl Default for ModelManagerConfig {
    fn default() -> Self {
        ModelManagerConfig {
            recall: true,
            excitation: None,
            refine: None,
            residual: None,
            render_on_local_detection: false,
        }
    }
}

fn residual_option<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    use serde::de::Error as _;
    match Option::<f64>::deserialize(d)? {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(D::Error::custom(format!(
            "{v} is out of range: allowed (0, inf) N, or None"
        ))),
        other => Ok(other),
    }
}
