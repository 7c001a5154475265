//! `local_transition` (§5.3.3): which map object's zone the virtual position
//! is in. A surface's zone is its bounded plane within Δ above it (the
//! constrained-surface set of §4.6.1); a cavity's is its column below the
//! upper limit. Elsewhere is free space. A detection is emitted when the zone
//! changes.

use mmt_framework::config::{check, ParamDoc, PluginConfig};
use mmt_framework::geometry::Geometry;
use mmt_framework::plugin::{
    Detection, Detector, DetectorArgs, DetectorInput, MapObject, ObjectId, Site, SubmodelId,
    Transition,
};
use mmt_framework::registry::{Configure, DetectorFamily};
use serde::{Deserialize, Serialize};

/// Config of [`LocalTransition`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalTransitionConfig {
    /// Δ: height above a surface still counted as on it, m.
    #[serde(deserialize_with = "check::positive")]
    pub surface_band: f64,
}

impl Default for LocalTransitionConfig {
    fn default() -> Self {
        LocalTransitionConfig {
            surface_band: 0.005,
        }
    }
}

impl PluginConfig for LocalTransitionConfig {
    const PARAMS: &'static [ParamDoc] = &[ParamDoc {
        name: "surface_band",
        unit: "m",
        range: "(0, inf)",
        doc: "Δ of §4.6.1: height above a surface still counted as on it",
    }];
}

/// The zone a position is in: (submodel, object).
pub fn zone_of(
    position: &mmt_framework::signals::Vec3,
    map: &[MapObject],
    band: f64,
) -> Option<(SubmodelId, ObjectId)> {
    map.iter().find_map(|o| {
        let inside = match &o.geometry {
            Geometry::Plane(p) => p.within_bounds(position) && p.local_position(position).z < band,
            Geometry::Cavity(c) => {
                c.contains(position) || {
                    // The column includes the clearance; a position pushed past a
                    // wall is still inside the cavity.
                    (position.x - c.centre.x).abs() <= c.clearance.x + band
                        && (position.y - c.centre.y).abs() <= c.clearance.y + band
                        && position.z < c.top
                }
            }
            Geometry::Free => false,
        };
        inside.then_some((o.submodel, o.object))
    })
}

/// The local transition detector.
pub struct LocalTransition {
    band: f64,
    free: SubmodelId,
    zone: Option<(SubmodelId, ObjectId)>,
    started: bool,
}

impl Configure<DetectorFamily> for LocalTransition {
    type Config = LocalTransitionConfig;
    fn configure(c: LocalTransitionConfig, args: &DetectorArgs) -> Result<Self, String> {
        Ok(LocalTransition {
            band: c.surface_band,
            free: args.free_submodel,
            zone: None,
            started: false,
        })
    }
}

impl Detector for LocalTransition {
    fn site(&self) -> Site {
        Site::Local
    }

    fn observe(&mut self, input: &DetectorInput<'_>) -> Option<Detection> {
        let zone = zone_of(&input.position, input.map, self.band);
        if self.started && zone == self.zone {
            return None;
        }
        self.started = true;
        let before = self.zone;
        self.zone = zone;
        let geometry = |z: Option<(SubmodelId, ObjectId)>| {
            z.and_then(|(_, o)| input.map.iter().find(|m| m.object == o))
                .map(|m| m.geometry)
        };
        let transition = match (geometry(before), geometry(zone)) {
            (_, Some(Geometry::Plane(_))) => Transition::FreeToSurface,
            (_, Some(Geometry::Cavity(_))) => Transition::FreeToCavity,
            (Some(Geometry::Cavity(_)), _) => Transition::CavityToFree,
            _ => Transition::SurfaceToFree,
        };
        Some(Detection {
            t: input.t,
            site: Site::Local,
            submodel: zone.map_or(self.free, |(s, _)| s),
            object: zone.map(|(_, o)| o),
            position: input.position,
            transition,
        })
    }
}

mmt_framework::register_plugin!(
    DetectorFamily,
    "local_transition",
    LocalTransition,
    "local transition detector: the virtual position against the map's geometry (§5.3.3)"
);
