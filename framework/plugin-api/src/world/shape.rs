//! The geometry of a fixed object of the world: its contact face or its
//! pocket, the volume it fills, the boxes it is built of (design §6).

use super::grasped::Grasped;
use super::solid::Solid;
use crate::check;
use crate::geometry::{face_tangent, support_distance, Cavity, Geometry, Plane};
use crate::signals::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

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

    /// The solid boxes the object is built of, world frame: the slab of a
    /// surface, or a cavity block's floor and four walls around its pocket.
    /// The simulated rig makes one collider of each, and the log draws
    /// them.
    pub fn parts(&self) -> Vec<Solid> {
        let block = self.solid();
        match *self {
            Shape::Surface { .. } => vec![block],
            Shape::CavityBlock {
                base_centre,
                size,
                pocket,
                ..
            } => {
                let floor = size[2] - pocket[2];
                let wx = (size[0] - pocket[0]) / 2.0;
                let wy = (size[1] - pocket[1]) / 2.0;
                let zw = floor + pocket[2] / 2.0;
                // Centre and full size of each part, in the block's frame
                // (the centre of its bottom face at the origin).
                let parts = [
                    ([0.0, 0.0, floor / 2.0], [size[0], size[1], floor]),
                    ([(pocket[0] + wx) / 2.0, 0.0, zw], [wx, size[1], pocket[2]]),
                    ([-(pocket[0] + wx) / 2.0, 0.0, zw], [wx, size[1], pocket[2]]),
                    (
                        [0.0, (pocket[1] + wy) / 2.0, zw],
                        [pocket[0], wy, pocket[2]],
                    ),
                    (
                        [0.0, -(pocket[1] + wy) / 2.0, zw],
                        [pocket[0], wy, pocket[2]],
                    ),
                ];
                let base = Vec3::from(base_centre);
                parts
                    .iter()
                    .map(|(centre, full)| Solid {
                        centre: base
                            + block.axes[0] * centre[0]
                            + block.axes[1] * centre[1]
                            + block.axes[2] * centre[2],
                        axes: block.axes,
                        half: Vec3::from(*full) / 2.0,
                    })
                    .collect()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cavity_block_is_a_floor_and_four_walls_that_fill_it_but_the_pocket() {
        let shape = Shape::CavityBlock {
            base_centre: [0.5, 0.1, 0.2],
            size: [0.1, 0.12, 0.1],
            pocket: [0.082, 0.09, 0.03],
            yaw: 0.3,
        };
        let parts = shape.parts();
        assert_eq!(parts.len(), 5);
        let volume: f64 = parts.iter().map(|p| 8.0 * p.half.product()).sum();
        let expected = 0.1 * 0.12 * 0.1 - 0.082 * 0.09 * 0.03;
        assert!((volume - expected).abs() < 1e-12, "{volume} vs {expected}");
        // The floor's top is the pocket's bottom, and no part sticks out of
        // the block.
        let block = shape.solid();
        assert!((parts[0].centre.z + parts[0].half.z - (0.2 + 0.07)).abs() < 1e-12);
        for p in &parts {
            assert!(block.penetration(p) >= p.half.min() * 2.0 - 1e-12);
        }
    }
}
