//! Both sites of a run in one process, joined by the two ends of a link:
//! what [`super::build`] makes. Stepped in lockstep here (both sites and the
//! link advance together in virtual time, as fast as the CPU allows,
//! deterministically), or handed to [`super::run_threaded`], which runs each
//! site on a thread of its own. A site alone in its process is a
//! [`super::LocalEnd`] or [`super::RemoteEnd`].

use super::ends::{record, Cause, LocalEnd, RemoteEnd};
use super::safe_stop::{Culprit, SafeStop, StopCause};
use super::site_loop::{self, Pacing, Stepper};
use super::start_line::StartLine;
use crate::plugin::{Fault, LinkStats};
use crate::record::TickRecord;

/// Both sites of a run and the ends of their link.
pub struct BothSites {
    pub(crate) local: LocalEnd,
    pub(crate) remote: RemoteEnd,
    pub(crate) dt: f64,
    tick: u64,
    stopped: Option<Box<SafeStop>>,
    drivers: Drivers,
}

/// Where the drivers are in their lifecycle: activated once, before the
/// first tick, and deactivated once, when a loop over the run ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Drivers {
    Idle,
    Active,
    Ended,
}

impl BothSites {
    /// Joins two sites, each with its end of the link, ticking at `rate_hz`.
    pub(crate) fn new(local: LocalEnd, remote: RemoteEnd, rate_hz: f64) -> Self {
        BothSites {
            local,
            remote,
            dt: 1.0 / rate_hz,
            tick: 0,
            stopped: None,
            drivers: Drivers::Idle,
        }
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

    /// The link's counts (towards remote, towards local), both ends added.
    pub fn link_stats(&self) -> (LinkStats, LinkStats) {
        let summary = self.link_summary();
        (summary.commands, summary.reports)
    }

    /// The link's summary for the report (both ends run here).
    pub fn link_summary(&self) -> crate::record::LinkSummary {
        link_summary(&self.local, &self.remote, "both")
    }

    /// True if the link runs on the wall clock, so the run must too.
    pub fn link_needs_wall_clock(&self) -> bool {
        self.local.wall_clock
    }

    /// True when the local site's scripted operator has finished, or the
    /// run was put in its safe state.
    pub fn finished(&self) -> bool {
        self.stopped.is_some() || self.local.site.finished()
    }

    /// How long the scripted operator's session lasts, s, if it knows.
    pub fn session_length(&self) -> Option<f64> {
        self.local.session_length()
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
            .or_else(|| self.local.link_panic())
            .or_else(|| self.remote.link_panic())
    }

    /// Advances both sites by one tick, the drivers activated at the first
    /// (this call never deactivates them: [`Self::end`] does). A
    /// plugin panic or a driver or link fault puts the rig in its safe
    /// state and ends the run: this call and every later one return the
    /// [`SafeStop`].
    pub fn step(&mut self) -> Result<TickRecord, Box<SafeStop>> {
        if let Some(stop) = &self.stopped {
            return Err(stop.clone());
        }
        let mut delivered = None;
        let sink = |record| {
            delivered = Some(record);
            true
        };
        let mut side = Lockstep {
            run: self,
            sink,
            at: (0, 0.0),
        };
        if let Err((culprit, fault)) = side.activate() {
            let cause = StopCause::of(culprit, fault);
            side.stop(Cause::new(0, 0.0, culprit, cause), None);
            return Err(self.stopped.clone().expect("the stop was just kept"));
        }
        let outcome = side.step(0.0);
        site_loop::conclude(&mut side, 0, 0.0, outcome);
        match (&self.stopped, delivered) {
            (Some(stop), _) => Err(stop.clone()),
            (None, Some(record)) => Ok(record),
            // `conclude` delivers the record or stops.
            (None, None) => unreachable!("a lockstep tick either delivers its record or stops"),
        }
    }

    /// Ends a run advanced with [`Self::step`]: the drivers deactivated
    /// (once; [`Self::run_virtual`] deactivates them itself), and the stop
    /// a deactivation's fault makes of a run that had not stopped (a robot
    /// that ended in a reflex), as `run_virtual` reports it. Nothing if the
    /// drivers were never activated or are deactivated already.
    pub fn end(&mut self) -> Option<Box<SafeStop>> {
        let stopped = self.stopped.is_some();
        // Numbered and timed as the site loop numbers a deactivation's
        // stop: by the last tick stepped.
        let last = (self.tick, self.tick.saturating_sub(1) as f64 * self.dt);
        let mut side = Lockstep {
            run: self,
            sink: |_| true,
            at: last,
        };
        let (culprit, fault) = side.deactivate()?;
        if stopped {
            return None;
        }
        let cause = Cause::new(0, 0.0, culprit, StopCause::of(culprit, fault));
        side.stop(
            Cause {
                ended: true,
                ..cause
            },
            None,
        );
        self.stopped.clone()
    }

    /// The virtual-time loop that `mmt run`, `mmt sweep`, `mmt replay` and
    /// the testkit share: steps as fast as possible until the scenario
    /// ends, `max_ticks` ticks have run, or `sink` refuses a record
    /// (returns false). A safe stop hands `sink` the failing tick's record
    /// where there is one, then returns the stop.
    pub fn run_virtual(
        &mut self,
        max_ticks: usize,
        sink: impl FnMut(TickRecord) -> bool,
    ) -> Option<Box<SafeStop>> {
        // Only a stop of this run, not one from before the call.
        if self.stopped.is_some() {
            return None;
        }
        let mut side = Lockstep {
            run: self,
            sink,
            at: (0, 0.0),
        };
        let (line, max_ticks) = (StartLine::alone(), max_ticks as u64);
        site_loop::run(&mut side, Pacing::Virtual, &line, max_ticks, None);
        self.stopped.clone()
    }

    /// Explains `cause`, puts the rig in its safe state and keeps the stop.
    fn fail(&mut self, mut cause: Cause) -> &SafeStop {
        let (c, t) = (cause.culprit, cause.t);
        cause.detail = (self.local.detail(c, &cause.cause, t))
            .or_else(|| self.remote.detail(c, &cause.cause, t));
        // Deactivated drivers are not called again: their deactivation was
        // the safe action, and its fault is the stop.
        let (master_zeroed, robot_held) = match cause.ended {
            true => (c != Culprit::Haptic, None),
            false => (self.local.site.zero_master(), self.remote.site.hold()),
        };
        let stop = cause.into_stop(&self.local.labels, master_zeroed, robot_held, None);
        self.stopped.insert(stop)
    }

    fn advance(&mut self) -> Result<TickRecord, (Culprit, Fault)> {
        let now = self.time();
        let local = self.local.step(now)?;
        let remote = self.remote.step(now)?;
        self.tick += 1;
        Ok(record(now, &local, &remote))
    }
}

/// The summary of both ends of a link, `ends` naming where they ran.
pub(crate) fn link_summary(
    local: &LocalEnd,
    remote: &RemoteEnd,
    ends: &str,
) -> crate::record::LinkSummary {
    let (mut summary, other) = (local.link_summary(ends), remote.link_summary(ends));
    summary.commands = summary.commands.merged(other.commands);
    summary.reports = summary.reports.merged(other.reports);
    summary.out_of_order += other.out_of_order;
    summary.notes.extend(other.notes);
    summary
}

/// Both sites in lockstep as the site loop drives them, each record going
/// to `sink`. Time is the run's virtual time at any pace.
struct Lockstep<'a, F> {
    run: &'a mut BothSites,
    sink: F,
    /// The number and time of the tick being stepped.
    at: (u64, f64),
}

