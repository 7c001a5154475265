//! What real-time loops share: the deadline meter, the wait for a tick's
//! slot, and the optional SCHED_FIFO and memory locking that degrade to a
//! warning when the process may not have them. A real-time loop is paced by
//! the wall clock at the run's rate, or by the robot driver when it blocks
//! on its own 1 kHz clock ([`super::site_loop::Pacing`]).
//!
//! A tick is late when it finishes after the end of its period. Late ticks
//! are not skipped: the next one starts at once, so a transient overload
//! shows as a run of late ticks rather than as lost ones.

use hdrhistogram::Histogram;
use serde::Serialize;
use std::time::{Duration, Instant};

/// Upper edges of the lateness histogram's buckets, s (the last bucket is
/// everything beyond the last edge).
pub const LATENESS_EDGES_S: [f64; 5] = [0.0, 1e-4, 5e-4, 1e-3, 5e-3];

/// How to run in real time.
#[derive(Clone, Copy, Debug, PartialEq)]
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

impl RealTimeOptions {
    /// The ticks `max_seconds` allows.
    pub(crate) fn max_ticks(&self) -> u64 {
        (self.max_seconds * self.rate_hz).round() as u64
    }
}

/// The deadline figures of a real-time run, for one thread.
///
/// A thread paced by the wall clock is judged against its schedule
/// (lateness). A thread paced by the robot driver's clock (the robot sends
/// a state each of its cycles and the tick waits for it) has no schedule of
/// its own: it is judged by the robot's period, its jitter and the states
/// it missed, and the lateness fields stay zero.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Deadlines {
    /// Which site's thread (`local`, `remote`, or `both sites`).
    pub site: String,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Whether the robot driver's clock paced this thread.
    pub paced_by_robot: bool,
    /// Robot-paced: the median interval between consecutive ticks (the
    /// robot's period as the tick saw it), s.
    pub period_median_s: Option<f64>,
    /// Robot-paced: the 99th percentile of |interval − median|, s.
    pub period_jitter_p99_s: Option<f64>,
    /// Robot-paced: the states the tick never saw (an interval of n
    /// periods missed n − 1 of them).
    pub missed_states: u64,
    /// The thread's CPU time over the run's wall time: what waiting costs
    /// (a spinning wait is 1.0).
    pub cpu_fraction: Option<f64>,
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

/// Ticks that ended after their slot, over every wall-paced real-time
/// thread of this process since it started: a live figure for a progress
/// line, read while the run goes (the run's [`Deadlines`] are the record).
/// An atomic add, so the tick path stays free of locks and allocation.
static LATE_TICKS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The late ticks so far (a process-wide counter the deadline meter adds to).
pub fn late_ticks_so_far() -> u64 {
    LATE_TICKS.load(std::sync::atomic::Ordering::Relaxed)
}

/// Accumulates one thread's deadline figures; allocated before the first tick.
pub(crate) struct DeadlineMeter {
    d: Deadlines,
    period: Duration,
    /// Each tick's compute time, ns.
    took: Histogram<u64>,
    /// Robot-paced: intervals between consecutive tick ends, ns.
    intervals: Histogram<u64>,
    previous: Option<Instant>,
    began: Instant,
    cpu_at_start: Option<f64>,
}

impl DeadlineMeter {
    pub fn new(site: &str, rate_hz: f64, notes: Vec<String>, paced_by_robot: bool) -> Self {
        DeadlineMeter {
            d: Deadlines {
                site: site.into(),
                rate_hz,
                notes,
                paced_by_robot,
                ..Default::default()
            },
            period: Duration::from_secs_f64(1.0 / rate_hz),
            took: nanoseconds(),
            intervals: nanoseconds(),
            previous: None,
            began: Instant::now(),
            cpu_at_start: thread_cpu_seconds(),
        }
    }

    /// The meter of a real-time thread of `site` run with `options`, noting
    /// what it was granted (scheduler, memory lock) and how it is paced.
    pub fn for_thread(site: &str, options: &RealTimeOptions, robot_paces: bool) -> Self {
        let mut notes = Vec::new();
        notes.extend(options.sched_fifo.map(request_fifo));
        notes.extend(options.lock_memory.then(lock_memory));
        notes.push(match robot_paces {
            true => "paced by the robot driver's clock".into(),
            false => format!("paced by the wall clock at {} Hz", options.rate_hz),
        });
        DeadlineMeter::new(site, options.rate_hz, notes, robot_paces)
    }

    /// The start of tick `k`'s slot.
    pub fn slot(&self, start: Instant, k: u64) -> Instant {
        start + self.period.mul_f64(k as f64)
    }

