//! The map the local model is placed on (§5.3.5): its objects, each with
//! the submodel assigned to it and its geometry, and the ids that name
//! objects and submodels. Given in the environment or learned from touch
//! (`mmt_framework::mapping`); the plugin traits see it through [`crate::plugin`].

use crate::geometry::Geometry;

/// Identifies a submodel by its index in the environment's `system.submodels`.
pub type SubmodelId = u16;
/// Identifies an object by its index in the environment's `world.objects`.
pub type ObjectId = u16;

/// Most objects a learned map adds to its prior (`mmt_framework::mapping`): their
/// ids follow the prior's, and the map's room for them is reserved at
/// configuration, so that learning never allocates on the tick.
pub const MAX_LEARNED_OBJECTS: usize = 16;

/// An object of the map: its assigned submodel and its geometry (§5.3.5).
/// In a map update (a learned map, `mmt_framework::mapping`), `Geometry::Free`
/// removes the object of that id: it was merged into another.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapObject {
    /// Index in `world.objects`.
    pub object: ObjectId,
    /// Assigned submodel.
    pub submodel: SubmodelId,
    /// Reconstructed geometry.
    pub geometry: Geometry,
}
