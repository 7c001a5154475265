//! `model_manager` (§5.3.5), the proactive system's switch, over the map:
//!
//! - **detection**: the local and the remote detector agree with the map on
//!   a submodel: it is sent with its initial parameters (μ = 0.4), shared
//!   parameters (the mass) handed over from what is rendered now;
//! - **update**: the detected submodel's estimate satisfies REE: the θ
//!   averaged over the window is sent and stored in the map;
//! - **recall**: the virtual position enters an object whose parameters are
//!   stored: they are sent at once, with no remote round trip.
//!
//! Free space is treated as one more map entry, so returning to it after its
//! mass was identified is a recall too. The run starts in free space in
//! detection mode.

mod config;

pub use config::ModelManagerConfig;

use crate::tracker::EstimateTracker;
use mmt_framework::geometry::{Geometry, Placement};
use mmt_framework::plugin::{
    Detection, MapObject, ObjectId, PolicyArgs, PolicyInput, Selection, SubmodelId, SwitchMode,
    SwitchingPolicy, MAX_PARAMETERS,
};
use mmt_framework::registry::{Configure, PolicyFamily};

/// A map entry: an object, or free space (`object: None`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Zone {
    submodel: SubmodelId,
    object: Option<ObjectId>,
}

/// The model manager.
pub struct ModelManager {
    recall: bool,
    excitation: Option<f64>,
    refine: Option<f64>,
    residual: Option<f64>,
    /// Object ids are below this; the last slot of `stored` is free space's.
    capacity: usize,
    /// The map is learned ([`PolicyArgs::map_capacity`] leaves room): an
    /// object the remote site detects before anything was stored for it is
    /// new to the local site too, whose map gets it with that report; its
    /// detection does not wait for the local detector to agree.
    remote_led: bool,
    /// [`ModelManagerConfig::render_on_local_detection`].
    local_led: bool,
    initial: Vec<[f64; MAX_PARAMETERS]>,
    parameters: Vec<Vec<&'static str>>,
    free: SubmodelId,
    tracker: EstimateTracker,
    /// Stored θ per object, and for free space in the last slot.
    stored: Vec<Option<[f64; MAX_PARAMETERS]>>,
    current: Option<(Zone, [f64; MAX_PARAMETERS])>,
    awaiting_update: bool,
    /// Parameters of the current selection handed over, identified, from
    /// the submodel rendered before it (by name): known, with `excitation`
    /// set (kept as handed over, not taken from this zone's estimate).
    known: [bool; MAX_PARAMETERS],
    /// Parameters of the current selection handed over by name, identified
    /// or not: with `excitation` set, an update does not wait for them. A
    /// run that starts on a surface has an assumed mass there that the
    /// surface cannot identify (the surface carries the weight); μ is
    /// identified under it, and both are refined once the mass is known.
    handed: [bool; MAX_PARAMETERS],
    /// Which entries of the rendered θ were identified (sent by an update
    /// with their parameter excited), not initial values: only those are
    /// handed over as known. A mass that was never identified (a run that
    /// starts on a surface) is learned in the next free zone, not kept.
    identified: [bool; MAX_PARAMETERS],
    /// Which entries of each stored θ were identified.
    stored_identified: Vec<[bool; MAX_PARAMETERS]>,
    bounds: crate::Bounds,
    local: Option<Zone>,
    remote: Option<Zone>,
    /// The zone of the remote detector's last detection: its regime, which
    /// holds until it detects another.
    remote_regime: Option<Zone>,
}

