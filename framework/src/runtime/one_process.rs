//! One site per process (`mmt run ENV --site local|remote`): the operator's
//! machine runs the local site, the robot's machine the remote one, and the
//! link joins them over the network (design §3). Each process runs
//! its site at the run's rate, paced like a thread of the threaded executor.
//!
//! Ending: the local site ends when its scenario (or operator) does and
//! tells the remote end through [`Link::finish`]; the remote site ends when
//! it hears that. Each end has a watchdog: the local one on reports
//! ([`super::Watchdog`]), the remote one on anything authentic from the
//! local site, commands or heartbeats ([`Link::peer`]), since a held clutch
//! sends no command. Either watchdog puts its own site in its safe state.

use super::ends::{Cause, LocalEnd, RemoteEnd, LINK_SILENT};
use super::realtime::DeadlineMeter;
use super::safe_stop::{Culprit, StopCause};
use super::site_loop::{self, Pacing};
use super::site_threads::{with_link_notes, LocalLoop, RemoteLoop};
use super::start_line::StartLine;
use super::{Deadlines, RealTimeOptions, SafeStop};
use crate::plugin::Site;
use crate::record::TickRecord;
use std::time::{Duration, Instant};

/// What a one-site run produced.
pub struct SiteRun {
    /// The site's deadline figures.
    pub deadlines: Deadlines,
    /// The safe stop, if the run ended in one.
    pub stop: Option<Box<SafeStop>>,
    /// The remote site heard the local site finish (remote runs only).
    pub peer_finished: bool,
}

/// Runs a local site built with [`super::build_local_site`] in real
/// time, from when the link reports the remote site reachable (a stop in
/// the safe state if that takes longer than `run.startup_timeout_s`) until its scenario ends, `max_seconds` pass, or it stops in its
/// safe state (zero force on the master). Each tick's record, paired with
/// the newest report from the remote site, goes to `sink`.
pub fn run_local_site(
    run: &mut LocalEnd,
    options: &RealTimeOptions,
    mut sink: impl FnMut(TickRecord),
) -> SiteRun {
    let mut meter = DeadlineMeter::for_thread("local", options, false);
    let mut side = LocalLoop::new(run, &mut sink, None);
    // Start when the remote site is heard, as an operator would: no tick
    // and no force before the robot reports.
    match await_remote(side.end) {
        Some(cause) => {
            side.master_zeroed = side.end.site.zero_master();
            side.cause = Some(cause);
        }
        None => {
            let (line, max_ticks) = (StartLine::alone(), options.max_ticks());
            site_loop::run(&mut side, Pacing::Wall, &line, max_ticks, Some(&mut meter));
        }
    }
    let (labels, zeroed) = (&side.end.labels, side.master_zeroed);
    let stop = (side.cause).map(|c| c.into_stop(labels, zeroed, None, Some(Site::Remote)));
    SiteRun {
        deadlines: meter.finish(),
        stop,
        peer_finished: false,
    }
}

/// Waits until the link reports the remote site reachable; the stop, if
/// that takes longer than `run.startup_timeout_s`.
fn await_remote(end: &LocalEnd) -> Option<Cause> {
    let waiting = Instant::now();
    while !end.peer().reachable {
        let t = waiting.elapsed().as_secs_f64();
        if t > end.watchdog.startup_s {
            let detail = with_link_notes(Some(end.silence(t)), Culprit::Link, end.link_notes());
            return Some(Cause {
                tick: 0,
                t,
                culprit: Culprit::Link,
                cause: StopCause::Fault(LINK_SILENT),
                detail,
                record: None,
                ended: false,
            });
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

/// Runs a remote site built with [`super::build_remote_site`] in real
/// time until the local site says it finished, `max_seconds` pass, or it
/// stops in its safe state (the robot holding). Paced by the robot driver
/// when it has a clock, else by the wall clock.
pub fn run_remote_site(run: &mut RemoteEnd, options: &RealTimeOptions) -> SiteRun {
    let robot_paces = run.site.robot_paces();
    let mut meter = DeadlineMeter::for_thread("remote", options, robot_paces);
    let mut side = RemoteLoop::new(run, None);
    let (pacing, line, max_ticks) = (
        Pacing::of(robot_paces),
        StartLine::alone(),
        options.max_ticks(),
    );
    site_loop::run(&mut side, pacing, &line, max_ticks, Some(&mut meter));
    let cause = side.cause.take();
    let stop = cause.map(|c| c.into_stop(&side.end.labels, false, side.held, Some(Site::Local)));
    SiteRun {
        deadlines: meter.finish(),
        stop,
        peer_finished: side.peer_finished,
    }
}
