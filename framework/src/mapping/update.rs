//! The local site's side of a learned map: each update a report carries
//! applied to its copy of the map.

use crate::geometry::Geometry;
use crate::map::MapObject;

/// Applies a map update from a report to the local site's `map`, which
/// holds at most `capacity` objects: replaced by id, added, or (as
/// `Geometry::Free`) removed. Allocates nothing within the capacity.
pub fn apply_update(map: &mut Vec<MapObject>, update: &MapObject, capacity: usize) {
    let at = map.iter().position(|m| m.object == update.object);
    match (at, update.geometry) {
        (Some(i), Geometry::Free) => {
            map.remove(i);
        }
        (Some(i), _) => map[i] = *update,
        (None, Geometry::Free) => {}
        (None, _) if map.len() < capacity => map.push(*update),
        (None, _) => {}
    }
}
