//! Signal conditioning shared by both sites.

pub mod acceleration;
pub mod fusion;

pub use acceleration::AccelerationEstimator;
pub use fusion::Fusion;
