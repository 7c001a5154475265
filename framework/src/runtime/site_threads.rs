//! Each site as a real-time loop drives it ([`Stepper`]), whether the other
//! site runs on another thread of this process ([`Shared`] joins them) or
//! in another process (only the link does).
//!
//! With threads, the remote site hands its ticks to the local one through a
//! bounded lock-free queue, and the local site records each of its ticks
//! with the newest; a site that stops raises a flag on which the other takes
//! its own safe action. A site alone in its process records the remote half
//! as the reports delivered it, and the other process learns of a stop from
//! its own watchdog.

use super::ends::{record, Cause, LocalEnd, RemoteEnd};
use super::local::LocalTick;
use super::safe_stop::Culprit;
use super::site_loop::Stepper;
use crate::plugin::{Fault, ReportMsg};
use crate::record::TickRecord;
use crate::signals::Vec3;
use crossbeam_queue::ArrayQueue;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Remote ticks in flight to the local thread.
const REMOTE_TICKS: usize = 256;

/// What the two threads of one run share.
pub(crate) struct Shared {
    /// The local site has finished: the remote thread ends too.
    done: AtomicBool,
    /// A site is stopping in its safe state: the other takes its own.
    stopping: AtomicBool,
    remote_ticks: ArrayQueue<ReportMsg>,
    /// The stop's cause, from the site that stopped first (fault path only).
    pub cause: Mutex<Option<Cause>>,
}

impl Shared {
    pub fn new() -> Self {
        Shared {
            done: AtomicBool::new(false),
            stopping: AtomicBool::new(false),
            remote_ticks: ArrayQueue::new(REMOTE_TICKS),
            cause: Mutex::new(None),
        }
    }

    fn stop(&self, cause: Cause) {
        let mut slot = self.cause.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert(cause);
        self.stopping.store(true, Ordering::Release);
    }

    fn stopping(shared: Option<&Self>) -> bool {
        shared.is_some_and(|s| s.stopping.load(Ordering::Acquire))
    }
}

/// A link's stop explained with what the link counted (refused frames say
/// why a site heard nothing authentic). Fault path only.
pub(crate) fn with_link_notes(
    detail: Option<String>,
    culprit: Culprit,
    notes: Vec<String>,
) -> Option<String> {
    if culprit != Culprit::Link || notes.is_empty() {
        return detail;
    }
    Some(match detail {
        Some(d) => format!("{d}; {}", notes.join("; ")),
        None => notes.join("; "),
    })
}

/// The local site in a real-time loop; each of its ticks is recorded with
/// the newest remote tick.
pub(crate) struct LocalLoop<'a, F> {
    pub end: &'a mut LocalEnd,
    pub sink: &'a mut F,
    /// The remote site's thread, when it runs in this process.
    pub shared: Option<&'a Shared>,
    /// The newest remote tick from the other thread.
    pub latest: Option<ReportMsg>,
    /// Whether zeroing the master worked (true until it was needed).
    pub master_zeroed: bool,
    /// The stop, when no other thread keeps it.
    pub cause: Option<Cause>,
}

impl<'a, F: FnMut(TickRecord)> LocalLoop<'a, F> {
    pub fn new(end: &'a mut LocalEnd, sink: &'a mut F, shared: Option<&'a Shared>) -> Self {
        LocalLoop {
            end,
            sink,
            shared,
            latest: None,
            master_zeroed: true,
            cause: None,
        }
    }

    fn remote(&self) -> Option<&ReportMsg> {
        match self.shared {
            Some(_) => self.latest.as_ref(),
            None => self.end.latest_remote(),
        }
    }
}

