//! Built-in links between the local and the remote site (DESIGN §3).

#![warn(missing_docs)]

mod delay;
pub mod split;

pub use delay::{DelayLine, DelayLink, DelayLinkConfig};

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}
