//! `multiple_model`, a switching policy that needs no map: every
//! submodel's estimator runs (gating `All`) and each tick scores the
//! measured wrench under every submodel, as the mode probabilities of an
//! interacting multiple-model filter (Blom & Bar-Shalom 1988):
//!
//! - **likelihood**: each channel's residual y − φᵀθ̂ (the regression row
//!   the remote estimator used, [`EstimateReport::regression`]) is Gaussian
//!   with σ = `residual_noise`, mixed with an outlier density (probability
//!   `outlier_probability`, uniform over the constraint spread) so that a
//!   stick-slip reversal or an impact costs a bounded amount; an axis of
//!   the wrench a submodel does not model (a surface's normal, a cavity's
//!   walls) is free, scored as free space scores it, or, with probability
//!   `constraint_probability`, holds a constraint force uniform over
//!   ±`constraint_spread`; each parameter costs
//!   `complexity_penalty` (an Occam prior: the simpler submodel wins when
//!   the data do not separate them);
//! - **held estimates θ̂**: the interaction step. Every estimator adapts,
//!   so its own a-priori error hides a wrong equation within a second (the
//!   free-space mass grows to carry a table's normal force). The policy
//!   scores each submodel under parameters it holds instead: the selected
//!   submodel's follow its estimator; the others keep what they had, with
//!   the parameters they share by name (the mass) handed over from the
//!   selected one, as IMM mixes each filter's state from the most probable;
//! - **prior**: a Markov chain with `switch_rate` regime changes per
//!   second; a submodel whose estimate is outside its declared physical
//!   range is ineligible;
//! - **hysteresis**: another submodel is selected once its probability
//!   passes `select_probability`.
//!
//! Zone memory (`zone_memory`, learned from touch, no map): where the
//! wrench puts the selected submodel ahead of every other by more than the
//! memory's weight, that submodel is weighed while the robot is within
//! `memory_radius` of there across and above, `memory_depth` below
//! ([`ZoneMemory`]). It carries a cavity through what the
//! wrench cannot tell (its floor reads as a table, its inside as free
//! space) and recalls a zone on re-entry.
//!
//! Optional evidence, a log-likelihood weight per tick for the submodel a
//! detector last put the object in: the local transition detector over a
//! map (`map_prior`; the selection is then placed on the detected object,
//! so a cavity renders its walls) and the remote transition detector's
//! force state (`remote_evidence`). Evidence of the wrench that outweighs
//! it still wins: a map that is wrong is overruled.

mod config;
mod likelihood;
mod memory;
mod posterior;

pub use config::MultipleModelConfig;
pub use memory::ZoneMemory;
pub use posterior::Posterior;

use crate::tracker::EstimateTracker;
use mmt_framework::geometry::{Geometry, Placement};
use mmt_framework::plugin::{
    Detection, MapObject, ObjectId, PolicyArgs, PolicyInput, Selection, SubmodelId, SwitchMode,
    SwitchingPolicy, MAX_PARAMETERS,
};
use mmt_framework::registry::{Configure, PolicyFamily};
use std::f64::consts::TAU;

/// Force axes of a wrench every submodel accounts for.
const AXES: usize = 3;
/// Shortest time between two refinements sent, s.
const REFINE_PERIOD: f64 = 0.25;

