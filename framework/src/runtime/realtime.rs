//! The real-time executor: the lockstep run paced by the wall clock at the
//! run's rate (or by the robot driver, when it blocks on its own 1 kHz
//! clock), with deadline accounting and optional SCHED_FIFO and memory
//! locking that degrade to a warning when the process may not have them.
//!
//! Both sites run on this one thread, one after the other in each period:
//! on a single machine that is the lowest-latency arrangement, and the link
//! plugin still decides what reaches the other site when.
//!
//! A tick is late when it finishes after the end of its period. Late ticks
//! are not skipped: the next one starts at once, so a transient overload
//! shows as a run of late ticks rather than as lost ones.

use super::{Lockstep, SafeStop, TickRecord};
use serde::Serialize;
use std::time::{Duration, Instant};

/// Upper edges of the lateness histogram's buckets, s (the last bucket is
/// everything beyond the last edge).
pub const LATENESS_EDGES_S: [f64; 5] = [0.0, 1e-4, 5e-4, 1e-3, 5e-3];

/// How to run in real time.
#[derive(Clone, Debug, PartialEq)]
pub struct RealTimeOptions {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Stop after this much time, s.
    pub max_seconds: f64,
    /// Ask for SCHED_FIFO at this priority (1-99).
    pub sched_fifo: Option<i32>,
    /// Lock the process's memory (no page faults on the tick path).
    pub lock_memory: bool,
}

/// The deadline figures of a real-time run, for one thread.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Deadlines {
    /// Which site's thread (`local`, `remote`, or `both sites`).
    pub site: String,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks that finished after the end of their period.
    pub late: u64,
    /// The worst lateness, s.
    pub worst_lateness_s: f64,
    /// The longest a tick took, s.
    pub worst_tick_s: f64,
    /// Median tick time, s.
    pub median_tick_s: f64,
    /// Ticks per lateness bucket: on time, then up to 0.1, 0.5, 1, 5 ms late,
    /// then more.
    pub lateness_histogram: [u64; 6],
    /// What the executor was granted or refused (scheduler, memory lock,
    /// pacing).
    pub notes: Vec<String>,
}

impl Deadlines {
    /// The labels of [`Deadlines::lateness_histogram`]'s buckets.
    pub const BUCKETS: [&'static str; 6] = [
        "on time",
        "<= 0.1 ms late",
        "<= 0.5 ms late",
        "<= 1 ms late",
        "<= 5 ms late",
        "> 5 ms late",
    ];
}

/// Accumulates one thread's deadline figures; allocated before the first tick.
pub(crate) struct DeadlineMeter {
    d: Deadlines,
    period: Duration,
    took: Vec<f64>,
}

impl DeadlineMeter {
    pub fn new(site: &str, rate_hz: f64, max_ticks: u64, notes: Vec<String>) -> Self {
        DeadlineMeter {
            d: Deadlines {
                site: site.into(),
                rate_hz,
                notes,
                ..Default::default()
            },
            period: Duration::from_secs_f64(1.0 / rate_hz),
            took: Vec::with_capacity(max_ticks.min(10_000_000) as usize),
        }
    }

    /// The start of tick `k`'s slot.
    pub fn slot(&self, start: Instant, k: u64) -> Instant {
        start + self.period.mul_f64(k as f64)
    }

    /// Records a tick that had `slot` and ran from `began` to `ended`.
    pub fn record(&mut self, slot: Instant, began: Instant, ended: Instant) {
        let d = &mut self.d;
        let tick_s = (ended - began).as_secs_f64();
        let end_of_slot = slot + self.period;
        let late = ended > end_of_slot;
        let lateness = ended.saturating_duration_since(end_of_slot).as_secs_f64();
        d.ticks += 1;
        if late {
            d.late += 1;
        }
        d.worst_lateness_s = d.worst_lateness_s.max(lateness);
        d.worst_tick_s = d.worst_tick_s.max(tick_s);
        d.lateness_histogram[if late { bucket(lateness).max(1) } else { 0 }] += 1;
        if self.took.len() < self.took.capacity() {
            self.took.push(tick_s);
        }
    }

    pub fn ticks(&self) -> u64 {
        self.d.ticks
    }

    pub fn finish(mut self) -> Deadlines {
        if !self.took.is_empty() {
            self.took.sort_by(f64::total_cmp);
            self.d.median_tick_s = self.took[self.took.len() / 2];
        }
        self.d
    }
}

