//! Delay, jitter and loss added on the sending side of each end, so that
//! the same environment can be studied in one process (the `delay` link)
//! and across two; the random choices are seeded from the run's seed.

use crate::config::ZenohLinkConfig;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};

/// The emulated network of one direction.
pub struct Emulation {
    one_way: f64,
    jitter: f64,
    loss: f64,
    rng: StdRng,
}

impl Emulation {
    /// One direction of `config`, seeded with `seed`.
    pub fn new(config: &ZenohLinkConfig, seed: u64) -> Self {
        Emulation {
            one_way: config.one_way_s,
            jitter: config.jitter_s,
            loss: config.loss,
            rng: StdRng::seed_from_u64(seed),
        }
    }

    /// When a message sent now goes on the wire, or None if it is lost.
    pub fn due(&mut self) -> Option<Instant> {
        if self.loss > 0.0 && self.rng.random::<f64>() < self.loss {
            return None;
        }
        Some(self.due_without_loss())
    }

    /// When a message that must not be lost (the goodbye) goes out.
    pub fn due_without_loss(&mut self) -> Instant {
        let jitter = if self.jitter > 0.0 {
            self.rng.random::<f64>() * self.jitter
        } else {
            0.0
        };
        Instant::now() + Duration::from_secs_f64(self.one_way + jitter)
    }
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
