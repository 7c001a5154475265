//! A given object moved onto the one touched: how touch corrects a wrong
//! map rather than doubling its objects.

use crate::geometry::{Cavity, Plane};

/// A given surface moved onto the one touched: the fitted normal and
/// height, the given extents (touch sees only the part stroked).
pub(super) fn corrected(given: &Plane, fitted: &Plane) -> Plane {
    let n = fitted.normal;
    let t = given.tangent - n * n.dot(&given.tangent);
    let tangent = if t.norm() > 1e-9 {
        t.normalize()
    } else {
        fitted.tangent
    };
    let origin = given.origin - n * fitted.local_position(&given.origin).z;
    Plane {
        origin,
        normal: n,
        tangent,
        half_extents: given.half_extents,
    }
}

/// A given cavity moved onto the walls touched: the fitted column; its
/// depth moved with the floor when the floor was felt, else the given one
/// (touch does not find a rim, and a given map knows it).
pub(super) fn corrected_cavity(given: &Cavity, fitted: &Cavity, floor_felt: bool) -> Cavity {
    let shift = if floor_felt {
        fitted.floor - given.floor
    } else {
        0.0
    };
    Cavity {
        centre: fitted.centre,
        clearance: fitted.clearance,
        top: given.top + shift,
        floor: given.floor + shift,
        yaw: given.yaw,
    }
}
