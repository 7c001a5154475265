//! The `world` section: the objects of the remote environment, their assigned
//! submodels and true physics, and the grasped object (design §6-§7). The
//! proactive system's map is derived from it (§5.3.5, §6.2).

pub mod grasped;
pub mod scenario;
pub mod shape;
pub mod solid;

pub use grasped::Grasped;
pub use scenario::Scenario;
pub use shape::Shape;

use crate::check;
use crate::geometry::Geometry;
use crate::map::{MapObject, ObjectId, SubmodelId};
use crate::signals::Vec3;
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

/// An empty world: no objects, the default grasped object, a Franka's reach
/// (what a real driver's args carry when nothing simulates the scene).
impl Default for World {
    fn default() -> Self {
        World {
            objects: Vec::new(),
            grasped: Grasped::default(),
            robot_reach: FRANKA_REACH,
        }
    }
}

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

/// Coulomb friction with a static peak (μs ≥ μk).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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

/// Why a push against an object has nothing to push on ([`World::approach`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ApproachError {
    /// No object has that id.
    NoSuchObject,
    /// The object is not a surface (a cavity block).
    NotASurface,
    /// Moved along the normal, the object would miss the face.
    OffTheFace,
}

impl std::fmt::Display for ApproachError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ApproachError::NoSuchObject => "no object of world.objects has that id",
            ApproachError::NotASurface => "it is not a Surface",
            ApproachError::OffTheFace => "moved straight toward it, the object would miss its face",
        })
    }
}

/// Steepest face, as the z of its unit normal, that an object pressed
/// straight down rests on: about 78°, past which a face is a wall.
const LEVEL_ENOUGH: f64 = 0.2;

impl World {
    /// The height of the grasped object's centre where it rests when
    /// pressed straight down at `(x, y)`: on the highest face below (a
    /// pocket's floor inside a pocket; a slope where it lies), world frame,
    /// m; None where nothing lies below.
    pub fn rest_height(&self, x: f64, y: f64) -> Option<f64> {
        let half = self.grasped.size / 2.0;
        self.objects
            .iter()
            .filter_map(|o| match (o.shape, o.shape.geometry(&self.grasped)) {
                (Shape::Surface { .. }, Geometry::Plane(plane)) => {
                    let n = plane.normal;
                    if n.z < LEVEL_ENOUGH {
                        return None;
                    }
                    // The height at (x, y) of the plane the object's centre rests on.
                    let z = plane.origin.z
                        - (n.x * (x - plane.origin.x) + n.y * (y - plane.origin.y)) / n.z;
                    let l = plane.local_position(&Vec3::new(x, y, z));
                    (l.x.abs() <= plane.half_extents.x && l.y.abs() <= plane.half_extents.y)
                        .then_some(z)
                }
                (
                    Shape::CavityBlock {
                        base_centre: [cx, cy, z],
                        size,
                        pocket,
                        yaw,
                    },
                    _,
                ) => {
                    let top = z + size[2];
                    let (s, c) = yaw.sin_cos();
                    let (dx, dy) = (x - cx, y - cy);
                    let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
                    if u.abs() <= pocket[0] / 2.0 && v.abs() <= pocket[1] / 2.0 {
                        Some(top - pocket[2] + half)
                    } else if u.abs() <= size[0] / 2.0 && v.abs() <= size[1] / 2.0 {
                        Some(top + half)
                    } else {
                        None
                    }
                }
                _ => None,
            })
            .max_by(f64::total_cmp)
    }

    /// Where a push against surface `object` from `from` touches it: the
    /// object's centre moved along the face's normal onto the plane it
    /// rests against, and the outward normal (world frame, m).
    pub fn approach(&self, object: &str, from: Vec3) -> Result<(Vec3, Vec3), ApproachError> {
        let o = self
            .objects
            .iter()
            .find(|o| o.id == object)
            .ok_or(ApproachError::NoSuchObject)?;
        let Geometry::Plane(plane) = o.shape.geometry(&self.grasped) else {
            return Err(ApproachError::NotASurface);
        };
        let n = plane.normal;
        let touch = from - n * plane.local_position(&from).z;
        let l = plane.local_position(&touch);
        if l.x.abs() > plane.half_extents.x || l.y.abs() > plane.half_extents.y {
            return Err(ApproachError::OffTheFace);
        }
        Ok((touch, n))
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

/// The thesis lab's table and cavity block (`environments/thesis/lab.ron`,
/// §6.1), written out for tests that need a world without the loader.
pub fn thesis_lab() -> World {
    World {
        objects: vec![
            WorldObject {
                id: "table".into(),
                submodel: "table".into(),
                shape: Shape::Surface {
                    top_centre: [0.5, 0.0, 0.0],
                    size: [0.8, 0.6],
                    thickness: 0.04,
                    normal: [0.0, 0.0, 1.0],
                    yaw: 0.0,
                },
                friction: Default::default(),
            },
            WorldObject {
                id: "block".into(),
                submodel: "cavity".into(),
                shape: Shape::CavityBlock {
                    base_centre: [0.55, 0.2, 0.0],
                    size: [0.1, 0.1, 0.1],
                    pocket: [0.082, 0.082, 0.03],
                    yaw: 0.0,
                },
                friction: Default::default(),
            },
        ],
        grasped: Grasped::default(),
        robot_reach: Default::default(),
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
            yaw: 0.0,
        };
        let Geometry::Cavity(c) = shape.geometry(&Grasped::default()) else {
            panic!("not a cavity")
        };
        assert!((c.clearance.x - 0.001).abs() < 1e-12);
        assert!((c.top - 0.14).abs() < 1e-12);
        assert!((c.floor - 0.11).abs() < 1e-12);
    }

    #[test]
    fn a_turned_block_beside_a_table_overlaps_it_only_when_its_corner_reaches() {
        let table = Shape::Surface {
            top_centre: [0.5, 0.0, 0.0],
            size: [0.8, 0.6],
            thickness: 0.04,
            normal: [0.0, 0.0, 1.0],
            yaw: 0.0,
        };
        let block = |y: f64, yaw: f64| Shape::Surface {
            top_centre: [0.5, y, 0.1],
            size: [0.2, 0.2],
            thickness: 0.2,
            normal: [0.0, 0.0, 1.0],
            yaw,
        };
        assert!(!table.overlaps(&block(0.40, 0.0)), "touching faces");
        assert!(table.overlaps(&block(0.42, std::f64::consts::FRAC_PI_4)));
        assert!(!table.overlaps(&block(0.45, std::f64::consts::FRAC_PI_4)));
    }

    #[test]
    fn pressed_down_the_object_rests_on_the_highest_face_below() {
        let a = 15f64.to_radians();
        let world = World {
            objects: vec![WorldObject {
                id: "slope".into(),
                submodel: "table".into(),
                shape: Shape::Surface {
                    top_centre: [0.5, 0.0, 0.1],
                    size: [0.3, 0.3],
                    thickness: 0.03,
                    normal: [-a.sin(), 0.0, a.cos()],
                    yaw: 0.0,
                },
                friction: Friction::default(),
            }],
            grasped: Grasped::default(),
            robot_reach: FRANKA_REACH,
        };
        // The slope rises along +x: 50 mm further up it, higher by tan 15°.
        let (h0, h1) = (
            world.rest_height(0.5, 0.0).unwrap(),
            world.rest_height(0.55, 0.0).unwrap(),
        );
        assert!((h1 - h0 - 0.05 * a.tan()).abs() < 1e-12);
        assert!(world.rest_height(0.8, 0.0).is_none(), "past its upper edge");
    }
}
