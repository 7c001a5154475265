//! The local end: commands, heartbeats and the goodbye out; reports in,
//! with the round trip measured from the echo each report carries.

use crate::config::ZenohLinkConfig;
use crate::emulation::{Emulation, Lateness};
use crate::handshake::{Handshake, Role};
use crate::transport::{open_session, Inbox, Outbox};
use crate::wire::{Kind, Payload, Unsealed};
use hdrhistogram::Histogram;
use mmt_framework::plugin::{CommandMsg, Fault, LinkStats, LocalLink, PeerStatus, ReportMsg};
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// Copies of the goodbye sent, so that one lost frame does not leave the
/// remote site waiting for its watchdog.
const GOODBYES: u64 = 3;

/// The operator's end of the link.
pub struct LocalHalf {
    // Dropped first: the outbox sends what is due before the session closes.
    outbox: Outbox,
    inbox: Inbox,
    handshake: Arc<Handshake>,
    emulation: Emulation,
    lateness: Lateness,
    heartbeat_s: f64,
    last_sent: Option<f64>,
    signal_seq: u64,
    commands: LinkStats,
    reports: LinkStats,
    heard: Option<f64>,
    /// Round trips, µs, from the reports' echoes (quantised to the ticks
    /// of both sites).
    round_trip_us: Histogram<u64>,
    /// What reading the key file noted (its permissions), for the report.
    pub(crate) key_notes: Vec<String>,
    // Dropped last: the outbox flushes, the subscriber undeclares, then the
    // session closes.
    _session: zenoh::Session,
}

impl LocalHalf {
    /// Opens the local end of `config` with `key`.
    pub fn open(config: &ZenohLinkConfig, key: &[u8], seed: u64) -> Result<Self, String> {
        let session = open_session(&config.local, config.connect_timeout_s)?;
        let handshake = Arc::new(Handshake::new(Role::Local, key)?);
        let prefix = format!("mmt/{}", config.session);
        Ok(LocalHalf {
            key_notes: Vec::new(),
            outbox: Outbox::new(&session, format!("{prefix}/command"), handshake.clone())?,
            inbox: Inbox::new(&session, format!("{prefix}/report"), handshake.clone())?,
            _session: session,
            handshake,
            emulation: Emulation::new(config, seed ^ 0x5EED_C0DE),
            lateness: Lateness::new(config.stale_after_s),
            heartbeat_s: config.heartbeat_s,
            last_sent: None,
            signal_seq: 0,
            commands: LinkStats::default(),
            reports: LinkStats::default(),
            heard: None,
            round_trip_us: Histogram::new_with_bounds(1, 60_000_000, 3)
                .expect("valid histogram bounds"),
        })
    }

    fn signal(&mut self, now: f64, kind: Kind, lossless: bool) {
        self.signal_seq += 1;
        let frame = Unsealed::signal(kind, self.signal_seq, now);
        let due = if lossless {
            Some(self.emulation.due_without_loss())
        } else {
            self.emulation.due()
        };
        if let Some(due) = due {
            self.outbox.push(due, frame);
        }
    }
}

impl LocalLink for LocalHalf {
    /// Sends a command (subject to the emulated loss and delay).
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault> {
        self.commands.sent += 1;
        self.last_sent = Some(now);
        match self.emulation.due() {
            None => self.commands.lost += 1,
            Some(due) => self.outbox.push(due, Unsealed::command(msg)),
        }
        Ok(())
    }

    /// The next report in time, if any; a heartbeat goes out first when the
    /// site has been quiet for a heartbeat period.
    fn receive_report(&mut self, now: f64) -> Option<ReportMsg> {
        if self.last_sent.is_none_or(|t| now - t >= self.heartbeat_s) {
            self.last_sent = Some(now);
            self.signal(now, Kind::Heartbeat, false);
        }
        while let Some(payload) = self.inbox.pop() {
            let Payload::Report(msg, echo) = payload else {
                continue;
            };
            if self.lateness.late(msg.sent, now) {
                self.reports.late += 1;
                continue;
            }
            self.reports.delivered += 1;
            self.heard = Some(now);
            if echo.sent.is_finite() {
                let rtt = ((now - echo.sent - echo.held) * 1e6).max(1.0);
                let _ = self.round_trip_us.record(rtt as u64);
            }
            return Some(msg);
        }
        None
    }

    /// Says goodbye to the remote end.
    fn finish(&mut self, now: f64) {
        for _ in 0..GOODBYES {
            self.signal(now, Kind::Goodbye, true);
        }
    }

    /// (commands, reports) counts.
    fn stats(&self) -> (LinkStats, LinkStats) {
        let mut commands = self.commands;
        commands.overflowed += self.outbox.overflowed;
        let mut reports = self.reports;
        reports.rejected = self.inbox.refusals.rejected();
        reports.overflowed += self.inbox.refusals.overflowed.load(Ordering::Relaxed);
        (commands, reports)
    }

    /// What the local end has heard.
    fn peer(&self) -> PeerStatus {
        PeerStatus {
            heard: self.heard,
            finished: false,
            reachable: self.inbox.arrived(),
        }
    }

    /// Round-trip figures and refusals.
    fn notes(&self) -> Vec<String> {
        let mut notes = self.key_notes.clone();
        let h = &self.round_trip_us;
        if !h.is_empty() {
            notes.push(format!(
                "zenoh round trip seen by the sites (command out to its echo back, tick-quantised, no clock sync needed): median {:.2} ms, p99 {:.2} ms, max {:.2} ms over {} reports",
                h.value_at_quantile(0.5) as f64 / 1e3,
                h.value_at_quantile(0.99) as f64 / 1e3,
                h.max() as f64 / 1e3,
                h.len()
            ));
        }
        if self.lateness.fastest().is_finite() {
            notes.push(format!(
                "reports: fastest receive − send {:.3} ms (the clock offset plus the smallest delay); later by more than the bound: {} dropped as late",
                self.lateness.fastest() * 1e3,
                self.reports.late
            ));
        }
        notes.push(handshake_note(&self.handshake));
        notes.extend(refusal_notes("reports", &self.inbox));
        notes
    }
}

/// When the session was made, and what fell due before it.
pub(crate) fn handshake_note(handshake: &Handshake) -> String {
    let unsent = handshake.unsent.load(Ordering::Relaxed);
    match handshake.established_after() {
        Some(after) => format!(
            "session handshake: fresh session key {:.1} ms after this end opened; {unsent} frames fell due before it and were not sent",
            after.as_secs_f64() * 1e3
        ),
        None => format!(
            "session handshake: never completed (the peer's hello echoing this run's nonce did not arrive); {unsent} frames not sent"
        ),
    }
}

/// Counted refusals, with the first of each sort.
pub(crate) fn refusal_notes(what: &str, inbox: &Inbox) -> Vec<String> {
    let r = &inbox.refusals;
    let (auth, schema, earlier, bad) = (
        r.not_authentic.load(Ordering::Relaxed),
        r.schema.load(Ordering::Relaxed),
        r.replayed.load(Ordering::Relaxed),
        r.malformed.load(Ordering::Relaxed),
    );
    if auth + schema + earlier + bad == 0 {
        return Vec::new();
    }
    let mut notes = vec![format!(
        "{what} refused: {auth} not authentic, {schema} of another schema version, {earlier} replayed, {bad} malformed"
    )];
    notes.extend(
        r.first
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .cloned(),
    );
    notes
}
