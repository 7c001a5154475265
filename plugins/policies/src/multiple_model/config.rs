//! The multiple-model policy's config: its noise model, prior and hysteresis.

use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`super::MultipleModel`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct MultipleModelConfig {
    /// σ of a channel's residual under the right submodel: the F/T sensor's
    /// noise and what the submodel's equation leaves out.
    ///
    /// Standard deviation σ of the force residual y − φᵀθ of the submodel in
    /// effect (the Gaussian likelihood's), N: the F/T sensor's noise (the
    /// simulated Mini40 declares 0.02-0.04 N) widened by what the
    /// submodel's equation leaves out.
    #[param(unit = "N")]
    #[serde(deserialize_with = "check::positive")]
    pub residual_noise: f64,
    /// Probability that a residual is an outlier (a stick-slip reversal,
    /// an impact) rather than Gaussian.
    ///
    /// Probability ε that a channel's residual is an outlier, uniform over
    /// ±`constraint_spread`, rather than Gaussian: one tick's spike costs a
    /// bounded amount.
    #[param(unit = "-", range = "(0, 1)")]
    #[serde(deserialize_with = "check::fraction_open")]
    pub outlier_probability: f64,
    /// Half-width of the force a constraint may carry along an axis the
    /// submodel does not model (a table's normal, a cavity's walls).
    ///
    /// Half-width of the uniform density of a constraint force along an
    /// axis the submodel does not model (a surface's normal, a cavity's
    /// walls), N: what the submodel pays for explaining that axis by a
    /// constraint rather than by its equation.
    #[param(unit = "N")]
    #[serde(deserialize_with = "check::positive")]
    pub constraint_spread: f64,
    /// Probability that an axis a submodel does not model carries a
    /// constraint force rather than moving freely.
    ///
    /// Probability q that an axis of the wrench a submodel does not model
    /// (a surface's normal, a cavity's walls) carries a constraint force,
    /// uniform over ±`constraint_spread` and costing a second such density
    /// as a force the submodel does not predict, rather than none, when it
    /// moves as free space says: a cavity whose walls are untouched scores
    /// as free space does on them.
    #[param(unit = "-", range = "(0, 1)")]
    #[serde(deserialize_with = "check::fraction_open")]
    pub constraint_probability: f64,
    /// Expected regime changes per second (the Markov prior's hazard).
    ///
    /// Expected changes of regime per second: the Markov transition prior
    /// between submodels, the probability per tick of a switch being this
    /// over the tick rate, 1/s.
    #[param(unit = "1/s")]
    #[serde(deserialize_with = "check::positive")]
    pub switch_rate: f64,
    /// Probability another submodel must reach before it is selected.
    ///
    /// Hysteresis: the probability another submodel must reach before it
    /// replaces the one selected.
    #[param(unit = "-", range = "(0, 1)")]
    #[serde(deserialize_with = "check::fraction_open")]
    pub select_probability: f64,
    /// How long a submodel must stay past `select_probability` before it is
    /// selected.
    ///
    /// Hysteresis in time: how long another submodel must stay past
    /// `select_probability` before it is selected, s (an impact's
    /// one-tick spike does not switch).
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::non_negative")]
    pub dwell: f64,
    /// Occam penalty per parameter per tick.
    ///
    /// Occam penalty per parameter and tick, nats: when the evidence does
    /// not separate two submodels the one with fewer parameters is the more
    /// probable (free space rather than a surface whose μ nothing excites).
    #[param(unit = "nats")]
    #[serde(deserialize_with = "check::non_negative")]
    pub complexity_penalty: f64,
    /// Resend the selection when a parameter moves by more than this
    /// fraction (None: parameters only at a switch).
    ///
    /// Once selected, send refined parameters when the windowed estimate of
    /// one moves by more than this fraction of what was sent (at most every
    /// 250 ms). `None`: parameters are sent only with a switch.
    #[param(unit = "-", range = "None or (0, 1)")]
    #[serde(deserialize_with = "crate::options::fraction_option")]
    pub refine: Option<f64>,
    /// The map as a prior: log-likelihood added per tick to the submodel the
    /// local transition detector puts the object in (None: no map).
    ///
    /// The map as a prior: nats added per tick to the log-likelihood of the
    /// submodel the local transition detector over the map last put the
    /// object in, and the selection placed on that object (a cavity's
    /// walls rendered). `None`: the map is not used and a selection is
    /// placed at the virtual position, unbounded.
    #[param(unit = "nats", range = "None or [0, inf)")]
    #[serde(deserialize_with = "crate::options::weight_option")]
    pub map_prior: Option<f64>,
    /// The remote force state as evidence: log-likelihood added per tick to
    /// the submodel of the last remote detection (None: not used).
    ///
    /// The remote force state as evidence: nats added per tick to the
    /// log-likelihood of the submodel the remote transition detector (contact
    /// made or lost, walls touched) last detected. `None`: not used.
    #[param(unit = "nats", range = "None or [0, inf)")]
    #[serde(deserialize_with = "crate::options::weight_option")]
    pub remote_evidence: Option<f64>,
    /// Zone memory: log-likelihood added per tick to a submodel while the
    /// object is near where it was felt (None: no memory).
    ///
    /// Zone memory, learned from touch: nats added per tick to the
    /// log-likelihood of each submodel while the robot is near (within
    /// `memory_radius`, `memory_depth` below) where the wrench put it, while
    /// selected, ahead of every other submodel by more than this weight. It carries a zone through what the wrench
    /// cannot tell (a cavity's floor reads as a table, its inside as free
    /// space) and recalls a zone on re-entry. `None`: no memory.
    #[param(unit = "nats", range = "None or [0, inf)")]
    #[serde(deserialize_with = "crate::options::weight_option")]
    pub zone_memory: Option<f64>,
    /// How far across and above where a submodel was felt its zone is
    /// remembered.
    ///
    /// Reach of the zone memory across and above, m: a position within this
    /// distance (per world axis) of the box of positions where a submodel
    /// was felt is in its zone.
    #[param(unit = "m")]
    #[serde(deserialize_with = "check::positive")]
    pub memory_radius: f64,
    /// How far below where a submodel was felt its zone is remembered.
    ///
    /// Reach of the zone memory below the box, m (at least `memory_radius`):
    /// a pocket's walls are felt part-way down and its floor lies below
    /// them, while nothing lies below a surface the object rested on.
    #[param(unit = "m")]
    #[serde(deserialize_with = "check::positive")]
    pub memory_depth: f64,
}

impl Default for MultipleModelConfig {
    fn default() -> Self {
        MultipleModelConfig {
            residual_noise: 0.1,
            outlier_probability: 0.01,
            constraint_spread: 20.0,
            constraint_probability: 0.5,
            switch_rate: 0.5,
            select_probability: 0.95,
            dwell: 0.2,
            complexity_penalty: 0.01,
            refine: Some(0.05),
            map_prior: None,
            remote_evidence: None,
            zone_memory: None,
            memory_radius: 0.01,
            memory_depth: 0.03,
        }
    }
}
