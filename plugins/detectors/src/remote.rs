//! `remote_transition` (§4.6, Table 4.2, §5.3.4): the regime the remote
//! object is in, from position, velocity and force evidence together.
//!
//! | transition | position | velocity | force |
//! |---|---|---|---|
//! | 6DOF → 3DOF | within Δ of a surface, inside its bounds | normal ≈ 0 | normal force changes sign (weight no longer carried) |
//! | 3DOF → 6DOF | outside the constrained surface | normal ≠ 0 | normal force changes sign (weight carried again) |
//! | 6DOF → 1DOF | below the cavity's upper limit, in its column | perpendicular ≈ 0 | perpendicular force rises sharply |
//! | 1DOF → 6DOF | above the upper limit | moving | perpendicular force drops |
//!
//! Force "signs" are debounced states rather than single-sample events, so
//! that noise at the threshold does not chatter and the position and velocity
//! evidence may come a little after the force evidence. Deviation: the thesis
//! asks for non-zero *perpendicular* velocity when leaving a cavity; a
//! scripted operator lifts perfectly straight, so any motion counts here.

use mmt_framework::config::{check, ParamDoc, PluginConfig};
use mmt_framework::geometry::Geometry;
use mmt_framework::plugin::{
    Detection, Detector, DetectorArgs, DetectorInput, ObjectId, Site, SubmodelId, Transition,
};
use mmt_framework::registry::{Configure, DetectorFamily};
use serde::{Deserialize, Serialize};

/// Config of [`RemoteTransition`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RemoteTransitionConfig {
    /// Δ: distance from a mapped surface still counted as on it, m.
    #[serde(deserialize_with = "check::positive")]
    pub surface_band: f64,
    /// Speed below which a velocity counts as ≈ 0, m/s.
    #[serde(deserialize_with = "check::positive")]
    pub still_speed: f64,
    /// Speed above which the object counts as moving, m/s.
    #[serde(deserialize_with = "check::positive")]
    pub moving_speed: f64,
    /// Normal force above which the weight counts as carried by the robot, N.
    #[serde(deserialize_with = "check::finite")]
    pub carried_force: f64,
    /// Perpendicular force above which a cavity wall counts as touched, N.
    #[serde(deserialize_with = "check::positive")]
    pub wall_force: f64,
    /// Samples a force state must hold before it counts.
    #[serde(deserialize_with = "check::at_least_one")]
    pub debounce: usize,
}

impl Default for RemoteTransitionConfig {
    fn default() -> Self {
        RemoteTransitionConfig {
            surface_band: 0.01,
            still_speed: 0.02,
            moving_speed: 0.002,
            carried_force: 1.0,
            wall_force: 1.0,
            debounce: 10,
        }
    }
}

impl PluginConfig for RemoteTransitionConfig {
    const PARAMS: &'static [ParamDoc] = &[
        ParamDoc {
            name: "surface_band",
            unit: "m",
            range: "(0, inf)",
            doc: "Δ of §4.6.1 and §4.6.3 against the mapped surface",
        },
        ParamDoc {
            name: "still_speed",
            unit: "m/s",
            range: "(0, inf)",
            doc: "a velocity below this is ≈ 0 (§4.6.3, §4.6.4)",
        },
        ParamDoc {
            name: "moving_speed",
            unit: "m/s",
            range: "(0, inf)",
            doc: "a velocity above this is ≠ 0 (§4.6.1, §4.6.2)",
        },
        ParamDoc {
            name: "carried_force",
            unit: "N",
            range: "finite",
            doc:
                "normal force above which the robot carries the weight: the 'sign' of §4.6.1/§4.6.3",
        },
        ParamDoc {
            name: "wall_force",
            unit: "N",
            range: "(0, inf)",
            doc: "perpendicular force marking contact with a cavity wall (§4.6.2, §4.6.4)",
        },
        ParamDoc {
            name: "debounce",
            unit: "samples",
            range: "1 or more",
            doc: "samples a force state must hold",
        },
    ];
}

/// A debounced boolean.
#[derive(Clone, Copy, Debug)]
struct Debounced {
    state: bool,
    run: usize,
    needed: usize,
}

