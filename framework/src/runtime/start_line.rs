//! Where a run's wall time begins: after every thread of the run has
//! activated its drivers. A robot driver's activation may take seconds (a
//! real arm connects and approaches its start), and a tick's slot is counted
//! from the start, so the clock must not run while a driver activates, and
//! the threads of one run must begin together so that their link time
//! stamps agree.

use std::sync::{Barrier, OnceLock};
use std::time::Instant;

/// The moment a run's ticks begin, crossed by each of its threads once
/// their drivers are activated (or failed to activate: a failed thread
/// still crosses, so the other is not left waiting, and stops at once).
pub(crate) struct StartLine {
    barrier: Option<Barrier>,
    at: OnceLock<Instant>,
}

impl StartLine {
    /// The start of a run of one thread: it begins when that thread is ready.
    pub(crate) fn alone() -> Self {
        StartLine {
            barrier: None,
            at: OnceLock::new(),
        }
    }

    /// The start of a run of `threads` threads: it begins when all are ready.
    pub(crate) fn shared_by(threads: usize) -> Self {
        StartLine {
            barrier: Some(Barrier::new(threads)),
            at: OnceLock::new(),
        }
    }

    /// Waits for every other thread of the run (a setup step, not the tick
    /// path) and returns the run's start, the same instant for every thread.
    pub(crate) fn cross(&self) -> Instant {
        if let Some(b) = &self.barrier {
            b.wait();
        }
        *self.at.get_or_init(Instant::now)
    }

    /// The start, once crossed (what the tests look at).
    #[cfg(test)]
    pub(crate) fn crossed(&self) -> Option<Instant> {
        self.at.get().copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_threads_of_a_run_start_together_after_the_slowest_is_ready() {
        let line = StartLine::shared_by(2);
        let before = Instant::now();
        let (slow, fast) = std::thread::scope(|s| {
            let slow = s.spawn(|| {
                std::thread::sleep(Duration::from_millis(30));
                line.cross()
            });
            let fast = line.cross();
            (slow.join().unwrap(), fast)
        });
        assert_eq!(slow, fast);
        assert!(fast - before >= Duration::from_millis(30));
        assert_eq!(line.crossed(), Some(fast));
    }

    #[test]
    fn a_run_of_one_thread_starts_when_it_crosses() {
        let line = StartLine::alone();
        assert_eq!(line.crossed(), None);
        let at = line.cross();
        assert_eq!(line.cross(), at);
    }
}
