//! The threaded real-time executor: each site on its own thread at the
//! run's rate, each with its end of the link (DESIGN §3). The
//! local site's thread is the calling one, paced by the wall clock; the
//! remote site's is paced by the wall clock too, or by the robot driver
//! when it blocks on its own control clock.
//!
//! The remote thread hands its ticks to the local one through a bounded
//! lock-free queue; the local thread pairs each of its ticks with the newest
//! remote tick for the record. Neither thread waits for the other. When one
//! site faults or a plugin panics, that site takes its safe action (zero
//! force on the master, or the robot holding) and raises a flag on which
//! the other takes its own, and the run ends with one [`SafeStop`].

use super::ends::{record, Cause, LocalEnd, RemoteEnd};
use super::local::LocalTick;
use super::realtime::{pacing, privileges, DeadlineMeter};
use super::safe_stop::Culprit;
use super::site_loop::{self, Pacing, Side};
use super::{BothSites, Deadlines, RealTimeOptions, SafeStop, TickRecord};
use crate::plugin::{Fault, ReportMsg};
use crate::signals::Vec3;
use crossbeam_queue::ArrayQueue;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Remote ticks in flight to the local thread.
const REMOTE_TICKS: usize = 256;

struct Shared {
    /// The local site has finished: the remote thread ends too.
    done: AtomicBool,
    /// A site is stopping in its safe state: the other takes its own.
    stopping: AtomicBool,
    remote_ticks: ArrayQueue<ReportMsg>,
    /// The stop's cause, from the site that stopped first (fault path only).
    cause: Mutex<Option<Cause>>,
}

impl Shared {
    fn stop(&self, cause: Cause) {
        let mut slot = self.cause.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert(cause);
        self.stopping.store(true, Ordering::Release);
    }
}

/// A site's (or its link end's) panic with the message copied (only on
/// the fault path: no panic, no allocation).
pub(crate) fn owned_panic(panic: Option<(Culprit, &str)>) -> Option<(Culprit, String)> {
    panic.map(|(c, m)| (c, m.to_string()))
}

/// What a threaded run produced.
pub struct ThreadedRun {
    /// Each thread's deadline figures (local, remote).
    pub deadlines: Vec<Deadlines>,
    /// The safe stop, if the run ended in one.
    pub stop: Option<Box<SafeStop>>,
    /// What both ends of the link counted and measured.
    pub link: crate::report::LinkSummary,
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
        labels,
        ..
    } = run;
    let shared = Shared {
        done: AtomicBool::new(false),
        stopping: AtomicBool::new(false),
        remote_ticks: ArrayQueue::new(REMOTE_TICKS),
        cause: Mutex::new(None),
    };
    let max_ticks = (options.max_seconds * options.rate_hz).round() as u64;
    let robot_paces = remote.site.robot_paces();
    let start = Instant::now();
    let (master_zeroed, local_deadlines, (remote_deadlines, robot_held)) =
        std::thread::scope(|scope| {
            let shared = &shared;
            let mut remote_side = RemoteThread {
                end: &mut remote,
                shared,
                held: None,
            };
            let remote_thread = scope.spawn(move || -> (Deadlines, Option<Vec3>) {
                let mut notes = privileges(options);
                notes.push(pacing(robot_paces, options.rate_hz));
                let mut meter =
                    DeadlineMeter::new("remote", options.rate_hz, max_ticks, notes, robot_paces);
                site_loop::run(
                    &mut remote_side,
                    Pacing::of(robot_paces),
                    start,
                    max_ticks,
                    Some(&mut meter),
                );
                (meter.finish(), remote_side.held)
            });

            let mut notes = privileges(options);
            notes.push(pacing(false, options.rate_hz));
            let mut meter = DeadlineMeter::new("local", options.rate_hz, max_ticks, notes, false);
            let mut local_side = LocalThread {
                end: &mut local,
                shared,
                sink: &mut sink,
                latest: None,
                master_zeroed: true,
            };
            site_loop::run(
                &mut local_side,
                Pacing::Wall,
                start,
                max_ticks,
                Some(&mut meter),
            );
            let master_zeroed = local_side.master_zeroed;
            let remote = remote_thread
                .join()
                .unwrap_or_else(|_| (Deadlines::default(), None));
            (master_zeroed, meter.finish(), remote)
        });
    let link = super::both_sites::link_summary(&local, &remote, "both");
    let stop = shared
        .cause
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .map(|c| c.into_stop(&labels, master_zeroed, robot_held));
    ThreadedRun {
        deadlines: vec![local_deadlines, remote_deadlines],
        stop,
        link,
    }
}

