//! Delay, jitter and loss added on the sending side of each end, by the
//! same model as the in-process `delay` link
//! ([`mmt_framework::plugin::Impairment`]), so that the same environment
//! can be studied in one process and across two; the random choices are
//! seeded from the run's seed.

use crate::config::ZenohLinkConfig;
use mmt_framework::plugin::Impairment;
use std::time::{Duration, Instant};

/// The emulated network of one direction, on the wall clock.
pub struct Emulation {
    impairment: Impairment,
}

impl Emulation {
    /// One direction of `config`, seeded with `seed`.
    pub fn new(config: &ZenohLinkConfig, seed: u64) -> Self {
        Emulation {
            impairment: Impairment::new(config.one_way_s, config.jitter_s, config.loss, seed),
        }
    }

    /// When a message sent now goes on the wire, or None if it is lost.
    pub fn due(&mut self) -> Option<Instant> {
        self.impairment.sample().map(from_now)
    }

    /// When a message that must not be lost (the goodbye) goes out.
    pub fn due_without_loss(&mut self) -> Instant {
        from_now(self.impairment.delay())
    }
}

fn from_now(delay_s: f64) -> Instant {
    Instant::now() + Duration::from_secs_f64(delay_s)
}

/// Late-message detection without synchronised clocks: the one-way time
/// `receive − send` mixes the delay with the unknown offset between the two
/// clocks, so the fastest value seen stands for "offset + smallest delay"
/// and a message is late when it exceeds that by more than the bound. This
/// assumes the clocks drift apart by much less than the bound over a run
/// (a few ppm over minutes: microseconds).
pub struct Lateness {
    fastest: f64,
    bound: f64,
}

impl Lateness {
    /// With the bound `stale_after_s`.
    pub fn new(stale_after_s: f64) -> Self {
        Lateness {
            fastest: f64::INFINITY,
            bound: stale_after_s,
        }
    }

    /// True if a message sent at `sent` (sender's clock) and received at
    /// `now` (ours) is late.
    pub fn late(&mut self, sent: f64, now: f64) -> bool {
        let one_way = now - sent;
        self.fastest = self.fastest.min(one_way);
        one_way - self.fastest > self.bound
    }

    /// The fastest `receive − send` seen, s (offset plus smallest delay).
    pub fn fastest(&self) -> f64 {
        self.fastest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lateness_is_measured_from_the_fastest_message_whatever_the_clock_offset() {
        // The remote clock started 100 s earlier: every one-way time is ~ -100 s.
        let mut l = Lateness::new(0.25);
        assert!(!l.late(100.000, 0.001));
        assert!(!l.late(100.010, 0.012));
        assert!(!l.late(100.020, 0.260));
        assert!(l.late(100.030, 0.300));
        assert!((l.fastest() + 99.999).abs() < 1e-9);
    }

    #[test]
    fn loss_and_jitter_follow_the_config() {
        let config = ZenohLinkConfig {
            one_way_s: 0.05,
            jitter_s: 0.01,
            loss: 0.2,
            ..Default::default()
        };
        let mut e = Emulation::new(&config, 7);
        let before = Instant::now();
        let mut lost = 0;
        for _ in 0..1000 {
            match e.due() {
                None => lost += 1,
                Some(due) => {
                    let d = due.duration_since(before).as_secs_f64();
                    assert!((0.05..0.07).contains(&d), "{d}");
                }
            }
        }
        assert!((150..250).contains(&lost), "{lost}");
    }
}
