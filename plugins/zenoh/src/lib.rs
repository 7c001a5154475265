//! `zenoh`: the link between two processes, the operator's machine and the
//! robot's (DESIGN §3, issue 7), over Zenoh.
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

use mmt_framework::plugin::{
    CommandMsg, Fault, FaultKind, Link, LinkArgs, LinkEnds, LinkStats, PeerStatus, ReportMsg,
};
use mmt_framework::registry::{Configure, LinkFamily};
use std::path::Path;

const NOT_HERE: Fault = Fault::new(
    FaultKind::WrongSite,
    "this end of the zenoh link runs in the other process",
);

/// The `zenoh` link: this process's ends.
pub struct ZenohLink {
    local: Option<LocalHalf>,
    remote: Option<RemoteHalf>,
    notes: Vec<String>,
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
        let remote = match ends {
            LinkEnds::Both | LinkEnds::Remote => Some(RemoteHalf::open(config, &key, seed)?),
            LinkEnds::Local => None,
        };
        let local = match ends {
            LinkEnds::Both | LinkEnds::Local => Some(LocalHalf::open(config, &key, seed)?),
            LinkEnds::Remote => None,
        };
        Ok(ZenohLink {
            local,
            remote,
            notes,
        })
    }
}

impl Configure<LinkFamily> for ZenohLink {
    type Config = ZenohLinkConfig;
    fn configure(c: ZenohLinkConfig, args: &LinkArgs) -> Result<Self, String> {
        ZenohLink::open(&c, args.ends, args.seed)
    }
}

impl Link for ZenohLink {
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault> {
        self.local.as_mut().ok_or(NOT_HERE)?.send_command(now, msg);
        Ok(())
    }
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault> {
        self.remote.as_mut().ok_or(NOT_HERE)?.send_report(now, msg);
        Ok(())
    }
    fn receive_command(&mut self, now: f64) -> Option<CommandMsg> {
        self.remote.as_mut()?.receive_command(now)
    }
    fn receive_report(&mut self, now: f64) -> Option<ReportMsg> {
        self.local.as_mut()?.receive_report(now)
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        let none = (LinkStats::default(), LinkStats::default());
        let (lc, lr) = self.local.as_ref().map_or(none, LocalHalf::stats);
        let (rc, rr) = self.remote.as_ref().map_or(none, RemoteHalf::stats);
        (lc.merged(rc), lr.merged(rr))
    }
    fn split(&mut self) -> Option<(Box<dyn Link>, Box<dyn Link>)> {
        if self.local.is_none() || self.remote.is_none() {
            return None;
        }
        let local = ZenohLink {
            local: self.local.take(),
            remote: None,
            notes: std::mem::take(&mut self.notes),
        };
        let remote = ZenohLink {
            local: None,
            remote: self.remote.take(),
            notes: Vec::new(),
        };
        Some((Box::new(local), Box::new(remote)))
    }
    fn finish(&mut self, now: f64) {
        if let Some(l) = &mut self.local {
            l.finish(now);
        }
    }
    fn peer(&self) -> PeerStatus {
        match (&self.remote, &self.local) {
            (Some(r), _) => r.peer(),
            (None, Some(l)) => l.peer(),
            (None, None) => PeerStatus::default(),
        }
    }
    fn wall_clock(&self) -> bool {
        true
    }
    fn notes(&self) -> Vec<String> {
        let mut notes = self.notes.clone();
        if let Some(l) = &self.local {
            notes.extend(l.notes());
        }
        if let Some(r) = &self.remote {
            notes.extend(r.notes());
        }
        notes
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
