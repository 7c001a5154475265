//! Built-in switching policies: the reactive system's REE selector (§5.2.4),
//! the proactive system's model manager (§5.3.5), and a multiple-model
//! policy that needs no map.

#![warn(missing_docs)]

mod bounds;
mod model_manager;
mod multiple_model;
mod options;
mod ree_selector;
mod theta;
mod tracker;

pub use bounds::Bounds;
pub use model_manager::{ModelManager, ModelManagerConfig};
pub use multiple_model::{MultipleModel, MultipleModelConfig, Posterior};
pub use ree_selector::{ReeSelector, ReeSelectorConfig};
pub use tracker::EstimateTracker;

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}
