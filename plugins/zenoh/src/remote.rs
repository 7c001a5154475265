//! The remote end: commands, heartbeats and the goodbye in, authenticated;
//! reports out, each echoing the newest command for the round trip.

use crate::config::ZenohLinkConfig;
use crate::emulation::{Emulation, Lateness};
use crate::handshake::{Handshake, Role};
use crate::local::{handshake_note, refusal_notes};
use crate::transport::{open_session, Inbox, Outbox};
use crate::wire::{Echo, Payload, Unsealed};
use mmt_framework::plugin::{CommandMsg, Fault, LinkStats, PeerStatus, RemoteLink, ReportMsg};
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// The robot's end of the link.
pub struct RemoteHalf {
    outbox: Outbox,
    inbox: Inbox,
    handshake: Arc<Handshake>,
    emulation: Emulation,
    lateness: Lateness,
    commands: LinkStats,
    reports: LinkStats,
    heard: Option<f64>,
    finished: bool,
    last_signal: u64,
    /// Send time of the newest command (local clock) and when it arrived
    /// here (remote clock).
    echo: Option<(f64, f64)>,
    /// What reading the key file noted (its permissions), for the report.
    pub(crate) key_notes: Vec<String>,
    // Dropped last: the outbox flushes, the subscriber undeclares, then the
    // session closes.
    _session: zenoh::Session,
}

impl RemoteHalf {
    /// Opens the remote end of `config` with `key`.
    pub fn open(config: &ZenohLinkConfig, key: &[u8], seed: u64) -> Result<Self, String> {
        let session = open_session(&config.remote, config.connect_timeout_s)?;
        let handshake = Arc::new(Handshake::new(Role::Remote, key)?);
        let prefix = format!("mmt/{}", config.session);
        Ok(RemoteHalf {
            key_notes: Vec::new(),
            outbox: Outbox::new(&session, format!("{prefix}/report"), handshake.clone())?,
            inbox: Inbox::new(&session, format!("{prefix}/command"), handshake.clone())?,
            _session: session,
            handshake,
            emulation: Emulation::new(config, seed ^ 0x0EA0_7E57),
            lateness: Lateness::new(config.stale_after_s),
            commands: LinkStats::default(),
            reports: LinkStats::default(),
            heard: None,
            finished: false,
            last_signal: 0,
            echo: None,
        })
    }
}

impl RemoteLink for RemoteHalf {
    /// The next authentic, timely command, if any; heartbeats and the
    /// goodbye are taken on the way.
    fn receive_command(&mut self, now: f64) -> Option<CommandMsg> {
        while let Some(payload) = self.inbox.pop() {
            match payload {
                Payload::Command(cmd) => {
                    if self.lateness.late(cmd.sent, now) {
                        self.commands.late += 1;
                        continue;
                    }
                    self.heard = Some(now);
                    self.echo = Some((cmd.sent, now));
                    self.commands.delivered += 1;
                    return Some(cmd);
                }
                Payload::Heartbeat(seq, sent) | Payload::Goodbye(seq, sent) => {
                    // A replayed signal is old: its sequence number gives it away.
                    if seq <= self.last_signal || self.lateness.late(sent, now) {
                        continue;
                    }
                    self.last_signal = seq;
                    self.heard = Some(now);
                    if matches!(payload, Payload::Goodbye(..)) {
                        self.finished = true;
                    }
                }
                Payload::Report(..) | Payload::Hello(..) => {}
            }
        }
        None
    }

    /// Sends a report (subject to the emulated loss and delay).
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault> {
        self.reports.sent += 1;
        let echo = match self.echo {
            Some((sent, at)) => Echo {
                sent,
                held: now - at,
            },
            None => Echo {
                sent: f64::NAN,
                held: 0.0,
            },
        };
        match self.emulation.due() {
            None => self.reports.lost += 1,
            Some(due) => self.outbox.push(due, Unsealed::report(msg, echo)),
        }
        Ok(())
    }

    /// (commands, reports) counts.
    fn stats(&self) -> (LinkStats, LinkStats) {
        let mut commands = self.commands;
        commands.rejected = self.inbox.refusals.rejected();
        commands.overflowed += self.inbox.refusals.overflowed.load(Ordering::Relaxed);
        let mut reports = self.reports;
        reports.overflowed += self.outbox.overflowed;
        (commands, reports)
    }

    /// What the remote end has heard from the local one.
    fn peer(&self) -> PeerStatus {
        PeerStatus {
            heard: self.heard,
            finished: self.finished,
            reachable: self.inbox.arrived(),
        }
    }

    /// Refusals and lateness.
    fn notes(&self) -> Vec<String> {
        let mut notes = self.key_notes.clone();
        if self.lateness.fastest().is_finite() {
            notes.push(format!(
                "commands: fastest receive − send {:.3} ms (the clock offset plus the smallest delay); {} dropped as late",
                self.lateness.fastest() * 1e3,
                self.commands.late
            ));
        }
        notes.push(handshake_note(&self.handshake));
        notes.extend(refusal_notes("commands", &self.inbox));
        notes
    }
}
