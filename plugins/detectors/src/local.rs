//! `local_transition` (§5.3.3): which map object's zone the virtual position
//! is in. A surface's zone is its bounded plane within Δ above it (the
//! constrained-surface set of §4.6.1); a cavity's is its column below the
//! upper limit. Elsewhere is free space. A detection is emitted when the zone
//! changes. Leaving a zone takes a margin beyond its edge (`hysteresis`), so
//! a position that hovers at an edge (the proxy settling on a surface at Δ)
//! is one entry, not a recall every few milliseconds.

use mmt_framework::geometry::Geometry;
use mmt_framework::plugin::{
    Detection, Detector, DetectorArgs, DetectorInput, MapObject, ObjectId, Site, SubmodelId,
    Transition,
};
use mmt_framework::registry::{Configure, DetectorFamily};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`LocalTransition`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct LocalTransitionConfig {
    /// Δ of §4.6.1: height above a surface still counted as on it.
    #[param(unit = "m")]
    #[serde(deserialize_with = "check::positive")]
    pub surface_band: f64,
    /// Distance beyond a zone's edge (above Δ, past a surface's bounds, above a
    /// cavity's limit) needed to leave it.
    ///
    /// How far beyond a zone's edge the position must go to leave it, m.
    #[param(unit = "m")]
    #[serde(deserialize_with = "check::non_negative")]
    pub hysteresis: f64,
}

impl Default for LocalTransitionConfig {
    fn default() -> Self {
        LocalTransitionConfig {
            surface_band: 0.005,
            hysteresis: 0.003,
        }
    }
}

/// True when `position` is inside `object`'s zone grown by `margin` on every
/// side: above Δ + margin, past the bounds by margin, above the upper limit
/// by margin.
fn within_grown(
    position: &mmt_framework::signals::Vec3,
    object: &MapObject,
    band: f64,
    margin: f64,
) -> bool {
    match &object.geometry {
        Geometry::Plane(p) => {
            let l = p.local_position(position);
            l.x.abs() < p.half_extents.x + margin
                && l.y.abs() < p.half_extents.y + margin
                && l.z < band + margin
        }
        Geometry::Cavity(c) => c.in_column(position, band + margin) && position.z < c.top + margin,
        Geometry::Free => false,
    }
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
                // The column includes the clearance; a position pushed past a
                // wall is still inside the cavity.
                c.contains(position) || (c.in_column(position, band) && position.z < c.top)
            }
            Geometry::Free => false,
        };
        inside.then_some((o.submodel, o.object))
    })
}

/// The local transition detector.
pub struct LocalTransition {
    band: f64,
    hysteresis: f64,
    free: SubmodelId,
    zone: Option<(SubmodelId, ObjectId)>,
    started: bool,
}

impl Configure<DetectorFamily> for LocalTransition {
    type Config = LocalTransitionConfig;
    fn configure(c: LocalTransitionConfig, args: &DetectorArgs) -> Result<Self, String> {
        Ok(LocalTransition {
            band: c.surface_band,
            hysteresis: c.hysteresis,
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
        // The current zone is left only past its edge by the hysteresis
        // (another zone entered takes over at once).
        if zone.is_none() {
            let held =
                self.zone.filter(|(_, o)| {
                    input.map.iter().find(|m| m.object == *o).is_some_and(|m| {
                        within_grown(&input.position, m, self.band, self.hysteresis)
                    })
                });
            if held.is_some() {
                zone = held;
            }
        }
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
            free_residual: None,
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
                yaw: 0.0,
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

#[cfg(test)]
mod hysteresis_tests {
    use super::*;
    use mmt_framework::geometry::Plane;
    use mmt_framework::signals::{Vec2, Vec3, Wrench};

    #[test]
    fn hovering_at_a_surface_band_is_one_entry_and_leaving_takes_the_margin() {
        let map = [MapObject {
            object: 0,
            submodel: 1,
            geometry: Geometry::Plane(Plane::horizontal(
                Vec3::new(0.5, 0.0, 0.04),
                Vec2::new(0.4, 0.3),
            )),
        }];
        let args = DetectorArgs {
            rate_hz: 1000.0,
            free_submodel: 0,
        };
        // The position (0.5, 0, z) at time t, still.
        let at = |t: f64, z: f64| DetectorInput {
            t,
            position: Vec3::new(0.5, 0.0, z),
            velocity: Vec3::zeros(),
            wrench: Wrench::ZERO,
            current: None,
            map: &map,
            free_residual: None,
        };
        let mut d = LocalTransition::configure(LocalTransitionConfig::default(), &args).unwrap();
        let mut detections = Vec::new();
        // From high above down to Δ = 5 mm, then 2 s hovering ±1 mm about it.
        let heights = (0..100)
            .map(|k| 0.10 - 0.0006 * k as f64)
            .chain((0..2000).map(|k| 0.045 + 0.001 * (k as f64 * 0.37).sin()));
        for (k, z) in heights.enumerate() {
            if let Some(det) = d.observe(&at(k as f64 * 1e-3, z)) {
                detections.push((det.t, det.transition));
            }
        }
        // The start (free) and one entry.
        assert_eq!(detections.len(), 2, "{detections:?}");
        assert_eq!(detections[1].1, Transition::FreeToSurface);
        // 2 mm above Δ is still on it, 4 mm above is off (the margin is 3 mm).
        for (z, expect) in [(0.047, None), (0.049, Some(Transition::SurfaceToFree))] {
            assert_eq!(
                d.observe(&at(3.0, z)).map(|d| d.transition),
                expect,
                "z = {z}"
            );
        }
        // Without hysteresis, the same hovering chatters.
        let mut d = LocalTransition::configure(
            LocalTransitionConfig {
                hysteresis: 0.0,
                ..Default::default()
            },
            &args,
        )
        .unwrap();
        let chatter = (0..2000)
            .filter(|&k| {
                let z = 0.045 + 0.001 * (k as f64 * 0.37).sin();
                d.observe(&at(k as f64 * 1e-3, z)).is_some()
            })
            .count();
        assert!(chatter > 100, "{chatter}");
    }
}