    /// Records a tick that had `slot` and ran from `began` to `ended`. A
    /// robot-paced tick has no slot of its own: the interval since the
    /// previous one is the robot's period as this thread saw it.
    pub fn record(&mut self, slot: Instant, began: Instant, ended: Instant) {
        let d = &mut self.d;
        let tick_s = (ended - began).as_secs_f64();
        d.ticks += 1;
        d.worst_tick_s = d.worst_tick_s.max(tick_s);
        self.took.saturating_record(ns(tick_s));
        if d.paced_by_robot {
            d.lateness_histogram[0] += 1;
            if let Some(previous) = self.previous {
                let interval = (ended - previous).as_secs_f64();
                let periods = (interval / self.period.as_secs_f64()).round() as u64;
                d.missed_states += periods.saturating_sub(1);
                self.intervals.saturating_record(ns(interval));
            }
            self.previous = Some(ended);
            return;
        }
        let end_of_slot = slot + self.period;
        let late = ended > end_of_slot;
        let lateness = ended.saturating_duration_since(end_of_slot).as_secs_f64();
        if late {
            d.late += 1;
            LATE_TICKS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        d.worst_lateness_s = d.worst_lateness_s.max(lateness);
        d.lateness_histogram[if late { bucket(lateness).max(1) } else { 0 }] += 1;
    }

    pub fn finish(mut self) -> Deadlines {
        if !self.took.is_empty() {
            self.d.median_tick_s = seconds(quantile(&self.took, 0.5));
        }
        if !self.intervals.is_empty() {
            let median = quantile(&self.intervals, 0.5);
            // |interval − median| from the histogram's own buckets.
            let mut off = nanoseconds();
            for v in self.intervals.iter_recorded() {
                let value = self.intervals.median_equivalent(v.value_iterated_to());
                off.saturating_record_n(value.abs_diff(median), v.count_at_value());
            }
            self.d.period_median_s = Some(seconds(median));
            self.d.period_jitter_p99_s = Some(seconds(quantile(&off, 0.99)));
        }
        let wall = self.began.elapsed().as_secs_f64();
        if let (Some(a), Some(b)) = (self.cpu_at_start, thread_cpu_seconds()) {
            if wall > 0.0 {
                self.d.cpu_fraction = Some(((b - a) / wall).clamp(0.0, 1.0));
            }
        }
        self.d
    }
}

/// A histogram of durations from 1 ns to 100 s at 3 significant digits:
/// what a tick or a robot period can take, in a fixed size.
fn nanoseconds() -> Histogram<u64> {
    let mut h = Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("valid histogram bounds");
    h.auto(false);
    h
}

/// The value at quantile `q`: the middle of its bucket (within 0.05 %).
fn quantile(h: &Histogram<u64>, q: f64) -> u64 {
    h.median_equivalent(h.value_at_quantile(q))
}

/// `s` seconds in whole nanoseconds.
fn ns(s: f64) -> u64 {
    (s * 1e9).round().max(0.0) as u64
}

/// `n` nanoseconds in seconds.
fn seconds(n: u64) -> f64 {
    n as f64 * 1e-9
}

/// The calling thread's CPU time, s.
fn thread_cpu_seconds() -> Option<f64> {
    #[cfg(target_os = "linux")]
    {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: plain syscall with a valid pointer.
        if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) } == 0 {
            return Some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9);
        }
        None
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

fn bucket(lateness: f64) -> usize {
    LATENESS_EDGES_S
        .iter()
        .position(|edge| lateness <= *edge)
        .unwrap_or(LATENESS_EDGES_S.len())
}

/// Asks for SCHED_FIFO; a note either way.
fn request_fifo(priority: i32) -> String {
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
fn lock_memory() -> String {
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

#[cfg(test)]
mod tests {
    use super::{bucket, DeadlineMeter};
    use std::time::{Duration, Instant};

    #[test]
    fn a_robot_paced_thread_is_judged_by_the_robots_period_not_lateness() {
        let mut meter = DeadlineMeter::new("remote", 1000.0, vec![], true);
        let t0 = Instant::now();
        let ms = |n: f64| t0 + Duration::from_secs_f64(n * 1e-3);
        // States every 1 ms, one 3 ms gap (two states missed), one 1.2 ms.
        let ends = [1.0, 2.0, 3.0, 6.0, 7.0, 8.2, 9.2, 10.2];
        for e in ends {
            meter.record(t0, ms(e - 0.9), ms(e));
        }
        let d = meter.finish();
        assert!(d.paced_by_robot);
        assert_eq!(d.ticks, 8);
        assert_eq!(d.late, 0);
        assert_eq!(d.worst_lateness_s, 0.0);
        assert_eq!(d.missed_states, 2);
        // To the histogram's 3 significant digits.
        let median = d.period_median_s.unwrap();
        assert!((median - 1e-3).abs() < 1e-6, "{median}");
        let jitter = d.period_jitter_p99_s.unwrap();
        assert!((jitter - 2e-3).abs() < 2e-6, "{jitter}");
        assert!(d.cpu_fraction.is_some());
    }

    #[test]
    fn a_wall_clock_thread_counts_lateness_against_its_slots() {
        let mut meter = DeadlineMeter::new("local", 1000.0, vec![], false);
        let t0 = Instant::now();
        let slot = meter.slot(t0, 0);
        meter.record(slot, slot, slot + Duration::from_micros(1500));
        let d = meter.finish();
        assert_eq!(d.late, 1);
        assert!((d.worst_lateness_s - 5e-4).abs() < 1e-9);
        assert_eq!(d.period_median_s, None);
        assert_eq!(d.missed_states, 0);
    }

    #[test]
    fn the_median_tick_time_is_the_sorted_samples_to_three_significant_digits() {
        let mut meter = DeadlineMeter::new("local", 1000.0, vec![], false);
        let t0 = Instant::now();
        // Tick times spread from 2 µs to 900 µs, not in order.
        let mut took: Vec<f64> = (0..10_001u64)
            .map(|k| 2e-6 + ((k * 7919) % 10_001) as f64 * 9e-8)
            .collect();
        for (k, t) in took.iter().enumerate() {
            let slot = meter.slot(t0, k as u64);
            meter.record(slot, slot, slot + Duration::from_secs_f64(*t));
        }
        let d = meter.finish();
        took.sort_by(f64::total_cmp);
        let exact = took[took.len() / 2];
        assert!(
            (d.median_tick_s - exact).abs() < 1e-3 * exact,
            "{} against {exact}",
            d.median_tick_s
        );
    }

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
