//! Geometry a submodel is placed on: the planar surface of the 3DOF submodel
//! (§4.3.2, the bounded plane π of §5.3.2) and the cavity of the 1DOF submodel
//! (§4.5.2). All positions are of the grasped object's centre, world frame.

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

impl Plane {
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
/// space the grasped object's centre can occupy inside it.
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
}

impl Cavity {
    /// True when `p` is inside the cavity's column, between floor and upper limit.
    pub fn contains(&self, p: &Vec3) -> bool {
        (p.x - self.centre.x).abs() <= self.clearance.x
            && (p.y - self.centre.y).abs() <= self.clearance.y
            && p.z < self.top
            && p.z >= self.floor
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
///   the start, anchored there;
/// - on the local site (what `environment` and `render` get): the position
///   the switching policy reports with its selection, the object's position
///   at the detection (the model manager) or at the switch (the REE
///   selector).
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
        };
        assert!(c.contains(&Vec3::new(0.5, 0.2, 0.12)));
        assert!(!c.contains(&Vec3::new(0.5, 0.2, 0.15)));
        assert!(!c.contains(&Vec3::new(0.52, 0.2, 0.12)));
        assert!(!c.contains(&Vec3::new(0.5, 0.2, 0.10)));
    }
}