fn bucket(lateness: f64) -> usize {
    LATENESS_EDGES_S
        .iter()
        .position(|edge| lateness <= *edge)
        .unwrap_or(LATENESS_EDGES_S.len())
}

/// Asks for SCHED_FIFO; a note either way.
pub(crate) fn request_fifo(priority: i32) -> String {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        // SAFETY: plain syscall on the calling thread with a valid pointer.
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
            return format!("SCHED_FIFO priority {priority} granted");
        }
        format!(
            "warning: SCHED_FIFO priority {priority} was refused ({}); running under the default scheduler (grant CAP_SYS_NICE or an rtprio limit in /etc/security/limits.conf)",
            std::io::Error::last_os_error()
        )
    }
    #[cfg(not(target_os = "linux"))]
    {
        format!("warning: SCHED_FIFO priority {priority} is only available on Linux; running under the default scheduler")
    }
}

/// Locks memory; a note either way.
pub(crate) fn lock_memory() -> String {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: plain syscall.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
            return "memory locked (mlockall)".into();
        }
        format!(
            "warning: mlockall was refused ({}); pages may fault on the tick path (raise the memlock limit)",
            std::io::Error::last_os_error()
        )
    }
    #[cfg(not(target_os = "linux"))]
    {
        "warning: memory locking is only available on Linux".into()
    }
}

/// Waits until `deadline`: sleeps while far from it, spins the last 200 µs
/// (a sleep's wake-up is too coarse for a 1 ms period).
pub(crate) fn wait_until(deadline: Instant) {
    const SPIN: Duration = Duration::from_micros(200);
    loop {
        let now = Instant::now();
        if now >= deadline {
            return;
        }
        let left = deadline - now;
        if left > SPIN {
            std::thread::sleep(left - SPIN);
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Runs `run` in real time until its scenario ends, `max_seconds` pass or
/// it stops in its safe state; every record goes to `sink` (which must not
/// block: a logger behind it should drop and count). Returns the deadline
/// figures and the safe stop, if the run ended in one.
pub fn run_realtime(
    run: &mut Lockstep,
    options: &RealTimeOptions,
    mut sink: impl FnMut(TickRecord),
) -> (Deadlines, Option<Box<SafeStop>>) {
    let mut notes = privileges(options);
    let paced_by_robot = run.robot_paces();
    notes.push(pacing(paced_by_robot, options.rate_hz));
    let max_ticks = (options.max_seconds * options.rate_hz).round() as u64;
    let mut meter = DeadlineMeter::new("both sites", options.rate_hz, max_ticks, notes);
    let start = Instant::now();
    let mut stop = None;
    while !run.finished() && meter.ticks() < max_ticks {
        let slot = meter.slot(start, meter.ticks());
        if !paced_by_robot {
            wait_until(slot);
        }
        let began = Instant::now();
        let result = run.step();
        meter.record(slot, began, Instant::now());
        match result {
            Ok(record) => sink(record),
            Err(s) => {
                if let Some(r) = s.record {
                    sink(r);
                }
                stop = Some(s);
                break;
            }
        }
    }
    (meter.finish(), stop)
}

/// Asks for what `options` wants; a note for each.
pub(crate) fn privileges(options: &RealTimeOptions) -> Vec<String> {
    let mut notes = Vec::new();
    if let Some(p) = options.sched_fifo {
        notes.push(request_fifo(p));
    }
    if options.lock_memory {
        notes.push(lock_memory());
    }
    notes
}

/// How a thread is paced.
pub(crate) fn pacing(by_robot: bool, rate_hz: f64) -> String {
    if by_robot {
        "paced by the robot driver's clock".into()
    } else {
        format!("paced by the wall clock at {rate_hz} Hz")
    }
}

#[cfg(test)]
mod tests {
    use super::bucket;

    #[test]
    fn lateness_falls_in_the_right_bucket() {
        assert_eq!(bucket(0.0), 0);
        assert_eq!(bucket(5e-5), 1);
        assert_eq!(bucket(1e-4), 1);
        assert_eq!(bucket(2e-4), 2);
        assert_eq!(bucket(9e-4), 3);
        assert_eq!(bucket(4e-3), 4);
        assert_eq!(bucket(1.0), 5);
    }
}
