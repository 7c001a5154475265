//! Geometry a submodel is placed on: the planar surface of the 3DOF submodel
//! (§4.3.2, the bounded plane π of §5.3.2) and the cavity of the 1DOF submodel
//! (§4.5.2). All positions are of the grasped object's centre, world frame.
//!
//! A plane may face any way (a table, a wall, a slope); a cavity's axis is
//! world z, its pocket turned by a yaw about it. The grasped object keeps
//! its orientation aligned with the world (§6.1), so on a tilted plane it
//! rests on an edge: the plane of its centre lies `half · (|n_x| + |n_y| +
//! |n_z|)` off the face ([`support_distance`]).

use crate::signals::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// A bounded planar surface (§4.3.2): the contact plane for the object's
/// centre, with the surface frame (x along `tangent`, z along `normal`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// Centre of the bounded plane, world frame, m. Its height along `normal`
    /// is where the grasped object's centre sits when the object rests on it.
    pub origin: Vec3,
    /// Outward unit normal (surface z), world frame.
    pub normal: Vec3,
    /// Unit tangent (surface x), world frame, orthogonal to `normal`.
    pub tangent: Vec3,
    /// Half extents of the plane's bounds along surface x and y, m
    /// (`a_u < x < a_l`, `b_u < y < b_l` of eq. 5.2-5.3).
    pub half_extents: Vec2,
}

/// How far the centre of a world-aligned cube of half edge `half` lies off
/// a face of unit normal `normal` when the cube rests on it, m: the cube's
/// support distance along the normal.
pub fn support_distance(normal: &Vec3, half: f64) -> f64 {
    half * (normal.x.abs() + normal.y.abs() + normal.z.abs())
}

/// The surface tangent (surface x) of a face of unit normal `normal` turned
/// by `yaw` about it: the face's horizontal edge `ẑ × n` (world x for a
/// horizontal face), rotated by `yaw`, rad, right-handed about the normal.
pub fn face_tangent(normal: &Vec3, yaw: f64) -> Vec3 {
    let level = Vec3::z().cross(normal);
    let t = if level.norm() < 1e-9 {
        // A horizontal face (or a ceiling): world x, as the thesis's table.
        Vec3::x()
    } else {
        level.normalize()
    };
    t * yaw.cos() + normal.cross(&t) * yaw.sin()
}

impl Plane {
    /// The plane of a face through `origin` with unit `normal`, its tangent
    /// from [`face_tangent`] with `yaw`.
    pub fn oriented(origin: Vec3, normal: Vec3, yaw: f64, half_extents: Vec2) -> Self {
        Plane {
            origin,
            normal,
            tangent: face_tangent(&normal, yaw),
            half_extents,
        }
    }

    /// A horizontal plane (normal +z, tangent +x) at `origin`.
    pub fn horizontal(origin: Vec3, half_extents: Vec2) -> Self {
        Plane {
            origin,
            normal: Vec3::z(),
            tangent: Vec3::x(),
            half_extents,
        }
    }

    /// Surface y axis, `normal × tangent`.
    pub fn bitangent(&self) -> Vec3 {
        self.normal.cross(&self.tangent)
    }

    /// A world vector expressed in the surface frame.
    pub fn to_surface(&self, v: &Vec3) -> Vec3 {
        Vec3::new(
            v.dot(&self.tangent),
            v.dot(&self.bitangent()),
            v.dot(&self.normal),
        )
    }

    /// A surface-frame vector expressed in the world frame.
    pub fn to_world(&self, v: &Vec3) -> Vec3 {
        self.tangent * v.x + self.bitangent() * v.y + self.normal * v.z
    }

    /// Position relative to the origin in the surface frame, m.
    pub fn local_position(&self, p: &Vec3) -> Vec3 {
        self.to_surface(&(p - self.origin))
    }

    /// True when the projection of `p` lies inside the plane's bounds.
    pub fn within_bounds(&self, p: &Vec3) -> bool {
        let l = self.local_position(p);
        l.x.abs() < self.half_extents.x && l.y.abs() < self.half_extents.y
    }
}

