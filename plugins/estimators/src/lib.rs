//! Built-in estimators: recursive least squares with exponential forgetting
//! (§5.2.3) and a covariance-bounded variant that does not wind up when
//! excitation stops.

#![warn(missing_docs)]

mod bounded;
mod core;
mod rls;

pub use bounded::{BoundedRls, BoundedRlsConfig};
pub use core::RlsCore;
pub use rls::{Rls, RlsConfig};

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}
