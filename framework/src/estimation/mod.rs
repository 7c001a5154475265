//! Signal conditioning shared by both sites.

pub mod acceleration;

pub use acceleration::AccelerationEstimator;
