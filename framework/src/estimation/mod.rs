//! Signal conditioning and estimate bookkeeping: the acceleration both
//! sites estimate (A.1), the fusion of a submodel's channel estimates, and
//! the history the remote site hands over from at a detection (§5.3.6).

pub mod acceleration;
pub mod fusion;
pub(crate) mod hand_over;

pub use acceleration::AccelerationEstimator;
pub use fusion::Fusion;
