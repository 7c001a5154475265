//! The map of the proactive system (§5.3.5), given or learned from touch.
//!
//! The thesis takes the map from CAD and probing (§6.2), and so does a run
//! by default: the world's geometry. `system.map` may instead start the map
//! empty (or from a given map that is wrong) and let the remote site learn
//! it from contact: a [`MapLearner`] turns the support force the robot feels
//! into planar surfaces and cavities, the remote detectors see each new
//! object on the next tick, and each report carries one object of the map to
//! the local site ([`crate::plugin::ReportMsg::map`]). On the local site the
//! detectors and the policy use what arrived as they use a given map, so a
//! revisit is a recall there, with no remote round trip.

mod config;
mod fit;
mod learner;
mod perception;
mod score;
mod update;

pub use config::{Learning, MapConfig, MapError, Prior};
pub use fit::{CavityFit, PlaneFit};
pub use learner::{LearnerArgs, MapLearner};
pub use perception::Perception;
pub use score::{
    after_touch, faults, learned_from, score, world_fragment, MapFault, MapReport, ObjectScore,
};
pub use update::apply_update;