/// The remote site's thread as the site loop drives it.
struct RemoteThread<'a> {
    end: &'a mut RemoteEnd,
    shared: &'a Shared,
    /// Where the robot holds, once this site took its safe action.
    held: Option<Vec3>,
}

impl Side for RemoteThread<'_> {
    type Tick = ReportMsg;
    fn proceed(&mut self) -> bool {
        if self.shared.stopping.load(Ordering::Acquire) {
            self.held = self.end.site.hold();
            return false;
        }
        !self.shared.done.load(Ordering::Acquire)
    }
    fn step(&mut self, now: f64) -> Result<ReportMsg, (Culprit, Fault)> {
        self.end.step(now)
    }
    fn panic(&self) -> Option<(Culprit, String)> {
        owned_panic(self.end.contained_panic())
    }
    fn deliver(&mut self, _now: f64, tick: ReportMsg) -> bool {
        // Keep the newest: when the queue is full, the oldest goes.
        if let Err(tick) = self.shared.remote_ticks.push(tick) {
            let _ = self.shared.remote_ticks.pop();
            let _ = self.shared.remote_ticks.push(tick);
        }
        true
    }
    fn stop(&mut self, mut cause: Cause, _: Option<ReportMsg>) {
        cause.detail = self.end.detail(cause.culprit, &cause.cause, cause.t);
        // The cause first, the hold after: holding a robot whose driver
        // just failed may take its own timeout, and the local site must
        // learn the real cause before its watchdog calls the link silent.
        self.shared.stop(cause);
        self.held = self.end.site.hold();
    }
}

/// The local site's thread as the site loop drives it: each of its ticks
/// is recorded with the newest remote tick.
struct LocalThread<'a, F> {
    end: &'a mut LocalEnd,
    shared: &'a Shared,
    sink: &'a mut F,
    latest: Option<ReportMsg>,
    /// Whether zeroing the master worked (true until it was needed).
    master_zeroed: bool,
}

impl<F: FnMut(TickRecord)> Side for LocalThread<'_, F> {
    type Tick = LocalTick;
    fn proceed(&mut self) -> bool {
        if self.shared.stopping.load(Ordering::Acquire) {
            self.master_zeroed = self.end.site.zero_master();
            return false;
        }
        !self.end.site.finished()
    }
    fn finish(&mut self, _now: f64) {
        self.shared.done.store(true, Ordering::Release);
    }
    fn step(&mut self, now: f64) -> Result<LocalTick, (Culprit, Fault)> {
        let outcome = super::interrupt::check().and_then(|()| self.end.step(now));
        while let Some(r) = self.shared.remote_ticks.pop() {
            self.latest = Some(r);
        }
        outcome
    }
    fn panic(&self) -> Option<(Culprit, String)> {
        owned_panic(self.end.contained_panic())
    }
    fn deliver(&mut self, now: f64, tick: LocalTick) -> bool {
        if let Some(r) = &self.latest {
            (self.sink)(record(now, &tick, r));
        }
        true
    }
    fn stop(&mut self, mut cause: Cause, tick: Option<LocalTick>) {
        cause.detail = self.end.detail(cause.culprit, &cause.cause, cause.t);
        self.master_zeroed = self.end.site.zero_master();
        let t = cause.t;
        cause.record = tick
            .zip(self.latest.as_ref())
            .map(|(l, r)| record(t, &l, r));
        self.shared.stop(cause);
    }
}