/// The multiple-model policy.
pub struct MultipleModel {
    c: MultipleModelConfig,
    posterior: Posterior,
    /// This tick's log-likelihood of each submodel, and how many of its
    /// channels reported.
    log_likelihood: Vec<f64>,
    reported: Vec<usize>,
    /// Per submodel, how many of this tick's informative rows fell on each
    /// of free space's axes.
    covered: Vec<[usize; AXES]>,
    /// Free space's score of each of its axes this tick, summed, and how
    /// many rows: an axis another submodel leaves to a constraint is scored
    /// as free space's when no constraint acts on it.
    free_score: [f64; AXES],
    free_rows: [usize; AXES],
    /// The free-space axis each channel of each submodel models, by name.
    axis_of: Vec<Vec<Option<usize>>>,
    /// θ̂: the parameters each submodel is scored under.
    held: Vec<[f64; MAX_PARAMETERS]>,
    /// Whether each θ̂ has followed an estimate that predicted the force;
    /// until then it follows the estimator whatever its residual.
    identified: Vec<bool>,
    parameters: Vec<Vec<&'static str>>,
    channels: Vec<usize>,
    tracker: EstimateTracker,
    bounds: crate::Bounds,
    free: SubmodelId,
    map: Vec<MapObject>,
    memory: ZoneMemory,
    /// True when the map grows from touch (its room exceeds what it began
    /// with): outside every object it holds is then not evidence of free
    /// space, only of a place not touched yet.
    learned_map: bool,
    /// The zone (submodel, object) of the last local detection over the
    /// map, and of the last remote detection.
    detected: Option<(SubmodelId, Option<ObjectId>)>,
    sensed: Option<(SubmodelId, Option<ObjectId>)>,
    current: Option<SubmodelId>,
    /// The submodel that has led past `select_probability`, and since when.
    leading: Option<(SubmodelId, f64)>,
    /// What was last sent and when.
    sent: [f64; MAX_PARAMETERS],
    sent_at: f64,
    /// −ln(σ√(2π)) and 1/(σ²): the Gaussian's constants.
    log_normal: f64,
    precision: f64,
    /// ln(1 − ε) and ln(ε / (2 spread)): the outlier mixture's weights.
    log_inlier: f64,
    log_outlier: f64,
    /// ln(1 − q), and ln q − 2 ln(2 spread): an unmodelled axis is free, or
    /// carries a constraint force (uniform over the spread) that costs the
    /// submodel the same again, as a force it does not predict. Scored
    /// with one spread only, the constraint is too cheap: a table then
    /// explains free flight's noise, and its zone switches 13-17 times.
    log_unconstrained: f64,
    log_constrained: f64,
}

impl Configure<PolicyFamily> for MultipleModel {
    type Config = MultipleModelConfig;
    fn configure(c: MultipleModelConfig, args: &PolicyArgs) -> Result<Self, String> {
        if c.map_prior.is_some() && args.detectors.0 == 0 {
            return Err("map_prior needs a local transition detector over the map; add detectors: [(kind: \"local_transition\")] or set map_prior: None".into());
        }
        if c.remote_evidence.is_some() && args.detectors.1 == 0 {
            return Err("remote_evidence needs a remote transition detector; add (kind: \"remote_transition\") to detectors or set remote_evidence: None".into());
        }
        let n = args.channels.len();
        let held = args
            .initial
            .iter()
            .map(|v| crate::theta::padded(v))
            .chain(std::iter::repeat([0.0; MAX_PARAMETERS]))
            .take(n)
            .collect();
        let sigma = c.residual_noise;
        Ok(MultipleModel {
            posterior: Posterior::new(n, c.switch_rate / args.rate_hz),
            log_likelihood: vec![0.0; n],
            reported: vec![0; n],
            covered: vec![[0; AXES]; n],
            free_score: [0.0; AXES],
            free_rows: [0; AXES],
            axis_of: Self::axes(args),
            held,
            identified: vec![false; n],
            parameters: args.parameters.clone(),
            channels: args.channels.clone(),
            tracker: EstimateTracker::new(&args.channels, args.ree_window, args.ree_threshold),
            bounds: crate::Bounds::new(&args.ranges),
            free: args.free_submodel.min(n.saturating_sub(1) as SubmodelId),
            map: args.map.clone(),
            learned_map: args.map_capacity > args.map.len(),
            memory: ZoneMemory::new(n, c.memory_radius, c.memory_depth),
            detected: None,
            sensed: None,
            current: None,
            leading: None,
            sent: [0.0; MAX_PARAMETERS],
            sent_at: f64::NEG_INFINITY,
            log_normal: -(sigma * TAU.sqrt()).ln(),
            precision: 1.0 / (sigma * sigma),
            log_inlier: (-c.outlier_probability).ln_1p(),
            log_outlier: c.outlier_probability.ln() - (2.0 * c.constraint_spread).ln(),
            log_unconstrained: (-c.constraint_probability).ln_1p(),
            log_constrained: c.constraint_probability.ln() - 2.0 * (2.0 * c.constraint_spread).ln(),
            c,
        })
    }
}

impl MultipleModel {
    fn parameter_count(&self, s: usize) -> usize {
        self.parameters
            .get(s)
            .map_or(0, Vec::len)
            .min(MAX_PARAMETERS)
    }

    /// Index in the free submodel's parameters of parameter `i` of `s`, when
    /// `s` is another submodel that shares it by name (the mass).
    fn free_owned(&self, s: usize, i: usize) -> Option<usize> {
        let free = self.free as usize;
        let name = self.parameters.get(s)?.get(i)?;
        (s != free)
            .then(|| self.parameters.get(free)?.iter().position(|p| p == name))
            .flatten()
    }

