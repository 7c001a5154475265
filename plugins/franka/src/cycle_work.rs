//! The control loop's own share of the FCI's 1 ms cycle.
//!
//! The robot sends a state every millisecond and drops the cycle when the
//! answer is not back before the next one; 20 dropped in a row end the
//! motion with the reflex `communication_constraints_violation` (libfranka,
//! `docs/network_requirements.rst`). The answer's latency is the network's
//! plus this driver's work between reading a state and writing its
//! torques. That work is measured here, so that a run the robot stopped
//! for lost cycles says whether the driver itself was near the budget (an
//! unoptimised build, a loaded machine) or the network was to blame.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// The robot's control period, s.
pub const FCI_CYCLE_S: f64 = 1e-3;

/// Running totals of the control loop's work per cycle, written by the
/// control thread alone and read by anyone (relaxed atomics: the figures
/// are statistics, not a hand-over).
#[derive(Default)]
pub struct CycleWork {
    cycles: AtomicU64,
    total_ns: AtomicU64,
    max_ns: AtomicU64,
}

/// What [`CycleWork`] measured so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WorkSummary {
    /// Control cycles measured.
    pub cycles: u64,
    /// Mean work from a state read to its torques written, s.
    pub mean_s: f64,
    /// The longest such work, s.
    pub max_s: f64,
}

impl CycleWork {
    /// Counts one cycle's work. Called by the control thread only.
    pub fn record(&self, work: Duration) {
        let ns = u64::try_from(work.as_nanos()).unwrap_or(u64::MAX);
        self.cycles.fetch_add(1, Ordering::Relaxed);
        self.total_ns.fetch_add(ns, Ordering::Relaxed);
        self.max_ns.fetch_max(ns, Ordering::Relaxed);
    }

    /// The figures so far.
    pub fn summary(&self) -> WorkSummary {
        let cycles = self.cycles.load(Ordering::Relaxed);
        let total = self.total_ns.load(Ordering::Relaxed) as f64 * 1e-9;
        WorkSummary {
            cycles,
            mean_s: if cycles == 0 {
                0.0
            } else {
                total / cycles as f64
            },
            max_s: self.max_ns.load(Ordering::Relaxed) as f64 * 1e-9,
        }
    }
}

/// The robot's words for a run of lost cycles.
const LOST_CYCLES_REFLEX: &str = "communication_constraints_violation";

/// The fault's detail for the robot's `reason`: when the robot stopped the
/// motion for lost cycles, the reflex's name and this driver's work per
/// cycle, in place of libfranka's longer wording (a fault's detail holds
/// 96 bytes); any other reason as it came.
pub fn explain(reason: &str, work: &WorkSummary) -> String {
    if !reason.contains(LOST_CYCLES_REFLEX) || work.cycles == 0 {
        return reason.to_owned();
    }
    format!(
        "{LOST_CYCLES_REFLEX} (driver work {:.3} ms mean, {:.3} ms max per {:.0} ms cycle)",
        work.mean_s * 1e3,
        work.max_s * 1e3,
        FCI_CYCLE_S * 1e3
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use mmt_framework::plugin::fault::FAULT_DETAIL_BYTES;

    #[test]
    fn the_work_per_cycle_is_averaged_and_its_longest_kept() {
        let work = CycleWork::default();
        assert_eq!(work.summary(), WorkSummary::default());
        for us in [10, 30, 800, 40] {
            work.record(Duration::from_micros(us));
        }
        let s = work.summary();
        assert_eq!(s.cycles, 4);
        assert!((s.mean_s - 220e-6).abs() < 1e-12, "{}", s.mean_s);
        assert!((s.max_s - 800e-6).abs() < 1e-12, "{}", s.max_s);
    }

    #[test]
    fn lost_cycles_are_explained_with_the_drivers_work_within_a_faults_detail() {
        let reason = r#"Move command aborted: motion aborted by reflex! ["communication_constraints_violation"]"#;
        let slow = WorkSummary {
            cycles: 3442,
            mean_s: 594.7e-6,
            max_s: 1773.2e-6,
        };
        let text = explain(reason, &slow);
        assert_eq!(
            text,
            "communication_constraints_violation (driver work 0.595 ms mean, 1.773 ms max per 1 ms cycle)"
        );
        assert!(text.len() <= FAULT_DETAIL_BYTES, "{}", text.len());
        // A driver stalled for most of a second still fits.
        let stalled = WorkSummary {
            cycles: 20,
            mean_s: 45.5e-3,
            max_s: 901.0e-3,
        };
        assert!(explain(reason, &stalled).len() <= FAULT_DETAIL_BYTES);
    }

    #[test]
    fn other_reasons_and_a_loop_that_never_ran_are_left_as_they_came() {
        let busy = WorkSummary {
            cycles: 10,
            mean_s: 1e-4,
            max_s: 2e-4,
        };
        let reflex = r#"Move command aborted: motion aborted by reflex! ["cartesian_reflex"]"#;
        assert_eq!(explain(reflex, &busy), reflex);
        let lost = r#"["communication_constraints_violation"]"#;
        assert_eq!(explain(lost, &WorkSummary::default()), lost);
    }
}
