//! Built-in links between the local and the remote site (design §3).
//!
//! `config` holds the impairment both directions apply, `direction` one
//! direction (a sending and a receiving half joined by a queue), `ends` the
//! two ends of the link, and `delay` the link plugin that opens them.

#![warn(missing_docs)]

mod config;
mod delay;
mod direction;
mod ends;

pub use config::DelayLinkConfig;
pub use delay::DelayLink;
pub use ends::{DelayLocal, DelayRemote};

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}