impl Configure<PolicyFamily> for ModelManager {
    type Config = ModelManagerConfig;
    fn configure(c: ModelManagerConfig, args: &PolicyArgs) -> Result<Self, String> {
        if args.detectors.0 == 0 || args.detectors.1 == 0 {
            return Err(format!(
                "the model manager needs a local and a remote transition detector (§5.3.5), the system has {} local and {} remote; add detectors: [(kind: \"local_transition\"), (kind: \"remote_transition\")]",
                args.detectors.0, args.detectors.1
            ));
        }
        let initial = args
            .initial
            .iter()
            .map(|v| crate::theta::padded(v))
            .collect();
        Ok(ModelManager {
            recall: c.recall,
            excitation: c.excitation,
            refine: c.refine,
            residual: c.residual,
            capacity: args.map_capacity.max(args.map.len()),
            remote_led: args.map_capacity > args.map.len(),
            local_led: c.render_on_local_detection,
            initial,
            parameters: args.parameters.clone(),
            free: args.free_submodel,
            tracker: EstimateTracker::new(&args.channels, args.ree_window, args.ree_threshold),
            stored: vec![None; args.map_capacity.max(args.map.len()) + 1],
            current: None,
            awaiting_update: false,
            known: [false; MAX_PARAMETERS],
            handed: [false; MAX_PARAMETERS],
            identified: [false; MAX_PARAMETERS],
            stored_identified: vec![
                [false; MAX_PARAMETERS];
                args.map_capacity.max(args.map.len()) + 1
            ],
            bounds: crate::Bounds::new(&args.ranges),
            local: None,
            remote: None,
            remote_regime: None,
        })
    }
}

impl ModelManager {
    fn slot(&self, zone: &Zone) -> usize {
        zone.object
            .map_or(self.capacity, |o| o as usize)
            .min(self.capacity)
    }

    /// The zone's object in `map` (the map as the local site knows it now:
    /// a learned map's object has its newest geometry).
    fn placement(
        zone: &Zone,
        position: mmt_framework::signals::Vec3,
        map: &[MapObject],
    ) -> Placement {
        let geometry = zone
            .object
            .and_then(|o| map.iter().find(|m| m.object == o))
            .map_or(Geometry::Free, |m| m.geometry);
        Placement {
            geometry,
            anchor: position,
        }
    }

    fn zone_of(d: &Detection) -> Zone {
        Zone {
            submodel: d.submodel,
            object: d.object,
        }
    }

    /// Which parameters of `to` it shares by name with what is rendered now
    /// (another submodel), and of those which were identified.
    fn shared(&self, to: SubmodelId) -> ([bool; MAX_PARAMETERS], [bool; MAX_PARAMETERS]) {
        let mut shared = [false; MAX_PARAMETERS];
        let mut identified = [false; MAX_PARAMETERS];
        if let (Some((from, _)), Some(names)) = (self.current, self.parameters.get(to as usize)) {
            if let Some(from_names) = self.parameters.get(from.submodel as usize) {
                for (i, name) in names.iter().enumerate().take(MAX_PARAMETERS) {
                    let j = from_names.iter().position(|n| n == name);
                    shared[i] = from.submodel != to && j.is_some();
                    identified[i] = shared[i] && j.is_some_and(|j| self.identified[j]);
                }
            }
        }
        (shared, identified)
    }

    /// θ₀ of `to` with the parameters it shares by name with what is rendered now.
    fn handed_over(&self, to: SubmodelId) -> [f64; MAX_PARAMETERS] {
        let mut theta = self
            .initial
            .get(to as usize)
            .copied()
            .unwrap_or([0.0; MAX_PARAMETERS]);
        if let (Some((from, current)), Some(names)) =
            (self.current, self.parameters.get(to as usize))
        {
            if let Some(from_names) = self.parameters.get(from.submodel as usize) {
                for (i, name) in names.iter().enumerate().take(MAX_PARAMETERS) {
                    if let Some(j) = from_names.iter().position(|n| n == name) {
                        theta[i] = current[j];
                    }
                }
            }
        }
        theta
    }

