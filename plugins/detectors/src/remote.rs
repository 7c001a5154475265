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
//! evidence may come a little after the force evidence.
//!
//! With `departure` set, a contact's force evidence may also be the moment
//! the measured force leaves the remote site's free-space prediction (the
//! free submodel's residual, [`DetectorInput::free_residual`]): a one-sided
//! CUSUM test (Page 1954; Basseville & Nikiforov 1993, §2.2) on the residual
//! beyond the sensor's noise bound, along a surface's normal (the support
//! takes load) or in any direction in a cavity's column (the rim, a wall or
//! the floor). A level threshold on the force alone waits until the support
//! carries nearly all of the weight (a heavy object set down gently) or the
//! operator pushes into a wall; the residual departs at the first touch. Deviation: the thesis
//! asks for non-zero *perpendicular* velocity when leaving a cavity; a
//! scripted operator lifts perfectly straight, so any motion counts here.

use mmt_framework::geometry::Geometry;
use mmt_framework::plugin::{
    Detection, Detector, DetectorArgs, DetectorInput, ObjectId, Site, SubmodelId, Transition,
};
use mmt_framework::registry::{Configure, DetectorFamily};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`RemoteTransition`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct RemoteTransitionConfig {
    /// Δ of §4.6.1 and §4.6.3 against the mapped surface.
    ///
    /// Δ: distance from a mapped surface still counted as on it, m.
    #[param(unit = "m")]
    #[serde(deserialize_with = "check::positive")]
    pub surface_band: f64,
    /// A velocity below this is ≈ 0 (§4.6.3, §4.6.4).
    ///
    /// Speed below which a velocity counts as ≈ 0, m/s.
    #[param(unit = "m/s")]
    #[serde(deserialize_with = "check::positive")]
    pub still_speed: f64,
    /// A velocity above this is ≠ 0 (§4.6.1, §4.6.2).
    ///
    /// Speed above which the object counts as moving, m/s.
    #[param(unit = "m/s")]
    #[serde(deserialize_with = "check::positive")]
    pub moving_speed: f64,
    /// Normal force above which the robot carries the weight: the 'sign' of
    /// §4.6.1/§4.6.3.
    ///
    /// Normal force above which the weight counts as carried by the robot, N.
    #[param(unit = "N", range = "finite")]
    #[serde(deserialize_with = "check::finite")]
    pub carried_force: f64,
    /// Perpendicular force marking contact with a cavity wall (§4.6.2, §4.6.4).
    ///
    /// Perpendicular force above which a cavity wall counts as touched, N.
    #[param(unit = "N")]
    #[serde(deserialize_with = "check::positive")]
    pub wall_force: f64,
    /// Samples a force state must hold.
    ///
    /// Samples a force state must hold before it counts.
    #[param(unit = "samples", range = "1 or more")]
    #[serde(deserialize_with = "check::at_least_one")]
    pub debounce: usize,
    /// CUSUM on the free-space residual beyond `bound` (the sensor's noise
    /// bound) confirming a contact once it passes `alarm`; None: level
    /// thresholds only (the thesis).
    ///
    /// The free-space residual test; `None` (the thesis) uses the level
    /// thresholds alone.
    #[param(
        unit = "(N, N·s)",
        range = "None, or Some((bound: (0, inf), alarm: (0, inf)))"
    )]
    pub departure: Option<Departure>,
}

/// The CUSUM test on the free-space residual ([`RemoteTransitionConfig::departure`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Departure {
    /// ν: the residual the free-space model leaves in free motion, the
    /// sensor's noise bound; only the residual beyond it accumulates, N.
    #[serde(deserialize_with = "check::positive")]
    pub bound: f64,
    /// h: the accumulated excess ∫(|r| − ν)⁺ dt that confirms a departure,
    /// N·s (3 ms at 1 N beyond the bound for 0.003).
    #[serde(deserialize_with = "check::positive")]
    pub alarm: f64,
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
            departure: None,
        }
    }
}

/// A one-sided CUSUM statistic, S ← max(0, S + (x − ν) dt), alarmed past h.
#[derive(Clone, Copy, Debug, Default)]
struct Cusum {
    sum: f64,
}

impl Cusum {
    /// Adds one sample `x` (N) of `dt` s; true once the sum is past `h`.
    fn update(&mut self, x: f64, test: &Departure, dt: f64) -> bool {
        self.sum = (self.sum + (x - test.bound) * dt).max(0.0);
        self.sum > test.alarm
    }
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
pub const MAX_SURFACES: usize = 32;

/// The remote transition detector.
pub struct RemoteTransition {
    c: RemoteTransitionConfig,
    free: SubmodelId,
    regime: Regime,
    /// Whether the robot carries the weight against each surface's normal, by object.
    carried: [Debounced; MAX_SURFACES],
    walls: Debounced,
    /// The residual's departure along each surface's normal, by object.
    pressed: [Cusum; MAX_SURFACES],
    /// The residual's departure in any direction (cavities).
    departed: Cusum,
    /// Tick length, s.
    dt: f64,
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
            pressed: [Cusum::default(); MAX_SURFACES],
            departed: Cusum::default(),
            dt: 1.0 / args.rate_hz,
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
        let found = self.transition(input);
        if found.is_some() {
            // Evidence of the last regime is no evidence of the next one (a
            // free model that runs on in contact accumulates a large sum).
            self.departed = Cusum::default();
            self.pressed = [Cusum::default(); MAX_SURFACES];
        }
        found
    }
}