    /// θ̂ of submodel `s` takes its estimator's windowed estimate (within
    /// the declared ranges), but for the parameters free space owns when
    /// `handed`.
    fn take_estimate(&mut self, s: usize, handed: bool) {
        let estimate = self.tracker.mean_theta(s as SubmodelId);
        for (i, v) in estimate.iter().enumerate().take(self.parameter_count(s)) {
            // A value beyond its physical range is not taken (μ = −155
            // says the equation is wrong, not that μ is 0).
            if self.bounds.admits(s as SubmodelId, i, *v)
                && !(handed && self.free_owned(s, i).is_some())
            {
                self.held[s][i] = *v;
            }
        }
    }

    /// θ̂ of the submodel the posterior is sure of (past
    /// `select_probability`) follows its estimator while the estimate
    /// predicts the force (RMS a-priori error within twice σ over a full
    /// window: not while it is still adapting after a change of regime), and
    /// is then identified; a submodel not yet identified follows its
    /// estimator, whatever its residual. A parameter shared by name with
    /// free space (the mass) is free space's once free space is identified,
    /// where gravity identifies it: every other submodel holds that value
    /// (before, as in a run that starts on a table, each its own estimate).
    fn follow(&mut self) {
        let bound = 2.0 * self.c.residual_noise;
        let (sure, p) = self.posterior.most_probable();
        let sure = (p >= self.c.select_probability).then_some(sure);
        for s in 0..self.held.len() {
            let id = s as SubmodelId;
            if !self.tracker.full(id) {
                // From its first report, not after a window: a run must not
                // score free space under θ₀ for the window's length.
                if !self.identified[s] {
                    self.take_estimate(s, false);
                }
                continue;
            }
            let predicts = self.tracker.residual_within(id, bound);
            if Some(s) == sure && predicts {
                self.take_estimate(s, self.identified[self.free as usize]);
                self.identified[s] = true;
            } else if !self.identified[s] {
                self.take_estimate(s, false);
            }
        }
        if !self.identified[self.free as usize] {
            return;
        }
        let free = self.free as usize;
        for other in 0..self.held.len() {
            for i in 0..self.parameter_count(other) {
                if let Some(j) = self.free_owned(other, i) {
                    self.held[other][i] = self.held[free][j];
                }
            }
        }
    }

    /// The zone the newest of `detections` puts the object in, if any.
    fn zone_of(detections: &[Detection], n: usize) -> Option<(SubmodelId, Option<ObjectId>)> {
        detections
            .iter()
            .rev()
            .find(|d| (d.submodel as usize) < n)
            .map(|d| (d.submodel, d.object))
    }

    /// With a zone memory: remembers where the wrench puts the selected
    /// contact submodel ahead of every other by more than the memory's
    /// weight, and weighs each submodel whose zone the robot is in.
    fn remember(&mut self, input: &PolicyInput<'_>) {
        // Where the sample of these estimates was taken: the robot's
        // position, not the virtual one, which leads it by the delay and
        // sinks into a floor the local model does not know.
        let (Some(weight), Some(at)) = (self.c.zone_memory, input.robot) else {
            return;
        };
        // Only evidence that would hold against another zone's memory lays
        // one down: the selected submodel ahead of every other by more than
        // the memory's weight (a tick where every submodel is an outlier
        // says nothing about where a zone is).
        if let Some(current) = self.current.filter(|&c| c != self.free) {
            let c = current as usize;
            let mine = self.log_likelihood[c];
            let ahead = self
                .log_likelihood
                .iter()
                .enumerate()
                .all(|(s, l)| s == c || mine - l > weight);
            if mine.is_finite() && ahead {
                self.memory.felt(c, &at);
            }
        }
        for (s, l) in self.log_likelihood.iter_mut().enumerate() {
            if l.is_finite() && self.memory.recalls(s, &at) {
                *l += weight;
            }
        }
    }

    /// Adds the detectors' evidence to this tick's log-likelihoods: the
    /// submodel the map (the local detector) and the remote force state
    /// (the remote detector) put the object in gains their weight.
    fn add_evidence(&mut self) {
        // Over a learned map the local model's object leaves every object
        // the map holds wherever touch has not been yet (into a pocket
        // whose walls are still being felt, with a whole delay's lead): a
        // map prior for free space there outweighs the walls' wrench.
        let detected = self
            .detected
            .filter(|&(s, _)| !(self.learned_map && s == self.free));
        for (zone, weight) in [
            (detected, self.c.map_prior),
            (self.sensed, self.c.remote_evidence),
        ] {
            if let (Some((s, _)), Some(w)) = (zone, weight) {
                if let Some(l) = self.log_likelihood.get_mut(s as usize) {
                    *l += w;
                }
            }
        }
    }

