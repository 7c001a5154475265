//! `zenoh`: the link between two processes, the operator's machine and the
//! robot's (design §3), over Zenoh.
//!
//! - Frames ([`wire`]) carry a schema version, a sequence number and the
//!   send time. Each run makes a fresh session key from a shared key in a
//!   file ([`mmt_framework::link_key`]) and two nonces ([`handshake`]);
//!   every frame after the handshake is encrypted and authenticated under
//!   it (ChaCha20-Poly1305, a counter per direction). The remote site
//!   accepts commands only from a local site that holds the key, frames of
//!   an earlier session do not open, and a replayed counter is refused.
//!   Refused frames are counted and the first of each sort is logged.
//! - Zenoh's TLS transport is refused: it is unsound under full-duplex
//!   traffic (eclipse-zenoh/zenoh#2557).
//! - Clocks are not synchronised: lateness is measured against the fastest
//!   one-way time seen ([`emulation::Lateness`]), and the round trip from
//!   the echo of the newest command in each report.
//! - Delay, jitter and loss can be added on the sending side, as the
//!   `delay` link does in one process.
//! - The tick touches only bounded lock-free queues; an I/O thread per end
//!   publishes, Zenoh's threads receive and authenticate.
//!
//! `mmt run ENV --site local` and `--site remote` open one end each; without
//! `--site` both ends open in one process (two sessions over loopback), and
//! the run goes to the real-time executor, since a network runs on the wall
//! clock.

#![warn(missing_docs)]

pub mod config;
pub mod emulation;
pub mod handshake;
mod local;
mod remote;
pub mod transport;
pub mod wire;

pub use config::{Endpoints, Mode, ZenohLinkConfig};
pub use local::LocalHalf;
pub use remote::RemoteHalf;

use mmt_framework::plugin::{Link, LinkArgs, LinkEnds, OpenEnds};
use mmt_framework::registry::{Configure, LinkFamily};
use std::path::Path;

/// The `zenoh` link: the ends this process opened.
pub struct ZenohLink {
    local: Option<LocalHalf>,
    remote: Option<RemoteHalf>,
}

impl ZenohLink {
    /// Opens the ends `ends` of `config`.
    pub fn open(config: &ZenohLinkConfig, ends: LinkEnds, seed: u64) -> Result<Self, String> {
        config.validate()?;
        let (key, notes) = mmt_framework::link_key::read_key(Path::new(&config.key_file))?;
        for n in &notes {
            eprintln!("{n}");
        }
        // The remote end listens in the default layout: open it first.
        let mut remote = match ends {
            LinkEnds::Both | LinkEnds::Remote => Some(RemoteHalf::open(config, &key, seed)?),
            LinkEnds::Local => None,
        };
        let mut local = match ends {
            LinkEnds::Both | LinkEnds::Local => Some(LocalHalf::open(config, &key, seed)?),
            LinkEnds::Remote => None,
        };
        // The key's notes once per process: on the local end when it runs here.
        match (&mut local, &mut remote) {
            (Some(l), _) => l.key_notes = notes,
            (None, Some(r)) => r.key_notes = notes,
            (None, None) => {}
        }
        Ok(ZenohLink { local, remote })
    }
}

impl Configure<LinkFamily> for ZenohLink {
    type Config = ZenohLinkConfig;
    fn configure(c: ZenohLinkConfig, args: &LinkArgs) -> Result<Self, String> {
        ZenohLink::open(&c, args.ends, args.seed)
    }
}

impl Link for ZenohLink {
    fn into_ends(self: Box<Self>) -> OpenEnds {
        OpenEnds {
            local: self.local.map(|l| Box::new(l) as _),
            remote: self.remote.map(|r| Box::new(r) as _),
        }
    }
    fn wall_clock(&self) -> bool {
        true
    }
}

mmt_framework::register_plugin!(
    LinkFamily,
    "zenoh",
    ZenohLink,
    "two processes over Zenoh: encrypted, authenticated, versioned frames under a fresh key per session; added delay, jitter and loss"
);

/// Referenced by `mmt-all` so that this crate's registration is linked.
pub fn link() {}
