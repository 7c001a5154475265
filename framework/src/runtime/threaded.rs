//! The threaded real-time executor: each site on its own thread at the
//! run's rate, each with its end of the link (design §3). The
//! local site's thread is the calling one, paced by the wall clock; the
//! remote site's is paced by the wall clock too, or by the robot driver
//! when it blocks on its own control clock. Neither thread waits for the
//! other ([`super::sides`]). When one site faults or a plugin panics, that
//! site takes its safe action (zero force on the master, or the robot
//! holding), the other takes its own, and the run ends with one
//! [`SafeStop`].

use super::realtime::DeadlineMeter;
use super::site_loop::{self, Pacing};
use super::site_threads::{LocalLoop, RemoteLoop, Shared};
use super::start_line::StartLine;
use super::{BothSites, Deadlines, RealTimeOptions, SafeStop};
use crate::record::TickRecord;
use crate::signals::Vec3;

/// What a threaded run produced.
pub struct ThreadedRun {
    /// Each thread's deadline figures (local, remote).
    pub deadlines: Vec<Deadlines>,
    /// The safe stop, if the run ended in one.
    pub stop: Option<Box<SafeStop>>,
    /// What both ends of the link counted and measured.
    pub link: crate::record::LinkSummary,
}

/// Runs `run` with each site on its own thread until its scenario ends,
/// `max_seconds` pass, or it stops in its safe state. Each record goes to
/// `sink` (called on the local site's thread; it must not block).
pub fn run_threaded(
    run: BothSites,
    options: &RealTimeOptions,
    mut sink: impl FnMut(TickRecord),
) -> ThreadedRun {
    let BothSites {
        mut local,
        mut remote,
        ..
    } = run;
    let shared = Shared::new();
    let max_ticks = options.max_ticks();
    let robot_paces = remote.site.robot_paces();
    // The two threads begin their ticks together, once both have activated
    // their drivers (a real arm approaches its start in its activation).
    let line = &StartLine::shared_by(2);
    let (master_zeroed, local_deadlines, (remote_deadlines, robot_held)) =
        std::thread::scope(|scope| {
            let mut remote_side = RemoteLoop::new(&mut remote, Some(&shared));
            let remote_thread = scope.spawn(move || -> (Deadlines, Option<Vec3>) {
                let mut meter = DeadlineMeter::for_thread("remote", options, robot_paces);
                let pacing = Pacing::of(robot_paces);
                site_loop::run(&mut remote_side, pacing, line, max_ticks, Some(&mut meter));
                (meter.finish(), remote_side.held)
            });
            let mut meter = DeadlineMeter::for_thread("local", options, false);
            let mut side = LocalLoop::new(&mut local, &mut sink, Some(&shared));
            site_loop::run(&mut side, Pacing::Wall, line, max_ticks, Some(&mut meter));
            let master_zeroed = side.master_zeroed;
            let remote = remote_thread
                .join()
                .unwrap_or_else(|_| (Deadlines::default(), None));
            (master_zeroed, meter.finish(), remote)
        });
    let link = super::lockstep::link_summary(&local, &remote, "both");
    let stop = shared
        .cause
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .map(|c| c.into_stop(&local.labels, master_zeroed, robot_held, None));
    ThreadedRun {
        deadlines: vec![local_deadlines, remote_deadlines],
        stop,
        link,
    }
}
