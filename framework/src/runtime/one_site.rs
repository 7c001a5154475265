//! One site per process (`mmt run ENV --site local|remote`): the operator's
//! machine runs the local site, the robot's machine the remote one, and the
//! link joins them over the network (DESIGN §3, issue 7). Each process runs
//! its site at the run's rate, paced like a thread of the threaded executor.
//!
//! Ending: the local site ends when its scenario (or operator) does and
//! tells the remote end through [`Link::finish`]; the remote site ends when
//! it hears that. Each end has a watchdog: the local one on reports
//! ([`super::Watchdog`]), the remote one on anything authentic from the
//! local site, commands or heartbeats ([`Link::peer`]), since a held clutch
//! sends no command. Either watchdog puts its own site in its safe state.

use super::ends::{record, Cause, LocalEnd, RemoteEnd, LINK_SILENT};
use super::local::LocalTick;
use super::realtime::{pacing, privileges, DeadlineMeter};
use super::safe_stop::{Culprit, Labels, StopCause};
use super::site_loop::{self, Pacing, Side};
use super::threaded::owned_panic;
use super::{Deadlines, LocalSite, RealTimeOptions, RemoteSite, SafeStop, TickRecord, Watchdog};
use crate::plugin::{Fault, LinkStats, LocalLink, RemoteLink, ReportMsg, Site};
use crate::registry::Contained;
use std::time::{Duration, Instant};

/// The local site built for a process of its own
/// ([`super::build_local_site`]): the site with its end of the link.
pub struct LocalOnly {
    end: LocalEnd,
    wall_clock: bool,
    labels: Labels,
}

impl LocalOnly {
    pub(crate) fn new(
        site: LocalSite,
        link: Contained<dyn LocalLink>,
        wall_clock: bool,
        labels: Labels,
        watchdog: Watchdog,
    ) -> Self {
        let mut end = LocalEnd::new(site, link);
        end.watchdog = watchdog;
        LocalOnly {
            end,
            wall_clock,
            labels,
        }
    }

    /// True if the link runs on the wall clock (every network link does).
    pub fn link_needs_wall_clock(&self) -> bool {
        self.wall_clock
    }

    /// How long the scripted operator's session lasts, s, if it knows.
    pub fn session_length(&self) -> Option<f64> {
        self.end.site.session_length()
    }

    /// The link's summary for the report.
    pub fn link_summary(&self) -> crate::report::LinkSummary {
        end_summary(
            "local",
            self.end.link_stats(),
            self.end.link_notes(),
            self.end.stale,
        )
    }
}

/// The remote site built for a process of its own
/// ([`super::build_remote_site`]): the site with its end of the link and
/// the watchdog on what it hears from the local site.
pub struct RemoteOnly {
    end: RemoteEnd,
    labels: Labels,
}

impl RemoteOnly {
    pub(crate) fn new(
        site: RemoteSite,
        link: Contained<dyn RemoteLink>,
        labels: Labels,
        watchdog: Watchdog,
    ) -> Self {
        let mut end = RemoteEnd::new(site, link);
        end.watchdog = Some(watchdog);
        RemoteOnly { end, labels }
    }

    /// The link's summary for the report.
    pub fn link_summary(&self) -> crate::report::LinkSummary {
        end_summary(
            "remote",
            self.end.link_stats(),
            self.end.link_notes(),
            self.end.stale,
        )
    }
}

fn end_summary(
    ends: &str,
    (commands, reports): (LinkStats, LinkStats),
    notes: Vec<String>,
    stale: u64,
) -> crate::report::LinkSummary {
    crate::report::LinkSummary {
        ends: ends.into(),
        commands,
        reports,
        out_of_order: stale,
        notes,
    }
}

/// What a one-site run produced.
pub struct SiteRun {
    /// The site's deadline figures.
    pub deadlines: Deadlines,
    /// The safe stop, if the run ended in one.
    pub stop: Option<Box<SafeStop>>,
    /// The remote site heard the local site finish (remote runs only).
    pub peer_finished: bool,
}

/// A link's stop explained with what the link counted (refused frames say
/// why a site heard nothing authentic). Fault path only.
fn with_link_notes(detail: Option<String>, culprit: Culprit, notes: Vec<String>) -> Option<String> {
    if culprit != Culprit::Link {
        return detail;
    }
    if notes.is_empty() {
        return detail;
    }
    Some(match detail {
        Some(d) => format!("{d}; {}", notes.join("; ")),
        None => notes.join("; "),
    })
}