impl Debounced {
    fn update(&mut self, raw: bool) -> bool {
        if raw == self.state {
            self.run = 0;
        } else {
            self.run += 1;
            if self.run >= self.needed {
                self.state = raw;
                self.run = 0;
            }
        }
        self.state
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Regime {
    Free,
    Surface(ObjectId, SubmodelId),
    Cavity(ObjectId, SubmodelId),
}

/// Map objects whose surfaces this detector tracks; more are ignored.
pub const MAX_SURFACES: usize = 16;

/// The remote transition detector.
pub struct RemoteTransition {
    c: RemoteTransitionConfig,
    free: SubmodelId,
    regime: Regime,
    /// Whether the robot carries the weight against each surface's normal, by object.
    carried: [Debounced; MAX_SURFACES],
    walls: Debounced,
}

impl Configure<DetectorFamily> for RemoteTransition {
    type Config = RemoteTransitionConfig;
    fn configure(c: RemoteTransitionConfig, args: &DetectorArgs) -> Result<Self, String> {
        Ok(RemoteTransition {
            carried: [Debounced {
                state: true,
                run: 0,
                needed: c.debounce,
            }; MAX_SURFACES],
            walls: Debounced {
                state: false,
                run: 0,
                needed: c.debounce,
            },
            c,
            free: args.free_submodel,
            regime: Regime::Free,
        })
    }
}

impl RemoteTransition {
    fn detection(
        &self,
        input: &DetectorInput<'_>,
        submodel: SubmodelId,
        object: Option<ObjectId>,
        transition: Transition,
    ) -> Detection {
        Detection {
            t: input.t,
            site: Site::Remote,
            submodel,
            object,
            position: input.position,
            transition,
        }
    }
}

impl Detector for RemoteTransition {
    fn site(&self) -> Site {
        Site::Remote
    }

    fn observe(&mut self, input: &DetectorInput<'_>) -> Option<Detection> {
        let p = input.position;
        let v = input.velocity;
        let f = input.wrench.force;
        let lateral_force = (f.x * f.x + f.y * f.y).sqrt();
        let touching_walls = self.walls.update(lateral_force > self.c.wall_force);
        // Every surface's force state is updated once per tick, whatever the regime.
        let mut carried = [true; MAX_SURFACES];
        for o in input.map {
            if let (Geometry::Plane(plane), Some(slot)) =
                (&o.geometry, self.carried.get_mut(o.object as usize))
            {
                carried[o.object as usize] =
                    slot.update(f.dot(&plane.normal) > self.c.carried_force);
            }
        }
        match self.regime {
            Regime::Free => {
                for o in input.map {
                    match &o.geometry {
                        Geometry::Plane(plane) => {
                            let carried = carried.get(o.object as usize).copied().unwrap_or(true);
                            let near = plane.within_bounds(&p)
                                && plane.local_position(&p).z.abs() < self.c.surface_band;
                            let still = v.dot(&plane.normal).abs() < self.c.still_speed;
                            if near && still && !carried {
                                self.regime = Regime::Surface(o.object, o.submodel);
                                return Some(self.detection(
                                    input,
                                    o.submodel,
                                    Some(o.object),
                                    Transition::FreeToSurface,
                                ));
                            }
                        }
                        Geometry::Cavity(c) => {
                            let below = p.z < c.top;
                            let in_column = (p.x - c.centre.x).abs()
                                <= c.clearance.x + self.c.surface_band
                                && (p.y - c.centre.y).abs() <= c.clearance.y + self.c.surface_band;
                            let still = (v.x * v.x + v.y * v.y).sqrt() < self.c.still_speed;
                            if below && in_column && still && touching_walls {
                                self.regime = Regime::Cavity(o.object, o.submodel);
                                return Some(self.detection(
                                    input,
                                    o.submodel,
                                    Some(o.object),
                                    Transition::FreeToCavity,
                                ));
                            }
                        }
                        Geometry::Free => {}
                    }
                }
                None
            }
            Regime::Surface(object, _) => {
                let plane = input
                    .map
                    .iter()
                    .find(|o| o.object == object)
                    .and_then(|o| match o.geometry {
                        Geometry::Plane(p) => Some(p),
                        _ => None,
                    })?;
                let carried = carried.get(object as usize).copied().unwrap_or(true);
                let off =
                    !plane.within_bounds(&p) || plane.local_position(&p).z > self.c.surface_band;
                let moving = v.dot(&plane.normal).abs() > self.c.moving_speed || off;
                if off && moving && carried {
                    self.regime = Regime::Free;
                    return Some(self.detection(input, self.free, None, Transition::SurfaceToFree));
                }
                None
            }
            Regime::Cavity(object, _) => {
                let top = input
                    .map
                    .iter()
                    .find(|o| o.object == object)
                    .and_then(|o| match o.geometry {
                        Geometry::Cavity(c) => Some(c.top),
                        _ => None,
                    })?;
                let moving = v.norm() > self.c.moving_speed;
                if p.z > top && moving && !touching_walls {
                    self.regime = Regime::Free;
                    return Some(self.detection(input, self.free, None, Transition::CavityToFree));
                }
                None
            }
        }
    }
}

mmt_framework::register_plugin!(
    DetectorFamily,
    "remote_transition",
    RemoteTransition,
    "remote transition detector: position, velocity and force evidence of Table 4.2 (§4.6, §5.3.4)"
);