    /// The detection mode's switch to `zone`: its initial parameters, the
    /// shared ones handed over from what is rendered now.
    fn detect(&mut self, zone: Zone, input: &PolicyInput<'_>) -> Selection {
        self.local = None;
        self.awaiting_update = true;
        self.tracker.reset(zone.submodel);
        (self.handed, self.known) = self.shared(zone.submodel);
        self.identified = self.known;
        let theta = self.handed_over(zone.submodel);
        self.select(
            zone,
            theta,
            SwitchMode::Detection,
            input.position,
            input.map,
        )
    }

    fn select(
        &mut self,
        zone: Zone,
        theta: [f64; MAX_PARAMETERS],
        mode: SwitchMode,
        position: mmt_framework::signals::Vec3,
        map: &[MapObject],
    ) -> Selection {
        // Nothing outside the declared physical ranges is rendered.
        let theta = self.bounds.clamp(zone.submodel, theta);
        self.current = Some((zone, theta));
        Selection {
            submodel: zone.submodel,
            theta,
            placement: Self::placement(&zone, position, map),
            mode,
        }
    }
}

impl SwitchingPolicy for ModelManager {
    fn decide(&mut self, input: &PolicyInput<'_>) -> Option<Selection> {
        // A remote detection restarts that submodel's estimators (§5.3.6);
        // the estimates of the same tick already come from the restart.
        for d in input.remote {
            self.tracker.restarted(d.submodel);
        }
        for r in input.estimates {
            self.tracker.push(r);
        }
        // Start in free space, unidentified; the same tick's detections are
        // still read (a run that starts resting on a surface is detected on
        // its first tick, not lost).
        let start = if self.current.is_none() {
            let zone = Zone {
                submodel: self.free,
                object: None,
            };
            self.awaiting_update = true;
            self.tracker.reset(self.free);
            self.identified = [false; MAX_PARAMETERS];
            self.known = [false; MAX_PARAMETERS];
            self.handed = [false; MAX_PARAMETERS];
            let theta = self.handed_over(self.free);
            Some(self.select(
                zone,
                theta,
                SwitchMode::Detection,
                input.position,
                input.map,
            ))
        } else {
            None
        };
        // The remote site's regime is what it detected last, whatever this
        // tick's local detection does with it below (a recall returns
        // before the remote detection is read).
        if let Some(d) = input.remote.last() {
            self.remote_regime = Some(Self::zone_of(d));
        }
        if let Some(d) = input.local.last() {
            let zone = Self::zone_of(d);
            let slot = self.slot(&zone);
            if let (true, Some(mut theta)) = (self.recall, self.stored[slot]) {
                self.local = None;
                // A remote detection of another zone in the same tick (the
                // object left a rim for the pocket beside it as the local
                // model left the rim) still waits for the local one.
                self.remote = input
                    .remote
                    .last()
                    .map(Self::zone_of)
                    .filter(|z| *z != zone);
                self.awaiting_update = false;
                (self.handed, self.known) = self.shared(zone.submodel);
                // A shared parameter the map holds only as assumed (a run
                // that started on this surface) takes the value identified
                // since (the mass, in free space).
                let now = self.handed_over(zone.submodel);
                let mut identified = self.stored_identified[slot];
                for i in 0..MAX_PARAMETERS {
                    if self.known[i] && !identified[i] {
                        theta[i] = now[i];
                        identified[i] = true;
                    }
                }
                self.identified = identified;
                return Some(self.select(
                    zone,
                    theta,
                    SwitchMode::Recall,
                    input.position,
                    input.map,
                ));
            }
            self.local = Some(zone);
            // The remote site may have detected this zone already (its
            // detection came first and was agreed with a local position
            // that has since left and come back, or the local map lost an
            // object under it): its regime still holds, so it agrees now.
            if self.remote.is_none() {
                self.remote = self.remote_regime;
            }
        }
        if let Some(d) = input.remote.last() {
            let zone = Self::zone_of(d);
            // After a recall the remote estimator restarts on its own
            // detection: what it reports from then on is this visit's.
            if self.refine.is_some() && self.current.map(|(z, _)| z.submodel) == Some(zone.submodel)
            {
                self.tracker.reset(zone.submodel);
            }
            self.remote = Some(zone);
            // A first visit of a learned object: the local model rendered
            // free space there (the map did not have it), so the local
            // position need not be in its zone.
            if self.remote_led && zone.object.is_some() && self.stored[self.slot(&zone)].is_none() {
                self.local = Some(zone);
            }
        }
        if let (Some(l), Some(r)) = (self.local, self.remote) {
            let agree = l.submodel == r.submodel
                && (l.object.is_none() || r.object.is_none() || l.object == r.object);
            if agree && self.current.map(|(z, _)| z) != Some(l) {
                self.remote = None;
                return Some(self.detect(l, input));
            }
        }
        // Rendered from the local detection alone: the remote's, when it
        // comes, finds this zone current and restarts the estimation.
        if let (true, Some(l)) = (self.local_led, self.local) {
            if self.current.map(|(z, _)| z) != Some(l) {
                return Some(self.detect(l, input));
            }
        }
        let (zone, _) = self.current?;
        if start.is_some() || (!self.awaiting_update && self.refine.is_none()) {
            return start;
        }
        // With `excitation` set, handed-over parameters are not waited for,
        // and identified ones are known: not taken from this zone's estimate.
        let (known, handed) = if self.excitation.is_some() {
            (self.known, self.handed)
        } else {
            ([false; MAX_PARAMETERS], [false; MAX_PARAMETERS])
        };
        // With `excitation` set, convergence is asked only of the channels
        // that inform the parameters this zone's data estimates: a channel
        // the sent θ hardly weighs would veto an update it cannot change.
        let converged = if self.excitation.is_some() {
            // A handed-over parameter is still estimated and sent here.
            self.tracker.informing_satisfied(zone.submodel, &known)
                || self.residual.is_some_and(|b| {
                    self.tracker
                        .informing_residual_within(zone.submodel, b, &known)
                })
        } else {
            self.tracker.satisfied(zone.submodel)
                || self
                    .residual
                    .is_some_and(|b| self.tracker.residual_within(zone.submodel, b))
        };
        let ready = converged
            && self
                .excitation
                .is_none_or(|f| self.tracker.excited(zone.submodel, f, &handed));
        if !ready {
            return None;
        }
        let slot = self.slot(&zone);
        let mut theta = self.tracker.mean_theta(zone.submodel);
        if let Some((_, rendered)) = self.current {
            for (i, k) in known.iter().enumerate() {
                if *k {
                    theta[i] = rendered[i];
                }
            }
        }
        // Compared, stored and sent within the declared ranges: an estimate
        // beyond a bound is the bound, not a refinement every tick.
        let theta = self.bounds.clamp(zone.submodel, theta);
        let refined = match (self.awaiting_update, self.refine, self.stored[slot]) {
            (true, _, _) => true,
            (false, Some(f), Some(stored)) => {
                let n = self
                    .parameters
                    .get(zone.submodel as usize)
                    .map_or(0, Vec::len);
                (0..n.min(MAX_PARAMETERS)).any(|i| {
                    !known[i] && (theta[i] - stored[i]).abs() > f * stored[i].abs().max(1e-3)
                })
            }
            _ => false,
        };
        if refined {
            self.awaiting_update = false;
            // Identified: what was known, and what this zone's data informed
            // (every parameter, without an excitation criterion: the thesis).
            for (i, id) in self.identified.iter_mut().enumerate() {
                *id = *id
                    || self
                        .excitation
                        .is_none_or(|f| self.tracker.parameter_excited(zone.submodel, i, f));
            }
            self.stored[slot] = Some(theta);
            self.stored_identified[slot] = self.identified;
            return Some(self.select(zone, theta, SwitchMode::Update, input.position, input.map));
        }
        None
    }
}

mmt_framework::register_plugin!(
    PolicyFamily,
    "model_manager",
    ModelManager,
    "proactive switch over the map: detection, update and recall modes (§5.3.5)"
);
