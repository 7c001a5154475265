//! `delay`: the in-process link, a delay line in virtual time in each
//! direction with a fixed one-way delay, uniform jitter and random loss
//! ([`mmt_framework::plugin::Impairment`]).

use crate::config::DelayLinkConfig;
use crate::line::DelayLine;
use mmt_framework::plugin::{CommandMsg, Fault, Link, LinkArgs, LinkEnds, LinkStats, ReportMsg};
use mmt_framework::registry::{Configure, LinkFamily};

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