impl<F: FnMut(TickRecord)> Stepper for LocalLoop<'_, F> {
    type Tick = LocalTick;
    fn activate(&mut self) -> Result<(), (Culprit, Fault)> {
        let activated = self.end.site.activate_driver();
        activated.map_err(|f| (Culprit::Haptic, f))
    }
    fn deactivate(&mut self) -> Option<(Culprit, Fault)> {
        let deactivated = self.end.site.deactivate_driver();
        deactivated.err().map(|f| (Culprit::Haptic, f))
    }
    fn proceed(&mut self) -> bool {
        if Shared::stopping(self.shared) {
            self.master_zeroed = self.end.site.zero_master();
            return false;
        }
        !self.end.site.finished()
    }
    /// Tells the remote site that the operator is done.
    fn finish(&mut self, now: f64) {
        match self.shared {
            Some(s) => s.done.store(true, Ordering::Release),
            None => self.end.finish_link(now),
        }
    }
    fn step(&mut self, now: f64) -> Result<LocalTick, (Culprit, Fault)> {
        let outcome = super::interrupt::check().and_then(|()| self.end.step(now));
        if let Some(s) = self.shared {
            while let Some(r) = s.remote_ticks.pop() {
                self.latest = Some(r);
            }
        }
        outcome
    }
    fn panic(&self) -> Option<(Culprit, &str)> {
        self.end.contained_panic()
    }
    fn deliver(&mut self, now: f64, tick: LocalTick) -> bool {
        if let Some(r) = self.remote() {
            let record = record(now, &tick, r);
            (self.sink)(record);
        }
        true
    }
    fn stop(&mut self, mut cause: Cause, tick: Option<LocalTick>) {
        let (c, t) = (cause.culprit, cause.t);
        let detail = self.end.detail(c, &cause.cause, t);
        cause.detail = with_link_notes(detail, c, self.end.link_notes());
        self.master_zeroed = match cause.ended {
            true => c != Culprit::Haptic,
            false => self.end.site.zero_master(),
        };
        cause.record = tick.zip(self.remote()).map(|(l, r)| record(t, &l, r));
        match self.shared {
            Some(s) => s.stop(cause),
            None => self.cause = Some(cause),
        }
    }
}

/// The remote site in a real-time loop.
pub(crate) struct RemoteLoop<'a> {
    pub end: &'a mut RemoteEnd,
    /// The local site's thread, when it runs in this process.
    pub shared: Option<&'a Shared>,
    /// Where the robot holds, once this site took its safe action.
    pub held: Option<Vec3>,
    /// The local site said it finished.
    pub peer_finished: bool,
    /// The stop, when no other thread keeps it.
    pub cause: Option<Cause>,
}

impl<'a> RemoteLoop<'a> {
    pub fn new(end: &'a mut RemoteEnd, shared: Option<&'a Shared>) -> Self {
        RemoteLoop {
            end,
            shared,
            held: None,
            peer_finished: false,
            cause: None,
        }
    }
}

impl Stepper for RemoteLoop<'_> {
    type Tick = ReportMsg;
    fn activate(&mut self) -> Result<(), (Culprit, Fault)> {
        let activated = self.end.site.activate_driver();
        activated.map_err(|f| (Culprit::Robot, f))
    }
    fn deactivate(&mut self) -> Option<(Culprit, Fault)> {
        let deactivated = self.end.site.deactivate_driver();
        deactivated.err().map(|f| (Culprit::Robot, f))
    }
    fn proceed(&mut self) -> bool {
        if Shared::stopping(self.shared) {
            self.held = self.end.site.hold();
            return false;
        }
        self.peer_finished = match self.shared {
            Some(s) => s.done.load(Ordering::Acquire),
            None => self.end.peer().finished,
        };
        !self.peer_finished
    }
    fn step(&mut self, now: f64) -> Result<ReportMsg, (Culprit, Fault)> {
        // With threads, the local site hears the interrupt for both.
        match self.shared {
            Some(_) => self.end.step(now),
            None => super::interrupt::check().and_then(|()| self.end.step(now)),
        }
    }
    fn panic(&self) -> Option<(Culprit, &str)> {
        self.end.contained_panic()
    }
    fn deliver(&mut self, _now: f64, tick: ReportMsg) -> bool {
        // Keep the newest: when the queue is full, the oldest goes.
        if let Some(s) = self.shared {
            if let Err(tick) = s.remote_ticks.push(tick) {
                let _ = s.remote_ticks.pop();
                let _ = s.remote_ticks.push(tick);
            }
        }
        true
    }
    fn stop(&mut self, mut cause: Cause, _: Option<ReportMsg>) {
        let (c, t, ended) = (cause.culprit, cause.t, cause.ended);
        let detail = self.end.detail(c, &cause.cause, t);
        cause.detail = with_link_notes(detail, c, self.end.link_notes());
        // The cause first, the hold after: holding a robot whose driver
        // just failed may take its own timeout, and the local site must
        // learn the real cause before its watchdog calls the link silent.
        match self.shared {
            Some(s) => s.stop(cause),
            None => self.cause = Some(cause),
        }
        // A deactivated robot held or ended on its own; it says which.
        if !ended {
            self.held = self.end.site.hold();
        }
    }
}