/// Runs a local site built with [`super::build_local_site`] in real
/// time, from when the link reports the remote site reachable (a stop in
/// the safe state if that takes longer than `run.startup_timeout_s`) until its scenario ends, `max_seconds` pass, or it stops in its
/// safe state (zero force on the master). Each tick's record, paired with
/// the newest report from the remote site, goes to `sink`.
pub fn run_local_site(
    run: &mut LocalOnly,
    options: &RealTimeOptions,
    mut sink: impl FnMut(TickRecord),
) -> SiteRun {
    let mut notes = privileges(options);
    notes.push(pacing(false, options.rate_hz));
    let max_ticks = (options.max_seconds * options.rate_hz).round() as u64;
    let mut meter = DeadlineMeter::new("local", options.rate_hz, max_ticks, notes, false);
    // Start when the remote site is heard, as an operator would: no tick
    // and no force before the robot reports.
    let waiting = Instant::now();
    while !run.end.peer().reachable {
        let t = waiting.elapsed().as_secs_f64();
        if t > run.end.watchdog.startup_s {
            let detail = with_link_notes(
                Some(run.end.silence(t)),
                Culprit::Link,
                run.end.link_notes(),
            );
            let master_zeroed = run.end.site.zero_master();
            let cause = Cause {
                tick: 0,
                t,
                culprit: Culprit::Link,
                cause: StopCause::Fault(LINK_SILENT),
                detail,
                record: None,
            };
            return SiteRun {
                deadlines: meter.finish(),
                stop: Some(cause.into_site_stop(&run.labels, master_zeroed, None, Site::Remote)),
                peer_finished: false,
            };
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let mut side = LocalProcess {
        run,
        sink: &mut sink,
        stop: None,
    };
    site_loop::run(
        &mut side,
        Pacing::Wall,
        Instant::now(),
        max_ticks,
        Some(&mut meter),
    );
    SiteRun {
        deadlines: meter.finish(),
        stop: side.stop,
        peer_finished: false,
    }
}

/// Runs a remote site built with [`super::build_remote_site`] in real
/// time until the local site says it finished, `max_seconds` pass, or it
/// stops in its safe state (the robot holding). Paced by the robot driver
/// when it has a clock, else by the wall clock.
pub fn run_remote_site(run: &mut RemoteOnly, options: &RealTimeOptions) -> SiteRun {
    let robot_paces = run.end.site.robot_paces();
    let mut notes = privileges(options);
    notes.push(pacing(robot_paces, options.rate_hz));
    let max_ticks = (options.max_seconds * options.rate_hz).round() as u64;
    let mut meter = DeadlineMeter::new("remote", options.rate_hz, max_ticks, notes, robot_paces);
    let mut side = RemoteProcess {
        run,
        stop: None,
        peer_finished: false,
    };
    site_loop::run(
        &mut side,
        Pacing::of(robot_paces),
        Instant::now(),
        max_ticks,
        Some(&mut meter),
    );
    let (stop, peer_finished) = (side.stop, side.peer_finished);
    SiteRun {
        deadlines: meter.finish(),
        stop,
        peer_finished,
    }
}

/// The local site of a one-site run as the site loop drives it.
struct LocalProcess<'a, F> {
    run: &'a mut LocalOnly,
    sink: &'a mut F,
    stop: Option<Box<SafeStop>>,
}

impl<F: FnMut(TickRecord)> Side for LocalProcess<'_, F> {
    type Tick = LocalTick;
    fn proceed(&mut self) -> bool {
        !self.run.end.site.finished()
    }
    /// Tells the remote end that the operator is done.
    fn finish(&mut self, now: f64) {
        self.run.end.finish_link(now);
    }
    fn step(&mut self, now: f64) -> Result<LocalTick, (Culprit, Fault)> {
        super::interrupt::check().and_then(|()| self.run.end.step(now))
    }
    fn panic(&self) -> Option<(Culprit, String)> {
        owned_panic(self.run.end.contained_panic())
    }
    fn deliver(&mut self, now: f64, tick: LocalTick) -> bool {
        if let Some(remote) = self.run.end.latest_remote() {
            (self.sink)(record(now, &tick, remote));
        }
        true
    }
    fn stop(&mut self, mut cause: Cause, tick: Option<LocalTick>) {
        let run = &mut *self.run;
        let (c, t) = (cause.culprit, cause.t);
        let detail = run.end.detail(c, &cause.cause, t);
        cause.detail = with_link_notes(detail, c, run.end.link_notes());
        let master_zeroed = run.end.site.zero_master();
        cause.record = tick
            .zip(run.end.latest_remote())
            .map(|(l, r)| record(t, &l, r));
        self.stop = Some(cause.into_site_stop(&run.labels, master_zeroed, None, Site::Remote));
    }
}

/// The remote site of a one-site run as the site loop drives it.
struct RemoteProcess<'a> {
    run: &'a mut RemoteOnly,
    stop: Option<Box<SafeStop>>,
    /// The local site said it finished.
    peer_finished: bool,
}

impl Side for RemoteProcess<'_> {
    type Tick = ReportMsg;
    fn proceed(&mut self) -> bool {
        self.peer_finished = self.run.end.peer().finished;
        !self.peer_finished
    }
    fn step(&mut self, now: f64) -> Result<ReportMsg, (Culprit, Fault)> {
        super::interrupt::check().and_then(|()| self.run.end.step(now))
    }
    fn panic(&self) -> Option<(Culprit, String)> {
        owned_panic(self.run.end.contained_panic())
    }
    fn deliver(&mut self, _now: f64, _tick: ReportMsg) -> bool {
        true
    }
    fn stop(&mut self, mut cause: Cause, _: Option<ReportMsg>) {
        let run = &mut *self.run;
        let (c, t) = (cause.culprit, cause.t);
        let detail = run.end.detail(c, &cause.cause, t);
        cause.detail = with_link_notes(detail, c, run.end.link_notes());
        let held = run.end.site.hold();
        self.stop = Some(cause.into_site_stop(&run.labels, false, held, Site::Local));
    }
}