/// A vertical cavity (§4.5.2: its axis is the world z axis), described by the
/// space the grasped object's centre can occupy inside it. The **pocket
/// frame** is the world frame turned by `yaw` about z: its x and y are
/// across the pocket's walls.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cavity {
    /// Centre of the pocket in the horizontal plane, world x and y, m.
    pub centre: Vec2,
    /// Lateral free travel of the object's centre from the axis before it
    /// touches a wall, per axis, m (pocket half size minus object half size).
    pub clearance: Vec2,
    /// Height of the object's centre at which the object leaves the cavity
    /// (the cavity's upper limit, §4.6.2), m.
    pub top: f64,
    /// Height of the object's centre when the object touches the floor, m.
    pub floor: f64,
    /// Rotation of the pocket about world z, rad (0: walls across world x
    /// and y, as the thesis's block).
    #[serde(default)]
    pub yaw: f64,
}

impl Cavity {
    /// A world vector in the pocket frame (rotated by −yaw about z).
    pub fn to_pocket(&self, v: &Vec3) -> Vec3 {
        let (s, c) = self.yaw.sin_cos();
        Vec3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
    }

    /// A pocket-frame vector in the world frame.
    pub fn to_world(&self, v: &Vec3) -> Vec3 {
        let (s, c) = self.yaw.sin_cos();
        Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
    }

    /// Where `p` is across the pocket from its axis, pocket frame, m.
    pub fn offset(&self, p: &Vec3) -> Vec2 {
        let d = self.to_pocket(&Vec3::new(p.x - self.centre.x, p.y - self.centre.y, 0.0));
        Vec2::new(d.x, d.y)
    }

    /// True when `p` is over the pocket's column widened by `slack` on each
    /// side, at any height.
    pub fn in_column(&self, p: &Vec3, slack: f64) -> bool {
        let d = self.offset(p);
        d.x.abs() <= self.clearance.x + slack && d.y.abs() <= self.clearance.y + slack
    }

    /// True when `p` is inside the cavity's column, between floor and upper limit.
    pub fn contains(&self, p: &Vec3) -> bool {
        self.in_column(p, 0.0) && p.z < self.top && p.z >= self.floor
    }
}

/// Where a submodel is valid and where it was engaged: its geometry and the
/// anchor position `p0` at which it was detected (§5.3.2 "input three").
///
/// What it holds, per geometry of the map object the submodel is assigned
/// to (`world.objects[].submodel`):
///
/// | geometry | `geometry` | use it for |
/// |---|---|---|
/// | none (free space, or a system without a map) | [`Geometry::Free`] | nothing constrains the object; [`Placement::plane`] is the horizontal plane through the anchor |
/// | `Surface` | [`Geometry::Plane`]: where the object's centre rests on it (`origin`), outward `normal`, `tangent` and half extents, world frame | the surface frame of a friction law ([`Plane::to_surface`], [`Plane::local_position`]) |
/// | `CavityBlock` | [`Geometry::Cavity`]: the pocket's centre (x, y), the object centre's lateral clearance to the walls, its heights at the floor and at the rim | the walls and floor a cavity law pushes against |
///
/// The **anchor** is the object's position (world frame, m) where the
/// submodel was engaged:
/// - on the remote site (what [`crate::plugin::Submodel::regress`] gets):
///   where the run started for the submodel active at the start, and where
///   the remote site handed over to it on its last detection otherwise
///   (`gating: Detected`); under `gating: All` every submodel regresses from
///   the start, anchored there, and, when the map is learned, on the
///   learned object of its own where the robot is once it has been on one;
/// - on the local site (what `environment` and `render` get): the position
///   the switching policy reports with its selection, the object's position
///   at the detection (the model manager) or at the switch (the REE
///   selector). A contact submodel a policy leaves in free space is placed
///   by the local site on the learned object of its own where the object
///   is, when the map is learned and holds one (a policy with no map).
///
/// A submodel whose force depends on a displacement from where it began (a
/// spring, a stick anchor) measures it from `anchor`; a law that depends on
/// the geometry only (Coulomb friction on a plane) ignores it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// The geometry the submodel is constrained by.
    pub geometry: Geometry,
    /// Object position where the submodel was engaged, world frame, m (see above).
    pub anchor: Vec3,
}

impl Placement {
    /// A placement in free space at the origin.
    pub const FREE: Placement = Placement {
        geometry: Geometry::Free,
        anchor: Vec3::new(0.0, 0.0, 0.0),
    };

    /// The plane a planar submodel works in: the placement's own, or (when
    /// it is not placed on a plane) the world's horizontal plane through the
    /// anchor, unbounded.
    pub fn plane(&self) -> Plane {
        match self.geometry {
            Geometry::Plane(p) => p,
            _ => Plane::horizontal(self.anchor, Vec2::new(f64::INFINITY, f64::INFINITY)),
        }
    }
}

