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

use crate::tracker::EstimateTracker;
use mmt_framework::config::{ParamDoc, PluginConfig};
use mmt_framework::geometry::{Geometry, Placement};
use mmt_framework::plugin::{
    Detection, MapObject, ObjectId, PolicyArgs, PolicyInput, Selection, SubmodelId, SwitchMode,
    SwitchingPolicy, MAX_PARAMETERS,
};
use mmt_framework::registry::{Configure, PolicyFamily};
use serde::{Deserialize, Serialize};

/// Config of [`ModelManager`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelManagerConfig {
    /// Recall stored parameters on re-entry (§5.3.5); off, every entry is a detection.
    pub recall: bool,
}

impl Default for ModelManagerConfig {
    fn default() -> Self {
        ModelManagerConfig { recall: true }
    }
}

impl PluginConfig for ModelManagerConfig {
    const PARAMS: &'static [ParamDoc] = &[ParamDoc {
        name: "recall",
        unit: "-",
        range: "true or false",
        doc: "switch at once from the map on re-entering an identified object (§5.3.5 recall mode)",
    }];
}

/// A map entry: an object, or free space (`object: None`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Zone {
    submodel: SubmodelId,
    object: Option<ObjectId>,
}

/// The model manager.
pub struct ModelManager {
    recall: bool,
    map: Vec<MapObject>,
    initial: Vec<[f64; MAX_PARAMETERS]>,
    parameters: Vec<Vec<&'static str>>,
    free: SubmodelId,
    tracker: EstimateTracker,
    /// Stored θ per object, and for free space in the last slot.
    stored: Vec<Option<[f64; MAX_PARAMETERS]>>,
    current: Option<(Zone, [f64; MAX_PARAMETERS])>,
    awaiting_update: bool,
    local: Option<Zone>,
    remote: Option<Zone>,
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
            .map(|v| {
                let mut t = [0.0; MAX_PARAMETERS];
                t[..v.len().min(MAX_PARAMETERS)].copy_from_slice(&v[..v.len().min(MAX_PARAMETERS)]);
                t
            })
            .collect();
        Ok(ModelManager {
            recall: c.recall,
            map: args.map.clone(),
            initial,
            parameters: args.parameters.clone(),
            free: args.free_submodel,
            tracker: EstimateTracker::new(&args.channels, args.ree_window, args.ree_threshold),
            stored: vec![None; args.map.len() + 1],
            current: None,
            awaiting_update: false,
            local: None,
            remote: None,
        })
    }
}

impl ModelManager {
    fn slot(&self, zone: &Zone) -> usize {
        zone.object
            .map_or(self.map.len(), |o| o as usize)
            .min(self.map.len())
    }

    fn placement(&self, zone: &Zone, position: mmt_framework::signals::Vec3) -> Placement {
        let geometry = zone
            .object
            .and_then(|o| self.map.iter().find(|m| m.object == o))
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

    fn select(
        &mut self,
        zone: Zone,
        theta: [f64; MAX_PARAMETERS],
        mode: SwitchMode,
        position: mmt_framework::signals::Vec3,
    ) -> Selection {
        self.current = Some((zone, theta));
        Selection {
            submodel: zone.submodel,
            theta,
            placement: self.placement(&zone, position),
            mode,
        }
    }
}

impl SwitchingPolicy for ModelManager {
    fn decide(&mut self, input: &PolicyInput<'_>) -> Option<Selection> {
        for r in input.estimates {
            self.tracker.push(r);
        }
        if self.current.is_none() {
            // Start in free space, unidentified.
            let zone = Zone {
                submodel: self.free,
                object: None,
            };
            self.awaiting_update = true;
            self.tracker.reset(self.free);
            let theta = self.handed_over(self.free);
            return Some(self.select(zone, theta, SwitchMode::Detection, input.position));
        }
        if let Some(d) = input.local.last() {
            let zone = Self::zone_of(d);
            if let (true, Some(theta)) = (self.recall, self.stored[self.slot(&zone)]) {
                self.local = None;
                self.remote = None;
                self.awaiting_update = false;
                return Some(self.select(zone, theta, SwitchMode::Recall, input.position));
            }
            self.local = Some(zone);
        }
        if let Some(d) = input.remote.last() {
            self.remote = Some(Self::zone_of(d));
        }
        if let (Some(l), Some(r)) = (self.local, self.remote) {
            let agree = l.submodel == r.submodel
                && (l.object.is_none() || r.object.is_none() || l.object == r.object);
            if agree && self.current.map(|(z, _)| z) != Some(l) {
                self.local = None;
                self.remote = None;
                self.awaiting_update = true;
                self.tracker.reset(l.submodel);
                let theta = self.handed_over(l.submodel);
                return Some(self.select(l, theta, SwitchMode::Detection, input.position));
            }
        }
        if self.awaiting_update {
            let (zone, _) = self.current?;
            if self.tracker.satisfied(zone.submodel) {
                self.awaiting_update = false;
                let theta = self.tracker.mean_theta(zone.submodel);
                let slot = self.slot(&zone);
                self.stored[slot] = Some(theta);
                return Some(self.select(zone, theta, SwitchMode::Update, input.position));
            }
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
