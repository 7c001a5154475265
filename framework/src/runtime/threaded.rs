//! The threaded real-time executor: each site on its own thread at the
//! run's rate, joined by the two ends of a split link (DESIGN §3). The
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

use super::ends::{record, Cause};
use super::realtime::{pacing, privileges, wait_until, DeadlineMeter};
use super::remote::RemoteTick;
use super::safe_stop::{Culprit, StopCause};
use super::{Deadlines, Lockstep, RealTimeOptions, SafeStop, TickRecord};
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
    remote_ticks: ArrayQueue<RemoteTick>,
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

/// A site's panic, else its link end's, with the message copied (only on
/// the fault path: no panic, no allocation).
pub(crate) fn owned_panic(
    site: Option<(Culprit, &str)>,
    link: &dyn crate::plugin::Link,
) -> Option<(Culprit, String)> {
    site.or_else(|| link.contained_panic().map(|m| (Culprit::Link, m)))
        .map(|(c, m)| (c, m.to_string()))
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
/// `sink` (called on the local site's thread; it must not block). A link
/// that cannot be split hands the run back with the reason, for
/// [`super::run_realtime`].
pub fn run_threaded(
    mut run: Lockstep,
    options: &RealTimeOptions,
    mut sink: impl FnMut(TickRecord),
) -> Result<ThreadedRun, Box<(Lockstep, String)>> {
    let Some((mut local_link, mut remote_link)) = run.link.split() else {
        return Err(Box::new((
            run,
            "the link cannot be split into two ends, so both sites share one thread".into(),
        )));
    };
    let Lockstep {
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
    let mut master_zeroed = true;
    let (local_deadlines, (remote_deadlines, robot_held)) = std::thread::scope(|scope| {
        let shared = &shared;
        let (remote, remote_link) = (&mut remote, &mut remote_link);
        let remote_thread = scope.spawn(move || -> (Deadlines, Option<Vec3>) {
            let mut notes = privileges(options);
            notes.push(pacing(robot_paces, options.rate_hz));
            let mut meter =
                DeadlineMeter::new("remote", options.rate_hz, max_ticks, notes, robot_paces);
            loop {
                if shared.stopping.load(Ordering::Acquire) {
                    return (meter.finish(), remote.site.hold());
                }
                if shared.done.load(Ordering::Acquire) || meter.ticks() >= max_ticks {
                    return (meter.finish(), None);
                }
                let k = meter.ticks();
                let slot = meter.slot(start, k);
                if !robot_paces {
                    wait_until(slot);
                }
                let began = Instant::now();
                let now = (began - start).as_secs_f64();
                let outcome = remote.step(remote_link.as_mut(), now);
                meter.record(slot, began, Instant::now());
                let panic = owned_panic(remote.site.contained_panic(), remote_link.as_ref());
                let (culprit, cause) = match (panic, outcome) {
                    (None, Ok(tick)) => {
                        // Keep the newest: when the queue is full, the oldest goes.
                        if let Err(tick) = shared.remote_ticks.push(tick) {
                            let _ = shared.remote_ticks.pop();
                            let _ = shared.remote_ticks.push(tick);
                        }
                        continue;
                    }
                    (Some((c, m)), _) => (c, StopCause::Panicked(m)),
                    (None, Err((c, f))) => (c, StopCause::of(c, f)),
                };
                let detail = remote.detail(culprit, &cause, now);
                // The cause first, the hold after: holding a robot whose
                // driver just failed may take its own timeout, and the local
                // site must learn the real cause before its watchdog calls
                // the link silent.
                shared.stop(Cause {
                    tick: k + 1,
                    t: now,
                    culprit,
                    cause,
                    detail,
                    record: None,
                });
                let held = remote.site.hold();
                return (meter.finish(), held);
            }
        });

        let mut notes = privileges(options);
        notes.push(pacing(false, options.rate_hz));
        let mut meter = DeadlineMeter::new("local", options.rate_hz, max_ticks, notes, false);
        let mut latest: Option<RemoteTick> = None;
        loop {
            if shared.stopping.load(Ordering::Acquire) {
                master_zeroed = local.site.zero_master();
                break;
            }
            if local.site.finished() || meter.ticks() >= max_ticks {
                shared.done.store(true, Ordering::Release);
                break;
            }
            let k = meter.ticks();
            let slot = meter.slot(start, k);
            wait_until(slot);
            let began = Instant::now();
            let now = (began - start).as_secs_f64();
            let outcome =
                super::interrupt::check().and_then(|()| local.step(local_link.as_mut(), now));
            while let Some(r) = shared.remote_ticks.pop() {
                latest = Some(r);
            }
            meter.record(slot, began, Instant::now());
            let panic = owned_panic(local.site.contained_panic(), local_link.as_ref());
            let (culprit, cause, tick) = match (panic, outcome) {
                (None, Ok(tick)) => {
                    if let Some(r) = &latest {
                        sink(record(now, &tick, r));
                    }
                    continue;
                }
                (Some((c, m)), o) => (c, StopCause::Panicked(m), o.ok()),
                (None, Err((c, f))) => (c, StopCause::of(c, f), None),
            };
            let detail = local.detail(culprit, &cause, now);
            master_zeroed = local.site.zero_master();
            shared.stop(Cause {
                tick: k + 1,
                t: now,
                culprit,
                cause,
                detail,
                record: tick.zip(latest.as_ref()).map(|(l, r)| record(now, &l, r)),
            });
            break;
        }
        let local_deadlines = meter.finish();
        let remote = remote_thread
            .join()
            .unwrap_or_else(|_| (Deadlines::default(), None));
        (local_deadlines, remote)
    });
    let (local_counts, remote_counts) = (local_link.stats(), remote_link.stats());
    let mut notes = local_link.notes();
    notes.extend(remote_link.notes());
    let link = crate::report::LinkSummary {
        ends: "both".into(),
        commands: local_counts.0.merged(remote_counts.0),
        reports: local_counts.1.merged(remote_counts.1),
        out_of_order: local.stale + remote.stale,
        notes,
    };
    let stop = shared
        .cause
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .map(|c| c.into_stop(&labels, master_zeroed, robot_held));
    Ok(ThreadedRun {
        deadlines: vec![local_deadlines, remote_deadlines],
        stop,
        link,
    })
}
