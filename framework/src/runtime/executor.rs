//! The lockstep executor for simulated rigs: both sites and the link advance
//! together in virtual time, as fast as the CPU allows, deterministically.

use super::ends::{record, Cause, LocalEnd, RemoteEnd, Watchdog};
use super::local::LocalSite;
use super::record::TickRecord;
use super::remote::RemoteSite;
use super::safe_stop::{Culprit, Labels, SafeStop, StopCause};
use crate::plugin::{Fault, Link, LinkStats};

/// A lockstep run.
pub struct Lockstep {
    pub(crate) local: LocalEnd,
    pub(crate) remote: RemoteEnd,
    pub(crate) link: Box<dyn Link>,
    pub(crate) dt: f64,
    tick: u64,
    pub(crate) labels: Labels,
    stopped: Option<Box<SafeStop>>,
}

impl Lockstep {
    /// Joins two sites by a link.
    pub fn new(local: LocalSite, remote: RemoteSite, link: Box<dyn Link>, rate_hz: f64) -> Self {
        Lockstep {
            local: LocalEnd::new(local),
            remote: RemoteEnd::new(remote),
            link,
            dt: 1.0 / rate_hz,
            tick: 0,
            labels: Labels::default(),
            stopped: None,
        }
    }

    /// Names the run's plugins in its errors.
    pub fn with_labels(mut self, labels: Labels) -> Self {
        self.labels = labels;
        self
    }

    /// Arms the watchdog.
    pub fn with_watchdog(mut self, watchdog: Watchdog) -> Self {
        self.local.watchdog = watchdog;
        self
    }

    /// The safe stop the run ended in, if it did.
    pub fn stopped(&self) -> Option<&SafeStop> {
        self.stopped.as_deref()
    }

    /// Virtual time of the next tick, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.dt
    }

    /// Messages dropped as stale or out of order.
    pub fn stale(&self) -> u64 {
        self.local.stale + self.remote.stale
    }

    /// The link's counts (towards remote, towards local).
    pub fn link_stats(&self) -> (LinkStats, LinkStats) {
        self.link.stats()
    }

    /// The link's summary for the report, naming the ends run here.
    pub fn link_summary(&self, ends: &str) -> crate::report::LinkSummary {
        let (commands, reports) = self.link.stats();
        crate::report::LinkSummary {
            ends: ends.into(),
            commands,
            reports,
            out_of_order: self.stale(),
            notes: self.link.notes(),
        }
    }

    /// True if the link runs on the wall clock, so the run must too.
    pub fn link_needs_wall_clock(&self) -> bool {
        self.link.wall_clock()
    }

    /// True when the local site's scripted operator has finished, or the
    /// run was put in its safe state.
    pub fn finished(&self) -> bool {
        self.stopped.is_some() || self.local.site.finished()
    }

    /// True when the robot driver paces the run with its own clock.
    pub fn robot_paces(&self) -> bool {
        self.remote.site.robot_paces()
    }

    /// The first plugin of the run that panicked, with the message.
    fn contained_panic(&self) -> Option<(Culprit, &str)> {
        self.local
            .site
            .contained_panic()
            .or_else(|| self.remote.site.contained_panic())
            .or_else(|| self.link.contained_panic().map(|m| (Culprit::Link, m)))
    }

    /// Advances both sites by one tick. A plugin panic or a driver or link
    /// fault puts the rig in its safe state and ends the run: this call and
    /// every later one return the [`SafeStop`].
    pub fn step(&mut self) -> Result<TickRecord, Box<SafeStop>> {
        if let Some(stop) = &self.stopped {
            return Err(stop.clone());
        }
        let t = self.time();
        let tick = self.tick + 1;
        let outcome = super::interrupt::check().and_then(|()| self.advance());
        // A panic is the root cause of whatever fault it left behind.
        let (culprit, cause, record) = match (self.contained_panic(), outcome) {
            (None, Ok(record)) => return Ok(record),
            (Some((c, m)), outcome) => (c, StopCause::Panicked(m.to_string()), outcome.ok()),
            (None, Err((c, fault))) => (c, StopCause::of(c, fault), None),
        };
        let detail = self
            .local
            .detail(culprit, &cause, t)
            .or_else(|| self.remote.detail(culprit, &cause, t));
        let master_zeroed = self.local.site.zero_master();
        let robot_held = self.remote.site.hold();
        let stop = Cause {
            tick,
            t,
            culprit,
            cause,
            detail,
            record,
        }
        .into_stop(&self.labels, master_zeroed, robot_held);
        self.stopped = Some(stop.clone());
        Err(stop)
    }

    /// The virtual-time loop, the one copy that `mmt run`, `mmt sweep`,
    /// `mmt replay` and the testkit share: steps as fast as possible until
    /// the scenario ends, `max_ticks` ticks have run, or `sink` refuses a
    /// record (returns false). A safe stop hands `sink` the failing tick's
    /// record where there is one, then returns the stop.
    pub fn run_virtual(
        &mut self,
        max_ticks: usize,
        mut sink: impl FnMut(TickRecord) -> bool,
    ) -> Option<Box<SafeStop>> {
        let mut ticks = 0usize;
        while !self.finished() && ticks < max_ticks {
            match self.step() {
                Ok(record) => {
                    if !sink(record) {
                        return None;
                    }
                }
                Err(stop) => {
                    if let Some(record) = stop.record {
                        sink(record);
                    }
                    return Some(stop);
                }
            }
            ticks += 1;
        }
        None
    }

    fn advance(&mut self) -> Result<TickRecord, (Culprit, Fault)> {
        let now = self.time();
        let local = self.local.step(self.link.as_mut(), now)?;
        let remote = self.remote.step(self.link.as_mut(), now)?;
        self.tick += 1;
        Ok(record(now, &local, &remote))
    }
}
