//! The `world` section: the objects of the remote environment, their assigned
//! submodels and true physics, and the grasped object (DESIGN §6-§7). The
//! proactive system's map is derived from it (§5.3.5, §6.2).

use super::check;
use crate::geometry::{Cavity, Geometry, Plane};
use crate::plugin::{MapObject, ObjectId, SubmodelId};
use crate::signals::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// The remote world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// Fixed objects (tables, blocks with cavities).
    pub objects: Vec<WorldObject>,
    /// The object held by the gripper.
    pub grasped: Grasped,
    /// Radius around the world origin (the robot base) that the slave can
    /// reach with the object's centre, m (about 0.855 m for a Franka).
    pub robot_reach: f64,
}

/// The Franka Emika Panda's maximum reach, m.
pub const FRANKA_REACH: f64 = 0.855;

/// A fixed object of the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldObject {
    /// Unique name.
    pub id: String,
    /// Id of the submodel (in `system.submodels`) assigned to it.
    pub submodel: String,
    /// Geometry, world frame.
    pub shape: Shape,
    /// True contact friction (for the simulator and for scoring).
    pub friction: Friction,
}

/// Geometry of a fixed object, world frame, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// A slab whose top face is a bounded horizontal surface (3DOF, §4.3).
    Surface {
        /// Centre of the top face.
        top_centre: [f64; 3],
        /// Extent of the top face along x and y.
        #[serde(deserialize_with = "check::positive_vec2")]
        size: [f64; 2],
        /// Thickness below the top face.
        #[serde(deserialize_with = "check::positive")]
        thickness: f64,
    },
    /// A block with a vertical pocket open at its top face (1DOF, §4.5;
    /// thesis: a 100 mm cube with an 82x82x30 mm pocket).
    CavityBlock {
        /// Centre of the block's bottom face.
        base_centre: [f64; 3],
        /// Block size along x, y, z.
        #[serde(deserialize_with = "check::positive_vec3")]
        size: [f64; 3],
        /// Pocket size along x, y and its depth, centred in the top face.
        #[serde(deserialize_with = "check::positive_vec3")]
        pocket: [f64; 3],
    },
}

/// Coulomb friction with a static peak (μs ≥ μk).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Friction {
    /// Static coefficient μs.
    #[serde(deserialize_with = "check::non_negative")]
    pub mu_s: f64,
    /// Kinetic coefficient μk.
    #[serde(deserialize_with = "check::non_negative")]
    pub mu_k: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Friction {
            mu_s: 0.30,
            mu_k: 0.23,
        }
    }
}

/// The grasped object and the gripper below the F/T sensor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Grasped {
    /// Edge of the cube, m.
    #[serde(deserialize_with = "check::positive")]
    pub size: f64,
    /// Object mass, kg.
    #[serde(deserialize_with = "check::positive")]
    pub mass: f64,
    /// Gripper mass below the sensor, kg (B.1).
    #[serde(deserialize_with = "check::non_negative")]
    pub gripper_mass: f64,
}

impl Default for Grasped {
    fn default() -> Self {
        Grasped {
            size: 0.08,
            mass: 0.35,
            gripper_mass: 0.7,
        }
    }
}

impl Shape {
    /// Axis-aligned bounds `(min, max)`, world frame, m.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        match *self {
            Shape::Surface {
                top_centre: [x, y, z],
                size,
                thickness,
            } => (
                [x - size[0] / 2.0, y - size[1] / 2.0, z - thickness],
                [x + size[0] / 2.0, y + size[1] / 2.0, z],
            ),
            Shape::CavityBlock {
                base_centre: [x, y, z],
                size,
                ..
            } => (
                [x - size[0] / 2.0, y - size[1] / 2.0, z],
                [x + size[0] / 2.0, y + size[1] / 2.0, z + size[2]],
            ),
        }
    }

    /// True when two shapes share volume (touching faces do not count).
    pub fn overlaps(&self, other: &Shape) -> bool {
        let ((a0, a1), (b0, b1)) = (self.bounds(), other.bounds());
        (0..3).all(|i| a0[i].max(b0[i]) < a1[i].min(b1[i]) - 1e-9)
    }

    /// The constraint geometry for the grasped object's centre.
    pub fn geometry(&self, grasped: &Grasped) -> Geometry {
        let half = grasped.size / 2.0;
        match *self {
            Shape::Surface {
                top_centre, size, ..
            } => {
                let [x, y, z] = top_centre;
                Geometry::Plane(Plane::horizontal(
                    Vec3::new(x, y, z + half),
                    Vec2::new(size[0] / 2.0, size[1] / 2.0),
                ))
            }
            Shape::CavityBlock {
                base_centre,
                size,
                pocket,
            } => {
                let top = base_centre[2] + size[2];
                Geometry::Cavity(Cavity {
                    centre: Vec2::new(base_centre[0], base_centre[1]),
                    clearance: Vec2::new(
                        ((pocket[0] - grasped.size) / 2.0).max(0.0),
                        ((pocket[1] - grasped.size) / 2.0).max(0.0),
                    ),
                    top: top + half,
                    floor: top - pocket[2] + half,
                })
            }
        }
    }
}

impl World {
    /// The height of the highest face an object pressed down at `(x, y)`
    /// rests on (a pocket's floor inside a pocket), world frame, m; None
    /// where nothing lies below.
    pub fn support_height(&self, x: f64, y: f64) -> Option<f64> {
        self.objects
            .iter()
            .filter_map(|o| match o.shape {
                Shape::Surface {
                    top_centre: [cx, cy, z],
                    size,
                    ..
                } => ((x - cx).abs() <= size[0] / 2.0 && (y - cy).abs() <= size[1] / 2.0)
                    .then_some(z),
                Shape::CavityBlock {
                    base_centre: [cx, cy, z],
                    size,
                    pocket,
                } => {
                    let top = z + size[2];
                    if (x - cx).abs() <= pocket[0] / 2.0 && (y - cy).abs() <= pocket[1] / 2.0 {
                        Some(top - pocket[2])
                    } else if (x - cx).abs() <= size[0] / 2.0 && (y - cy).abs() <= size[1] / 2.0 {
                        Some(top)
                    } else {
                        None
                    }
                }
            })
            .max_by(f64::total_cmp)
    }

    /// The map of §5.3.5: each object with its submodel (resolved by
    /// `submodel_index`, the position of its id in `system.submodels`).
    pub fn map(&self, submodel_index: impl Fn(&str) -> Option<SubmodelId>) -> Vec<MapObject> {
        self.objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| {
                Some(MapObject {
                    object: i as ObjectId,
                    submodel: submodel_index(&o.submodel)?,
                    geometry: o.shape.geometry(&self.grasped),
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_cavity_block_gives_one_millimetre_clearance() {
        let shape = Shape::CavityBlock {
            base_centre: [0.5, 0.3, 0.0],
            size: [0.1, 0.1, 0.1],
            pocket: [0.082, 0.082, 0.03],
        };
        let Geometry::Cavity(c) = shape.geometry(&Grasped::default()) else {
            panic!("not a cavity")
        };
        assert!((c.clearance.x - 0.001).abs() < 1e-12);
        assert!((c.top - 0.14).abs() < 1e-12);
        assert!((c.floor - 0.11).abs() < 1e-12);
    }
}
