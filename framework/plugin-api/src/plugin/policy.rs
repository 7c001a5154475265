//! The switching-policy family: what the local model renders (§5.2.4, §5.3.5).

use super::{Detection, SubmodelId, MAX_PARAMETERS};
use crate::geometry::Placement;

/// How a selection came about (§5.3.5 modes, and the REE selection of §5.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchMode {
    /// Detections agree with the map; initial parameters are sent.
    Detection,
    /// An estimate satisfied REE; estimated parameters are sent and stored.
    Update,
    /// The virtual position touched an object with stored parameters.
    Recall,
    /// The reactive system's REE selector chose the submodel (§5.2.4).
    Estimation,
}

/// An estimator's latest report for one submodel channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateReport {
    /// Submodel estimated.
    pub submodel: SubmodelId,
    /// Channel index within the submodel.
    pub channel: u8,
    /// θ_k (first `parameters` entries meaningful).
    pub theta: [f64; MAX_PARAMETERS],
    /// Number of parameters.
    pub parameters: u8,
    /// A-priori estimation error e, N.
    pub error: f64,
    /// Variance `P_ii` of each parameter ([`super::Estimator::variance`];
    /// NaN where the estimator keeps none).
    pub variance: [f64; MAX_PARAMETERS],
    /// The regression row this tick's update used (φ_k, y_k; y NaN when the
    /// row carried nothing): with it a policy scores the measurement under
    /// parameters other than the estimator's, e^θ = y − φᵀθ (the
    /// multiple-model policy's held estimates).
    pub regression: super::Regression,
}

/// What a policy is built with besides its config.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyArgs {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// The map of the environment as the run begins: the world's, or the
    /// prior of a learned map (empty when it starts from nothing).
    pub map: Vec<super::MapObject>,
    /// Every object id the map can hold is below this: `map.len()`, plus
    /// [`super::MAX_LEARNED_OBJECTS`] when the map is learned. A policy that
    /// keeps state per object sizes it by this at configuration.
    pub map_capacity: usize,
    /// Initial parameters θ₀ of each submodel (§5.3.5: μ = 0.4).
    pub initial: Vec<Vec<f64>>,
    /// Channels of each submodel.
    pub channels: Vec<usize>,
    /// Name of each channel of each submodel ([`super::Submodel::channels`]):
    /// the axis of the wrench it models, in the submodel's frame ("x", "z").
    pub channel_names: Vec<Vec<&'static str>>,
    /// Parameter names of each submodel (shared names, like `m`, are handed
    /// over on a switch, §5.3.6).
    pub parameters: Vec<Vec<&'static str>>,
    /// Physical range `[min, max]` of each submodel's parameters
    /// ([`super::ParameterSpec`]): a policy renders and stores nothing outside.
    pub ranges: Vec<Vec<(f64, f64)>>,
    /// The free-space submodel.
    pub free_submodel: SubmodelId,
    /// REE window N, samples, and threshold (§5.2.4).
    pub ree_window: usize,
    /// REE threshold as a fraction.
    pub ree_threshold: f64,
    /// How many detectors watch the local and the remote site.
    pub detectors: (usize, usize),
}

/// What a policy sees in one tick.
#[derive(Clone, Copy, Debug)]
pub struct PolicyInput<'a> {
    /// Local time, s.
    pub t: f64,
    /// Detections made this tick on the local site.
    pub local: &'a [Detection],
    /// Detections that arrived from the remote site this tick.
    pub remote: &'a [Detection],
    /// Estimate reports that arrived from the remote site this tick.
    pub estimates: &'a [EstimateReport],
    /// Virtual position of the object, m.
    pub position: crate::signals::Vec3,
    /// The robot's measured position (object centre, world frame, m) in the
    /// newest remote report received: where the sample of the newest
    /// estimates was taken, one link delay ago. `None` before any report.
    pub robot: Option<crate::signals::Vec3>,
    /// The map as the local site knows it this tick: [`PolicyArgs::map`],
    /// or a learned map's objects as the remote site's reports delivered
    /// them. A selection is placed on the geometry of this map's object.
    pub map: &'a [super::MapObject],
}

/// The local model's submodel, parameters and placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selection {
    /// Selected submodel.
    pub submodel: SubmodelId,
    /// Parameters to render with.
    pub theta: [f64; MAX_PARAMETERS],
    /// Where it is placed.
    pub placement: Placement,
    /// Why it was selected.
    pub mode: SwitchMode,
}

/// Most submodels whose probability a tick records ([`SwitchingPolicy::belief`]).
pub const MAX_BELIEF: usize = 8;

/// A policy's probability of each submodel after one tick, as the record
/// keeps it: the first [`MAX_BELIEF`] of [`SwitchingPolicy::belief`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Belief {
    len: u8,
    p: [f32; MAX_BELIEF],
}

impl Belief {
    /// The belief `p` (by submodel index), cut at [`MAX_BELIEF`].
    pub fn of(p: &[f64]) -> Belief {
        let mut b = Belief::default();
        for (slot, v) in b.p.iter_mut().zip(p) {
            *slot = *v as f32;
            b.len += 1;
        }
        b
    }

    /// Each submodel's probability; empty when the policy keeps none.
    pub fn probabilities(&self) -> &[f32] {
        &self.p[..self.len as usize]
    }
}

/// A switching policy.
pub trait SwitchingPolicy: Send {
    /// Decides this tick; returns a new selection when the local model must
    /// switch or update. Must not allocate.
    fn decide(&mut self, input: &PolicyInput<'_>) -> Option<Selection>;

    /// The probability of each submodel (by index) after the last
    /// [`Self::decide`], for the record and the timeline figure; empty for
    /// a policy that keeps none (the thesis's). The first [`MAX_BELIEF`]
    /// are recorded. Must not allocate.
    fn belief(&self) -> &[f64] {
        &[]
    }
}
