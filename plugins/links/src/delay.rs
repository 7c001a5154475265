//! `delay`: the in-process link, a delay line in virtual time in each
//! direction with a fixed one-way delay, uniform jitter and random loss.
//! Buffers are allocated when the link is built; a full buffer drops and
//! counts the message rather than grow.

use mmt_framework::config::{check, ParamDoc, PluginConfig};
use mmt_framework::plugin::{CommandMsg, Fault, Link, LinkArgs, LinkEnds, LinkStats, ReportMsg};
use mmt_framework::registry::{Configure, LinkFamily};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Config of [`DelayLink`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DelayLinkConfig {
    /// One-way delay, s (the thesis ran at 0).
    #[serde(deserialize_with = "check::non_negative")]
    pub one_way_s: f64,
    /// Extra delay drawn uniformly from [0, jitter_s], s.
    #[serde(deserialize_with = "check::non_negative")]
    pub jitter_s: f64,
    /// Probability that a message is lost, [0, 1).
    #[serde(deserialize_with = "check::probability")]
    pub loss: f64,
}

impl Default for DelayLinkConfig {
    fn default() -> Self {
        DelayLinkConfig {
            one_way_s: 0.0,
            jitter_s: 0.0,
            loss: 0.0,
        }
    }
}

impl PluginConfig for DelayLinkConfig {
    const PARAMS: &'static [ParamDoc] = &[
        ParamDoc {
            name: "one_way_s",
            unit: "s",
            range: "[0, inf)",
            doc: "one-way delay in each direction",
        },
        ParamDoc {
            name: "jitter_s",
            unit: "s",
            range: "[0, inf)",
            doc: "uniform extra delay in [0, jitter_s]",
        },
        ParamDoc {
            name: "loss",
            unit: "-",
            range: "[0, 1)",
            doc: "probability that a message is lost",
        },
    ];
}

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
    one_way: f64,
    jitter: f64,
    loss: f64,
    rng: StdRng,
    stats: LinkStats,
}

impl<T: Copy> DelayLine<T> {
    /// A line holding up to `capacity` messages in flight.
    pub fn new(config: &DelayLinkConfig, capacity: usize, seed: u64) -> Self {
        DelayLine {
            queue: VecDeque::with_capacity(capacity),
            one_way: config.one_way_s,
            jitter: config.jitter_s,
            loss: config.loss,
            rng: StdRng::seed_from_u64(seed),
            stats: LinkStats::default(),
        }
    }

    /// Sends `msg` at time `now`.
    pub fn send(&mut self, now: f64, msg: T) {
        self.stats.sent += 1;
        if self.loss > 0.0 && self.rng.random::<f64>() < self.loss {
            self.stats.lost += 1;
            return;
        }
        if self.queue.len() == self.queue.capacity() {
            self.stats.overflowed += 1;
            return;
        }
        let jitter = if self.jitter > 0.0 {
            self.rng.random::<f64>() * self.jitter
        } else {
            0.0
        };
        self.queue.push_back((now + self.one_way + jitter, msg));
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

/// The in-process delay link.
pub struct DelayLink {
    commands: DelayLine<CommandMsg>,
    reports: DelayLine<ReportMsg>,
    config: DelayLinkConfig,
    capacity: usize,
    seed: u64,
}

impl Configure<LinkFamily> for DelayLink {
    type Config = DelayLinkConfig;
    fn configure(c: DelayLinkConfig, args: &LinkArgs) -> Result<Self, String> {
        if args.ends != LinkEnds::Both {
            return Err("the delay link joins two sites in one process; `--site` needs a link between processes, such as `zenoh`".into());
        }
        let in_flight = ((c.one_way_s + c.jitter_s) * args.rate_hz).ceil() as usize;
        let capacity = 2 * in_flight + 64;
        Ok(DelayLink {
            commands: DelayLine::new(&c, capacity, args.seed ^ 0x5EED_C0DE),
            reports: DelayLine::new(&c, capacity, args.seed ^ 0x0EA0_7E57),
            config: c,
            capacity,
            seed: args.seed,
        })
    }
}

impl Link for DelayLink {
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault> {
        self.commands.send(now, *msg);
        Ok(())
    }
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault> {
        self.reports.send(now, *msg);
        Ok(())
    }
    fn receive_command(&mut self, now: f64) -> Option<CommandMsg> {
        self.commands.receive(now)
    }
    fn receive_report(&mut self, now: f64) -> Option<ReportMsg> {
        self.reports.receive(now)
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        (self.commands.stats(), self.reports.stats())
    }
    fn split(&mut self) -> Option<(Box<dyn Link>, Box<dyn Link>)> {
        let (ctx, crx) =
            crate::split::direction(&self.config, self.capacity, self.seed ^ 0x5EED_C0DE);
        let (rtx, rrx) =
            crate::split::direction(&self.config, self.capacity, self.seed ^ 0x0EA0_7E57);
        Some((
            Box::new(crate::split::LocalEnd {
                commands: ctx,
                reports: rrx,
            }),
            Box::new(crate::split::RemoteEnd {
                commands: crx,
                reports: rtx,
            }),
        ))
    }
}

mmt_framework::register_plugin!(
    LinkFamily,
    "delay",
    DelayLink,
    "in-process delay line in virtual time: one-way delay, jitter and loss in both directions"
);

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
