//! What a run's report names: its submodels, their parameters and the map's
//! objects, read once when the run is built.

use crate::plugin::{ParameterSpec, SubmodelId};

/// What a report names: each submodel's id and declared parameters, and
/// each map object's id (by index, as the ground truth refers to them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Names {
    /// Per submodel, in the environment's order.
    pub submodels: Vec<SubmodelNames>,
    /// Per map object, in the world's order.
    pub objects: Vec<String>,
}

/// A submodel's id and its θ as declared ([`crate::plugin::Submodel::parameters`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SubmodelNames {
    /// The environment's id of the submodel.
    pub id: String,
    /// Its parameters, in θ's order.
    pub parameters: Vec<ParameterSpec>,
}

impl Names {
    /// The environment's id of submodel `s`, or `#s` if it has none.
    pub fn submodel(&self, s: SubmodelId) -> String {
        self.submodels
            .get(s as usize)
            .map_or_else(|| format!("#{s}"), |n| n.id.clone())
    }
    /// The declared parameters of submodel `s` (none if it is unknown).
    pub fn parameters(&self, s: SubmodelId) -> &[ParameterSpec] {
        self.submodels
            .get(s as usize)
            .map_or(&[], |n| &n.parameters[..])
    }
}