    fn selection(&mut self, s: SubmodelId, mode: SwitchMode, input: &PolicyInput<'_>) -> Selection {
        let theta = self.bounds.clamp(s, self.held[s as usize]);
        self.current = Some(s);
        self.sent = theta;
        self.sent_at = input.t;
        let geometry = match (self.c.map_prior, self.detected) {
            (Some(_), Some((d, Some(object)))) if d == s => self
                .map
                .iter()
                .find(|m| m.object == object)
                .map_or(Geometry::Free, |m| m.geometry),
            _ => Geometry::Free,
        };
        Selection {
            submodel: s,
            theta,
            placement: Placement {
                geometry,
                anchor: input.position,
            },
            mode,
        }
    }

    /// True when `best`, with this probability, may replace the selection:
    /// past `select_probability` for `dwell` without a break, and, unless
    /// it was identified before or a detector the policy weighs names it,
    /// its estimate within the declared physical ranges (an estimator that
    /// wanders to m < 0 or μ = −155 is fitting a wrong equation; one that
    /// has seen no informative sample since its last zone may still hold
    /// such a value, and the detector says the zone changed).
    fn settled(&mut self, best: SubmodelId, probability: f64, t: f64) -> bool {
        let named = |zone: Option<(SubmodelId, Option<ObjectId>)>, weight: Option<f64>| {
            weight.is_some() && zone.is_some_and(|(s, _)| s == best)
        };
        let eligible = probability >= self.c.select_probability
            && (self.identified[best as usize]
                || named(self.detected, self.c.map_prior)
                || named(self.sensed, self.c.remote_evidence)
                || self.bounds.contains(best, &self.tracker.mean_theta(best)));
        if !eligible {
            self.leading = None;
            return false;
        }
        match self.leading {
            Some((s, since)) if s == best => t - since >= self.c.dwell - 1e-9,
            _ => {
                self.leading = Some((best, t));
                self.c.dwell <= 0.0
            }
        }
    }

    /// True when θ̂ of `s` moved from what was sent by more than `fraction`.
    fn moved(&self, s: SubmodelId, fraction: f64) -> bool {
        let held = self.bounds.clamp(s, self.held[s as usize]);
        (0..self.parameter_count(s as usize))
            .any(|i| (held[i] - self.sent[i]).abs() > fraction * self.sent[i].abs().max(0.05))
    }
}

impl SwitchingPolicy for MultipleModel {
    fn decide(&mut self, input: &PolicyInput<'_>) -> Option<Selection> {
        if self.held.is_empty() {
            return None;
        }
        for r in input.estimates {
            self.tracker.push(r);
        }
        let n = self.held.len();
        if let Some(zone) = Self::zone_of(input.local, n) {
            self.detected = Some(zone);
        }
        if let Some(zone) = Self::zone_of(input.remote, n) {
            self.sensed = Some(zone);
        }
        if !input.estimates.is_empty() {
            self.log_likelihood.fill(0.0);
            self.reported.fill(0);
            self.covered.fill([0; AXES]);
            self.free_score = [0.0; AXES];
            self.free_rows = [0; AXES];
            for r in input.estimates {
                self.score(r);
            }
            self.close_likelihoods();
            self.remember(input);
            self.add_evidence();
            self.posterior.update(&self.log_likelihood);
        }
        let (best, probability) = self.posterior.most_probable();
        let best = best as SubmodelId;
        let switch = match self.current {
            Some(current) if best != current => self.settled(best, probability, input.t),
            _ => {
                self.leading = None;
                false
            }
        };
        match self.current {
            // The run starts in free space, as the proactive system does;
            // a start in contact is a switch like any other.
            None => {
                self.follow();
                Some(self.selection(self.free, SwitchMode::Estimation, input))
            }
            Some(_) if switch => {
                self.follow();
                Some(self.selection(best, SwitchMode::Estimation, input))
            }
            Some(current) => {
                self.follow();
                let due = input.t - self.sent_at >= REFINE_PERIOD;
                match self.c.refine {
                    Some(f) if due && self.moved(current, f) => {
                        Some(self.selection(current, SwitchMode::Update, input))
                    }
                    _ => None,
                }
            }
        }
    }

    fn belief(&self) -> &[f64] {
        self.posterior.probabilities()
    }
}

mmt_framework::register_plugin!(
    PolicyFamily,
    "multiple_model",
    MultipleModel,
    "multiple-model switch: the most probable submodel under Gaussian residuals, a Markov prior and an Occam penalty, no map needed (IMM, Blom & Bar-Shalom 1988)"
);
