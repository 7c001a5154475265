//! Built-in transition detectors: the local one watches the virtual position
//! against the map (§5.3.3); the remote one combines position, velocity and
//! force evidence for each transition of Table 4.2 (§4.6, §5.3.4).

#![warn(missing_docs)]

mod local;
mod remote;

pub use local::{LocalTransition, LocalTransitionConfig};
pub use remote::{RemoteTransition, RemoteTransitionConfig};

/// Referenced by `mmt-all` so that this crate's registrations are linked.
pub fn link() {}
