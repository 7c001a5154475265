//! The `world` section: the objects of the remote environment, their assigned
//! submodels and true physics, and the grasped object (DESIGN §6-§7). The
//! proactive system's map is derived from it (§5.3.5, §6.2).

use super::check;
use super::solid::Solid;
use crate::geometry::{face_tangent, support_distance, Cavity, Geometry, Plane};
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// A slab whose contact face is a bounded planar surface (3DOF, §4.3):
    /// a table (the default normal, up), a wall (a horizontal normal) or a
    /// slope (a tilted one).
    Surface {
        /// Centre of the contact face (`face_centre` is the same field).
        #[serde(alias = "face_centre", deserialize_with = "check::finite_vec3")]
        top_centre: [f64; 3],
        /// Extent of the face along its edges: first along the face's
        /// horizontal edge `ẑ × normal` (world x for a horizontal face),
        /// turned by `yaw`, then across it (up a wall or a slope).
        #[serde(deserialize_with = "check::positive_vec2")]
        size: [f64; 2],
        /// Thickness behind the face, along −normal.
        #[serde(deserialize_with = "check::positive")]
        thickness: f64,
        /// Outward normal of the face, world frame (any length; stored as a
        /// unit vector). Up by default.
        #[serde(default = "up", deserialize_with = "check::direction")]
        normal: [f64; 3],
        /// Rotation of the face about its normal, rad (a table turned on
        /// the floor).
        #[serde(default, deserialize_with = "check::finite")]
        yaw: f64,
    },
    /// A block with a vertical pocket open at its top face (1DOF, §4.5;
    /// thesis: a 100 mm cube with an 82x82x30 mm pocket).
    CavityBlock {
        /// Centre of the block's bottom face.
        #[serde(deserialize_with = "check::finite_vec3")]
        base_centre: [f64; 3],
        /// Block size along its own x, y and z.
        #[serde(deserialize_with = "check::positive_vec3")]
        size: [f64; 3],
        /// Pocket size along the block's x, y and its depth, centred in the top face.
        #[serde(deserialize_with = "check::positive_vec3")]
        pocket: [f64; 3],
        /// Rotation of the block about world z, rad.
        #[serde(default, deserialize_with = "check::finite")]
        yaw: f64,
    },
}

fn up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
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

/// The grasped object and the gripper below the F/T sensor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// The volume the object fills: the slab behind a surface's face, or
    /// the whole block of a cavity (its pocket included).
    pub fn solid(&self) -> Solid {
        match *self {
            Shape::Surface {
                top_centre,
                size,
                thickness,
                normal,
                yaw,
            } => {
                let n = Vec3::from(normal);
                let t = face_tangent(&n, yaw);
                Solid {
                    centre: Vec3::from(top_centre) - n * (thickness / 2.0),
                    axes: [t, n.cross(&t), n],
                    half: Vec3::new(size[0] / 2.0, size[1] / 2.0, thickness / 2.0),
                }
            }
            Shape::CavityBlock {
                base_centre,
                size,
                yaw,
                ..
            } => {
                let (s, c) = yaw.sin_cos();
                Solid {
                    centre: Vec3::from(base_centre) + Vec3::z() * (size[2] / 2.0),
                    axes: [Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0), Vec3::z()],
                    half: Vec3::from(size) / 2.0,
                }
            }
        }
    }

    /// Axis-aligned bounds `(min, max)`, world frame, m.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        self.solid().bounds()
    }

    /// True when two shapes share volume (touching faces do not count).
    pub fn overlaps(&self, other: &Shape) -> bool {
        self.solid().penetration(&other.solid()) > 1e-9
    }

    /// The constraint geometry for the grasped object's centre.
    pub fn geometry(&self, grasped: &Grasped) -> Geometry {
        let half = grasped.size / 2.0;
        match *self {
            Shape::Surface {
                top_centre,
                size,
                normal,
                yaw,
                ..
            } => {
                let n = Vec3::from(normal);
                Geometry::Plane(Plane::oriented(
                    Vec3::from(top_centre) + n * support_distance(&n, half),
                    n,
                    yaw,
                    Vec2::new(size[0] / 2.0, size[1] / 2.0),
                ))
            }
            Shape::CavityBlock {
                base_centre,
                size,
                pocket,
                yaw,
            } => {
                let top = base_centre[2] + size[2];
                // The object keeps the world's orientation: across a turned
                // pocket it is as wide as its support along the pocket's axes.
                let width = half * (yaw.cos().abs() + yaw.sin().abs());
                Geometry::Cavity(Cavity {
                    centre: Vec2::new(base_centre[0], base_centre[1]),
                    clearance: Vec2::new(
                        (pocket[0] / 2.0 - width).max(0.0),
                        (pocket[1] / 2.0 - width).max(0.0),
                    ),
                    top: top + half,
                    floor: top - pocket[2] + half,
                    yaw,
                })
            }
        }
    }

    /// The distance from the robot base (the world origin) to the nearest
    /// place the grasped object's centre can touch this shape at, m: the
    /// nearest point of a surface's contact rectangle, or of a pocket's
    /// column (rim to floor).
    pub fn nearest_contact(&self, grasped: &Grasped) -> f64 {
        match self.geometry(grasped) {
            Geometry::Plane(plane) => {
                // The rectangle's nearest point to the origin, in its own frame.
                let l = plane.local_position(&Vec3::zeros());
                let near = Vec3::new(
                    l.x.clamp(-plane.half_extents.x, plane.half_extents.x),
                    l.y.clamp(-plane.half_extents.y, plane.half_extents.y),
                    0.0,
                );
                (plane.origin + plane.to_world(&near)).norm()
            }
            Geometry::Cavity(c) => {
                let o = c.offset(&Vec3::zeros());
                let near = Vec3::new(
                    o.x.clamp(-c.clearance.x, c.clearance.x),
                    o.y.clamp(-c.clearance.y, c.clearance.y),
                    0.0,
                );
                let lateral = c.to_world(&near);
                let z = 0f64.clamp(c.floor, c.top);
                Vec3::new(c.centre.x + lateral.x, c.centre.y + lateral.y, z).norm()
            }
            Geometry::Free => 0.0,
        }
    }

    /// Width of the grasped cube of edge `size` across the pocket's axes, m
    /// (its edge when the block is not turned); None for a surface.
    pub fn object_width_in_pocket(&self, size: f64) -> Option<f64> {
        match *self {
            Shape::CavityBlock { yaw, .. } => Some(size * (yaw.cos().abs() + yaw.sin().abs())),
            Shape::Surface { .. } => None,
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