impl<F: FnMut(TickRecord) -> bool> Stepper for Lockstep<'_, F> {
    type Tick = TickRecord;
    fn time(&self, _wall: f64) -> f64 {
        self.run.time()
    }
    fn proceed(&mut self) -> bool {
        !self.run.finished()
    }
    /// The robot first (it may move to its start), then the master.
    fn activate(&mut self) -> Result<(), (Culprit, Fault)> {
        if self.run.drivers != Drivers::Idle {
            return Ok(());
        }
        self.run.drivers = Drivers::Active;
        let robot = self.run.remote.site.activate_driver();
        robot.map_err(|f| (Culprit::Robot, f))?;
        let haptic = self.run.local.site.activate_driver();
        haptic.map_err(|f| (Culprit::Haptic, f))
    }
    /// The master first (the operator's hand is released), then the robot.
    fn deactivate(&mut self) -> Option<(Culprit, Fault)> {
        if self.run.drivers != Drivers::Active {
            return None;
        }
        self.run.drivers = Drivers::Ended;
        let haptic = self.run.local.site.deactivate_driver();
        let robot = self.run.remote.site.deactivate_driver();
        (haptic.err().map(|f| (Culprit::Haptic, f))).or(robot.err().map(|f| (Culprit::Robot, f)))
    }
    fn step(&mut self, _now: f64) -> Result<TickRecord, (Culprit, Fault)> {
        self.at = (self.run.tick + 1, self.run.time());
        super::interrupt::check().and_then(|()| self.run.advance())
    }
    fn panic(&self) -> Option<(Culprit, &str)> {
        self.run.contained_panic()
    }
    fn deliver(&mut self, _now: f64, record: TickRecord) -> bool {
        (self.sink)(record)
    }
    fn stop(&mut self, mut cause: Cause, tick: Option<TickRecord>) {
        // Numbered and timed by the run, not by this loop.
        (cause.tick, cause.t, cause.record) = (self.at.0, self.at.1, tick);
        if let Some(record) = self.run.fail(cause).record {
            (self.sink)(record);
        }
    }
}