impl RemoteTransition {
    /// The regime's transition this tick, if any.
    fn transition(&mut self, input: &DetectorInput<'_>) -> Option<Detection> {
        let p = input.position;
        let v = input.velocity;
        let f = input.wrench.force;
        let lateral_force = (f.x * f.x + f.y * f.y).sqrt();
        let touching_walls = self.walls.update(lateral_force > self.c.wall_force);
        // Without a residual (the free model not running) nothing accumulates.
        let residual = input.free_residual.filter(|_| self.c.departure.is_some());
        let departed = match (residual, self.c.departure) {
            (Some(r), Some(test)) => self.departed.update(r.norm(), &test, self.dt),
            _ => {
                self.departed = Cusum::default();
                false
            }
        };
        // Every surface's force state is updated once per tick, whatever the regime.
        let mut carried = [true; MAX_SURFACES];
        let mut pressed = [false; MAX_SURFACES];
        for o in input.map {
            let i = o.object as usize;
            if let (Geometry::Plane(plane), Some(slot)) = (&o.geometry, self.carried.get_mut(i)) {
                // Free, the robot's force along a face's normal is the weight's
                // share m g n_z: the level test of a table (`carried_force`)
                // becomes, on a wall, pressing into it past `wall_force`.
                let level = plane.normal.z.clamp(0.0, 1.0);
                let threshold = self.c.carried_force * level - self.c.wall_force * (1.0 - level);
                carried[i] = slot.update(f.dot(&plane.normal) > threshold);
                // The support takes load: less force along the normal than predicted.
                pressed[i] = match (residual, self.c.departure) {
                    (Some(r), Some(test)) => {
                        self.pressed[i].update(-r.dot(&plane.normal), &test, self.dt)
                    }
                    _ => {
                        self.pressed[i] = Cusum::default();
                        false
                    }
                };
            }
        }
        // A regime whose object left the map (merged into another, or a
        // learned surface absorbed as a cavity's floor or rim) has nothing
        // left to be left by: the object is free of it, and may be on
        // another object this very tick.
        let gone = match self.regime {
            Regime::Free => None,
            Regime::Surface(object, _) | Regime::Cavity(object, _) => (!input
                .map
                .iter()
                .any(|o| o.object == object && o.geometry != Geometry::Free))
            .then_some(self.regime),
        };
        if let Some(was) = gone {
            self.regime = Regime::Free;
            let entered = self.entry(input, &carried, &pressed, touching_walls, departed);
            return entered.or_else(|| {
                let transition = match was {
                    Regime::Cavity(..) => Transition::CavityToFree,
                    _ => Transition::SurfaceToFree,
                };
                Some(self.detection(input, self.free, None, transition))
            });
        }
        match self.regime {
            Regime::Free => self.entry(input, &carried, &pressed, touching_walls, departed),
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
                // Off the face: beyond its bounds, above its band, or below
                // it by the band (over its edge, as off a pocket's rim
                // into the pocket).
                let off = !plane.within_bounds(&p)
                    || plane.local_position(&p).z.abs() > self.c.surface_band;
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

    /// From free space, the first map object whose entry conditions of
    /// Table 4.2 hold this tick, entered.
    fn entry(
        &mut self,
        input: &DetectorInput<'_>,
        carried: &[bool; MAX_SURFACES],
        pressed: &[bool; MAX_SURFACES],
        touching_walls: bool,
        departed: bool,
    ) -> Option<Detection> {
        let p = input.position;
        let v = input.velocity;
        for o in input.map {
            match &o.geometry {
                Geometry::Plane(plane) => {
                    let carried = carried.get(o.object as usize).copied().unwrap_or(true);
                    let pressed = pressed.get(o.object as usize).copied().unwrap_or(false);
                    let near = plane.within_bounds(&p)
                        && plane.local_position(&p).z.abs() < self.c.surface_band;
                    let still = v.dot(&plane.normal).abs() < self.c.still_speed;
                    if near && still && (!carried || pressed) {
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
                    let in_column = c.in_column(&p, self.c.surface_band);
                    let still = (v.x * v.x + v.y * v.y).sqrt() < self.c.still_speed;
                    if below && in_column && still && (touching_walls || departed) {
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
}

mmt_framework::register_plugin!(
    DetectorFamily,
    "remote_transition",
    RemoteTransition,
    "remote transition detector: position, velocity and force evidence of Table 4.2 (§4.6, §5.3.4)"
);

#[cfg(test)]
#[path = "remote_tests.rs"]
mod tests;
