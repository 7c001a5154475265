//! The delay link's two ends, for sites on two threads: each direction is a
//! bounded lock-free queue (crossbeam's `ArrayQueue`, allocated when the link
//! is split) from the sending end, which draws loss and jitter, to the
//! receiving end, which holds what is not yet due. Times are the sites'
//! common clock (seconds since the run started).

use crate::config::DelayLinkConfig;
use crate::line::take_due;
use crossbeam_queue::ArrayQueue;
use mmt_framework::plugin::{CommandMsg, Fault, FaultKind, Impairment, Link, LinkStats, ReportMsg};
use std::collections::VecDeque;
use std::sync::Arc;

/// The sending half of one direction.
pub struct Sender<T> {
    out: Arc<ArrayQueue<(f64, T)>>,
    impairment: Impairment,
    stats: LinkStats,
}

impl<T> Sender<T> {
    fn send(&mut self, now: f64, msg: T) {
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
pub struct Receiver<T> {
    inbox: Arc<ArrayQueue<(f64, T)>>,
    pending: VecDeque<(f64, T)>,
    stats: LinkStats,
}

impl<T> Receiver<T> {
    fn receive(&mut self, now: f64) -> Option<T> {
        while self.pending.len() < self.pending.capacity() {
            let Some(m) = self.inbox.pop() else { break };
            self.pending.push_back(m);
        }
        let msg = take_due(&mut self.pending, now)?;
        self.stats.delivered += 1;
        Some(msg)
    }
}

/// One direction, both halves.
pub fn direction<T>(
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

const WRONG_END: Fault = Fault::new(
    FaultKind::WrongSite,
    "delay link: this end of the split link does not send that way",
);

/// The local site's end: sends commands, receives reports.
pub struct LocalEnd {
    /// Commands out.
    pub commands: Sender<CommandMsg>,
    /// Reports in.
    pub reports: Receiver<ReportMsg>,
}

/// The remote site's end: receives commands, sends reports.
pub struct RemoteEnd {
    /// Commands in.
    pub commands: Receiver<CommandMsg>,
    /// Reports out.
    pub reports: Sender<ReportMsg>,
}

impl Link for LocalEnd {
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault> {
        self.commands.send(now, *msg);
        Ok(())
    }
    fn send_report(&mut self, _: f64, _: &ReportMsg) -> Result<(), Fault> {
        Err(WRONG_END)
    }
    fn receive_command(&mut self, _: f64) -> Option<CommandMsg> {
        None
    }
    fn receive_report(&mut self, now: f64) -> Option<ReportMsg> {
        self.reports.receive(now)
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        (self.commands.stats, self.reports.stats)
    }
}

impl Link for RemoteEnd {
    fn send_command(&mut self, _: f64, _: &CommandMsg) -> Result<(), Fault> {
        Err(WRONG_END)
    }
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault> {
        self.reports.send(now, *msg);
        Ok(())
    }
    fn receive_command(&mut self, now: f64) -> Option<CommandMsg> {
        self.commands.receive(now)
    }
    fn receive_report(&mut self, _: f64) -> Option<ReportMsg> {
        None
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        (self.commands.stats, self.reports.stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_split_direction_delays_drops_and_counts_across_threads() {
        let config = DelayLinkConfig {
            one_way_s: 0.01,
            jitter_s: 0.0,
            loss: 0.0,
        };
        let (mut tx, mut rx) = direction::<u64>(&config, 64, 1);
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
        let (mut tx, _rx) = direction::<u64>(&config, 4, 1);
        for k in 0..10 {
            tx.send(0.0, k);
        }
        assert_eq!(tx.stats.overflowed, 6);
    }
}
