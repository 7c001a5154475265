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
        let mut zone = zone_of(&input.position, input.map, self.band);
        // An object leaves a pocket only upwards: pushed into a wall below
        // the cavity's upper limit (as an operator's hand is, further with
        // delay), it is still in the cavity.
        if zone.is_none() {
            let cavity = self.zone.and_then(|(_, o)| {
                input
                    .map
                    .iter()
                    .find(|m| m.object == o)
                    .and_then(|m| match m.geometry {
                        Geometry::Cavity(c) => Some(c),
                        _ => None,
                    })
            });
            if cavity.is_some_and(|c| input.position.z < c.top) {
                zone = self.zone;
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use mmt_framework::geometry::Cavity;
    use mmt_framework::signals::{Vec2, Vec3, Wrench};

    fn observe(d: &mut LocalTransition, map: &[MapObject], p: Vec3) -> Option<Transition> {
        d.observe(&DetectorInput {
            t: 0.0,
            position: p,
            velocity: Vec3::zeros(),
            wrench: Wrench::ZERO,
            current: None,
            map,
        })
        .map(|d| d.transition)
    }

    #[test]
    fn a_cavity_is_left_upwards_not_through_its_wall() {
        let map = [MapObject {
            object: 1,
            submodel: 2,
            geometry: Geometry::Cavity(Cavity {
                centre: Vec2::new(0.55, 0.2),
                clearance: Vec2::new(0.001, 0.001),
                top: 0.14,
                floor: 0.11,
            }),
        }];
        let mut d = LocalTransition::configure(
            LocalTransitionConfig::default(),
            &DetectorArgs {
                rate_hz: 1000.0,
                free_submodel: 0,
            },
        )
        .unwrap();
        assert_eq!(
            observe(&mut d, &map, Vec3::new(0.3, 0.0, 0.3)),
            Some(Transition::SurfaceToFree)
        );
        assert_eq!(
            observe(&mut d, &map, Vec3::new(0.55, 0.2, 0.13)),
            Some(Transition::FreeToCavity)
        );
        // Pushed 8 mm into a wall below the upper limit: still in the cavity.
        assert_eq!(observe(&mut d, &map, Vec3::new(0.558, 0.2, 0.13)), None);
        assert_eq!(observe(&mut d, &map, Vec3::new(0.55, 0.192, 0.12)), None);
        // Lifted above the upper limit: out.
        assert_eq!(
            observe(&mut d, &map, Vec3::new(0.55, 0.2, 0.145)),
            Some(Transition::CavityToFree)
        );
        // From free space, the same lateral offset below the limit is not an entry.
        assert_eq!(observe(&mut d, &map, Vec3::new(0.558, 0.2, 0.13)), None);
    }
}
