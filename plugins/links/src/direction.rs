//! One direction of the delay link: the sending half draws each message's
//! fate from the impairment (lost, or due after its delay) and pushes it
//! into a bounded lock-free queue (crossbeam's `ArrayQueue`, allocated when
//! the link is built); the receiving half holds what is not yet due. The
//! halves may live on one thread (the lockstep executor, virtual time) or
//! two (the threaded executor, wall time): times are the sites' common
//! clock, s. A full queue drops and counts the message rather than grow or
//! block.

use crate::config::DelayLinkConfig;
use crossbeam_queue::ArrayQueue;
use mmt_framework::plugin::{Impairment, LinkStats};
use std::collections::VecDeque;
use std::sync::Arc;

/// The sending half of one direction.
pub(crate) struct Sender<T> {
    out: Arc<ArrayQueue<(f64, T)>>,
    impairment: Impairment,
    pub stats: LinkStats,
}

impl<T> Sender<T> {
    /// Sends `msg` at `now`.
    pub fn send(&mut self, now: f64, msg: T) {
        self.stats.sent += 1;
        let Some(delay) = self.impairment.sample() else {
            self.stats.lost += 1;
            return;
        };
        if self.out.push((now + delay, msg)).is_err() {
            self.stats.overflowed += 1;
        }
    }
}

/// The receiving half of one direction.
pub(crate) struct Receiver<T> {
    inbox: Arc<ArrayQueue<(f64, T)>>,
    pending: VecDeque<(f64, T)>,
    pub stats: LinkStats,
}

impl<T> Receiver<T> {
    /// The earliest message due by `now`, if any.
    pub fn receive(&mut self, now: f64) -> Option<T> {
        // The common case (nothing held, one message in, due): it is the
        // only candidate, so it goes out without the hold's copy and scan.
        if self.pending.is_empty() {
            if let Some((at, msg)) = self.inbox.pop() {
                if at <= now + DUE_TOLERANCE && self.inbox.is_empty() {
                    self.stats.delivered += 1;
                    return Some(msg);
                }
                self.pending.push_back((at, msg));
            }
        }
        while self.pending.len() < self.pending.capacity() {
            let Some(m) = self.inbox.pop() else { break };
            self.pending.push_back(m);
        }
        let msg = take_due(&mut self.pending, now)?;
        self.stats.delivered += 1;
        Some(msg)
    }
}

/// How late a message's due time may be and still count as due now: a zero
/// delay delivers within the same instant.
const DUE_TOLERANCE: f64 = 1e-9;

/// Takes the earliest message due by `now` out of `queue`.
fn take_due<T>(queue: &mut VecDeque<(f64, T)>, now: f64) -> Option<T> {
    let due = now + DUE_TOLERANCE;
    let best = queue
        .iter()
        .enumerate()
        .filter(|(_, (at, _))| *at <= due)
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
        .map(|(i, _)| i)?;
    queue.remove(best).map(|(_, msg)| msg)
}

/// One direction holding up to `capacity` messages in flight, both halves,
/// its impairment seeded with `seed`.
pub(crate) fn direction<T>(
    config: &DelayLinkConfig,
    capacity: usize,
    seed: u64,
) -> (Sender<T>, Receiver<T>) {
    let queue = Arc::new(ArrayQueue::new(capacity));
    (
        Sender {
            out: queue.clone(),
            impairment: config.impairment(seed),
            stats: LinkStats::default(),
        },
        Receiver {
            inbox: queue,
            pending: VecDeque::with_capacity(capacity),
            stats: LinkStats::default(),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(one_way_s: f64, jitter_s: f64, loss: f64) -> DelayLinkConfig {
        DelayLinkConfig {
            one_way_s,
            jitter_s,
            loss,
        }
    }

    #[test]
    fn messages_arrive_after_the_delay_in_order() {
        let (mut tx, mut rx) = direction::<u64>(&config(0.25, 0.0, 0.0), 1000, 3);
        for k in 0..10u64 {
            tx.send(k as f64 * 0.001, k);
        }
        assert_eq!(rx.receive(0.2), None);
        assert_eq!(rx.receive(0.25), Some(0));
        assert_eq!(rx.receive(0.25), None);
        assert_eq!(rx.receive(0.26), Some(1));
        let (mut tx, mut rx) = direction::<u64>(&config(0.0, 0.0, 0.0), 8, 3);
        tx.send(1.0, 7);
        assert_eq!(rx.receive(1.0), Some(7));
    }

    #[test]
    fn jitter_stays_within_its_bound_and_loss_is_counted() {
        let (mut tx, mut rx) = direction::<u64>(&config(0.1, 0.05, 0.2), 1000, 3);
        for k in 0..500u64 {
            tx.send(0.0, k);
        }
        assert_eq!(rx.receive(0.0999), None);
        let mut got = 0;
        while rx.receive(0.1501).is_some() {
            got += 1;
        }
        assert_eq!(tx.stats.sent, 500);
        assert_eq!(got as u64 + tx.stats.lost, 500);
        assert_eq!(rx.stats.delivered, got as u64);
        assert!(tx.stats.lost > 60 && tx.stats.lost < 140, "{:?}", tx.stats);
    }

    #[test]
    fn a_direction_delays_and_counts_across_threads_and_a_full_one_drops() {
        let (mut tx, mut rx) = direction::<u64>(&config(0.01, 0.0, 0.0), 64, 1);
        let sender = std::thread::spawn(move || {
            for k in 0..50u64 {
                tx.send(k as f64 * 1e-3, k);
            }
            tx.stats
        });
        let sent = sender.join().unwrap();
        assert_eq!(sent.sent, 50);
        assert_eq!(rx.receive(0.0099), None, "not due yet");
        let mut got = Vec::new();
        for k in 0..100 {
            if let Some(m) = rx.receive(0.01 + k as f64 * 1e-3) {
                got.push(m);
            }
        }
        assert_eq!(got, (0..50).collect::<Vec<_>>());
        assert_eq!(rx.stats.delivered, 50);
        // A full queue drops and counts instead of blocking.
        let (mut tx, _rx) = direction::<u64>(&config(0.01, 0.0, 0.0), 4, 1);
        for k in 0..10 {
            tx.send(0.0, k);
        }
        assert_eq!(tx.stats.overflowed, 6);
    }
}