/// The geometry kinds a submodel can be placed on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Geometry {
    /// Free space: no constraint (§4.4.2).
    Free,
    /// A bounded planar surface (§4.3.2).
    Plane(Plane),
    /// A vertical cavity (§4.5.2).
    Cavity(Cavity),
}

impl Geometry {
    /// True when an object whose centre is at `at` (world frame, m) is on
    /// this geometry, within `slack` (m): on a plane's face (its centre's
    /// plane, along the normal) inside its bounds, or in a cavity's column
    /// below its upper limit. Free space holds nothing. This is how a site
    /// tells which map object a contact is on when no detector named one.
    pub fn holds(&self, at: &Vec3, slack: f64) -> bool {
        match self {
            Geometry::Plane(p) => p.within_bounds(at) && p.local_position(at).z.abs() < slack,
            Geometry::Cavity(c) => c.in_column(at, slack) && at.z < c.top + slack,
            Geometry::Free => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilted_plane_frame_round_trips() {
        let n = Vec3::new(0.0, -1.0, 1.0).normalize();
        let t = Vec3::x();
        let plane = Plane {
            origin: Vec3::new(0.1, 0.2, 0.3),
            normal: n,
            tangent: t,
            half_extents: Vec2::new(0.2, 0.2),
        };
        let v = Vec3::new(0.3, -0.7, 1.1);
        let back = plane.to_world(&plane.to_surface(&v));
        assert!((back - v).norm() < 1e-12);
        assert!((plane.to_surface(&n) - Vec3::z()).norm() < 1e-12);
        assert!(plane.within_bounds(&plane.origin));
        assert!(!plane.within_bounds(&(plane.origin + t * 0.25)));
    }

    #[test]
    fn cavity_contains_its_column_only() {
        let c = Cavity {
            centre: Vec2::new(0.5, 0.2),
            clearance: Vec2::new(0.001, 0.001),
            top: 0.14,
            floor: 0.11,
            yaw: 0.0,
        };
        assert!(c.contains(&Vec3::new(0.5, 0.2, 0.12)));
        assert!(!c.contains(&Vec3::new(0.5, 0.2, 0.15)));
        assert!(!c.contains(&Vec3::new(0.52, 0.2, 0.12)));
        assert!(!c.contains(&Vec3::new(0.5, 0.2, 0.10)));
    }

    #[test]
    fn a_turned_cavity_is_wide_along_its_own_axes() {
        // 20 mm of clearance along the pocket's x, 1 mm along its y, the
        // pocket turned 90°: wide along world y, narrow along world x.
        let c = Cavity {
            centre: Vec2::new(0.5, 0.2),
            clearance: Vec2::new(0.02, 0.001),
            top: 0.14,
            floor: 0.11,
            yaw: std::f64::consts::FRAC_PI_2,
        };
        assert!(c.contains(&Vec3::new(0.5, 0.215, 0.12)));
        assert!(!c.contains(&Vec3::new(0.515, 0.2, 0.12)));
        let v = Vec3::new(0.3, -0.7, 1.1);
        assert!((c.to_world(&c.to_pocket(&v)) - v).norm() < 1e-12);
    }

    #[test]
    fn face_frames_follow_the_normal() {
        // A wall facing −y: its tangent runs along x and its y is up.
        let wall = Plane::oriented(Vec3::zeros(), -Vec3::y(), 0.0, Vec2::new(0.1, 0.1));
        assert!((wall.tangent - Vec3::x()).norm() < 1e-12);
        assert!((wall.bitangent() - Vec3::z()).norm() < 1e-12);
        // A table turned 90°: its x is world y.
        let table = Plane::oriented(
            Vec3::zeros(),
            Vec3::z(),
            std::f64::consts::FRAC_PI_2,
            Vec2::new(0.1, 0.1),
        );
        assert!((table.tangent - Vec3::y()).norm() < 1e-12);
        // A 15° slope rising along +x: the tangent is level.
        let a = 15f64.to_radians();
        let n = Vec3::new(-a.sin(), 0.0, a.cos());
        let slope = Plane::oriented(Vec3::zeros(), n, 0.0, Vec2::new(0.1, 0.1));
        assert!(slope.tangent.z.abs() < 1e-12 && slope.tangent.dot(&n).abs() < 1e-12);
        assert!((support_distance(&n, 0.04) - 0.04 * (a.sin() + a.cos())).abs() < 1e-12);
    }
}
