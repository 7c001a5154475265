//! One direction of the in-process link in virtual time: a delay line
//! that holds each message until it is due. Its buffer is allocated when
//! the link is built; a full buffer drops and counts the message rather
//! than grow.

use crate::config::DelayLinkConfig;
use mmt_framework::plugin::{Impairment, LinkStats};
use std::collections::VecDeque;

/// Takes the earliest message due by `now` out of `queue` (a small
/// tolerance lets a zero delay deliver within the same instant).
pub(crate) fn take_due<T>(queue: &mut VecDeque<(f64, T)>, now: f64) -> Option<T> {
    let due = now + 1e-9;
    let best = queue
        .iter()
        .enumerate()
        .filter(|(_, (at, _))| *at <= due)
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
        .map(|(i, _)| i)?;
    queue.remove(best).map(|(_, msg)| msg)
}

/// One direction of the link.
#[derive(Clone, Debug)]
pub struct DelayLine<T> {
    queue: VecDeque<(f64, T)>,
    impairment: Impairment,
    stats: LinkStats,
}

impl<T: Copy> DelayLine<T> {
    /// A line holding up to `capacity` messages in flight.
    pub fn new(config: &DelayLinkConfig, capacity: usize, seed: u64) -> Self {
        DelayLine {
            queue: VecDeque::with_capacity(capacity),
            impairment: config.impairment(seed),
            stats: LinkStats::default(),
        }
    }

    /// Sends `msg` at time `now`.
    pub fn send(&mut self, now: f64, msg: T) {
        self.stats.sent += 1;
        if self.impairment.lost() {
            self.stats.lost += 1;
            return;
        }
        if self.queue.len() == self.queue.capacity() {
            self.stats.overflowed += 1;
            return;
        }
        let due = now + self.impairment.delay();
        self.queue.push_back((due, msg));
    }

    /// The earliest message due by `now`, if any.
    pub fn receive(&mut self, now: f64) -> Option<T> {
        let msg = take_due(&mut self.queue, now)?;
        self.stats.delivered += 1;
        Some(msg)
    }

    /// What the line did so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(one_way_s: f64, jitter_s: f64, loss: f64) -> DelayLine<u64> {
        DelayLine::new(
            &DelayLinkConfig {
                one_way_s,
                jitter_s,
                loss,
            },
            1000,
            3,
        )
    }

    #[test]
    fn messages_arrive_after_the_delay_in_order() {
        let mut l = line(0.25, 0.0, 0.0);
        for k in 0..10u64 {
            l.send(k as f64 * 0.001, k);
        }
        assert_eq!(l.receive(0.2), None);
        assert_eq!(l.receive(0.25), Some(0));
        assert_eq!(l.receive(0.25), None);
        assert_eq!(l.receive(0.26), Some(1));
        let zero = &mut line(0.0, 0.0, 0.0);
        zero.send(1.0, 7);
        assert_eq!(zero.receive(1.0), Some(7));
    }

    #[test]
    fn jitter_stays_within_its_bound_and_loss_is_counted() {
        let mut l = line(0.1, 0.05, 0.2);
        for k in 0..500u64 {
            l.send(0.0, k);
        }
        assert_eq!(l.receive(0.0999), None);
        let mut got = 0;
        while l.receive(0.1501).is_some() {
            got += 1;
        }
        let s = l.stats();
        assert_eq!(s.sent, 500);
        assert_eq!(got as u64 + s.lost, 500);
        assert!(s.lost > 60 && s.lost < 140, "{s:?}");
    }

    #[test]
    fn a_full_line_drops_instead_of_growing() {
        let mut l: DelayLine<u64> = DelayLine::new(
            &DelayLinkConfig {
                one_way_s: 1.0,
                ..Default::default()
            },
            4,
            1,
        );
        for k in 0..10u64 {
            l.send(0.0, k);
        }
        assert_eq!(l.stats().overflowed, 6);
    }
}
