//! `system.map`: where the map comes from and whether it is learned.

use serde::{Deserialize, Serialize};

/// `system.map` (design §7): the map the run begins with, its errors, and
/// learning from touch. The default is the thesis's: the world's geometry,
/// exact, never changed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MapConfig {
    /// The map the run begins with.
    pub prior: Prior,
    /// Errors of the given map: each shifts one world object's entry of the
    /// map (never the simulated world itself), so that a run can be tested
    /// against an imperfect reconstruction (design §7).
    pub errors: Vec<MapError>,
    /// A perceived map (`prior: World` only): each object's pose and size
    /// drawn once per run, seeded by `run.seed`, with these σs
    /// ([`super::Perception`]), before `errors` apply.
    pub perception: Option<super::Perception>,
    /// Learning on the remote site; `None`: the map stays as it began.
    pub learn: Option<Learning>,
}

impl MapConfig {
    /// True when the remote site learns the map.
    pub fn learned(&self) -> bool {
        self.learn.is_some()
    }
}

/// The map a run begins with.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub enum Prior {
    /// The world's objects, each with its submodel (the thesis, §6.2).
    #[default]
    World,
    /// Nothing: free space only, until contact teaches otherwise.
    Empty,
}

/// One wrong entry of a given map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapError {
    /// The world object's id.
    pub object: String,
    /// How far its map entry lies from the object, world frame, m.
    pub offset: (f64, f64, f64),
}

/// How the remote site learns the map from contact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Learning {
    /// The submodel (its id in `system.submodels`) a learned planar surface
    /// is assigned.
    pub surface: String,
    /// The submodel a learned cavity is assigned. A contact whose support
    /// pushes sideways is a cavity's wall when this is set, and a wall (a
    /// planar surface facing sideways) when it is not: one touch cannot
    /// tell a pocket's wall from a wall.
    #[serde(default)]
    pub cavity: Option<String>,
    /// Support force above which the object counts as touching something,
    /// N: the robot's force less what free space would take (the free
    /// submodel's mass under gravity and acceleration).
    #[serde(default = "default_contact_force")]
    pub contact_force: f64,
    /// Ticks a contact (or its end) must hold before it counts.
    #[serde(default = "default_debounce")]
    pub debounce: usize,
    /// How far a learned surface's bounds reach beyond the points touched,
    /// m: a revisit beside the stroke that taught it is still on it.
    #[serde(default = "default_margin")]
    pub margin: f64,
    /// How far from a given map's surface a contact may lie and still
    /// correct it rather than start a new one, m.
    #[serde(default = "default_correction")]
    pub correction: f64,
}

/// Free-space support reads below 0.3 N on the simulated rig (the mass
/// estimate's error under the stroke's acceleration); a pocket's wall the
/// map already holds is met by about 1 N, since the local model stops the
/// operator's push where the wall is.
fn default_contact_force() -> f64 {
    0.8
}
fn default_debounce() -> usize {
    20
}
fn default_margin() -> f64 {
    0.05
}
fn default_correction() -> f64 {
    0.05
}

impl Learning {
    /// What is wrong with the learning settings' values, if anything, with
    /// the field named.
    pub fn problem(&self) -> Option<String> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.contact_force) {
            return Some(format!(
                "system.map.learn.contact_force: {} is out of range: allowed (0, inf) N",
                self.contact_force
            ));
        }
        if self.debounce == 0 || self.debounce > 10_000 {
            return Some(format!(
                "system.map.learn.debounce: {} is out of range: allowed 1 to 10000 ticks",
                self.debounce
            ));
        }
        for (name, v) in [("margin", self.margin), ("correction", self.correction)] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Some(format!(
                    "system.map.learn.{name}: {v} is out of range: allowed [0, 1] m"
                ));
            }
        }
        None
    }
}

impl MapConfig {
    /// The map the run of `seed` begins with: the world's objects (each
    /// with its submodel, resolved by `submodel_index`) as its perception
    /// draws them, each moved by its error; or nothing.
    pub fn prior(
        &self,
        world: &crate::world::World,
        seed: u64,
        submodel_index: impl Fn(&str) -> Option<crate::plugin::SubmodelId>,
    ) -> Vec<crate::plugin::MapObject> {
        use crate::geometry::Geometry;
        if self.prior == Prior::Empty {
            return Vec::new();
        }
        let mut map = match &self.perception {
            Some(p) => p.perceived(world, seed).map(submodel_index),
            None => world.map(submodel_index),
        };
        for e in &self.errors {
            let Some(i) = world.objects.iter().position(|o| o.id == e.object) else {
                continue; // the loader refuses an unknown id
            };
            let (x, y, z) = e.offset;
            let Some(m) = map.iter_mut().find(|m| m.object as usize == i) else {
                continue;
            };
            match &mut m.geometry {
                Geometry::Plane(p) => p.origin += crate::signals::Vec3::new(x, y, z),
                Geometry::Cavity(c) => {
                    c.centre += crate::signals::Vec2::new(x, y);
                    c.top += z;
                    c.floor += z;
                }
                Geometry::Free => {}
            }
        }
        map
    }
}
