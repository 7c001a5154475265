//! Built-in links between the local and the remote site (DESIGN §3).
//!
//! `config` holds the impairment both directions apply, `line` one
//! direction in virtual time, `delay` the link that joins two sites in one
//! process, and `split` its two ends for sites on two threads.

#![warn(missing_docs)]

mod config;
mod delay;
mod line;
pub mod split;

pub use config::DelayLinkConfig;
pub use delay::DelayLink;
pub use line::DelayLine;

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}
