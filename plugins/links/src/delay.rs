//! `delay`: the in-process link, with a fixed one-way delay, uniform jitter
//! and random loss in each direction ([`mmt_framework::plugin::Impairment`]),
//! in the run's time (virtual in lockstep, the wall clock on two threads).

use crate::config::DelayLinkConfig;
use crate::direction::direction;
use crate::ends::{DelayLocal, DelayRemote};
use mmt_framework::plugin::{Link, LinkArgs, LinkEnds, OpenEnds};
use mmt_framework::registry::{Configure, LinkFamily};

/// The in-process delay link: both ends, joined by a queue each way.
pub struct DelayLink {
    local: DelayLocal,
    remote: DelayRemote,
}

impl Configure<LinkFamily> for DelayLink {
    type Config = DelayLinkConfig;
    fn configure(c: DelayLinkConfig, args: &LinkArgs) -> Result<Self, String> {
        if args.ends != LinkEnds::Both {
            return Err("the delay link joins two sites in one process; `--site` needs a link between processes, such as `zenoh`".into());
        }
        let in_flight = ((c.one_way_s + c.jitter_s) * args.rate_hz).ceil() as usize;
        let capacity = 2 * in_flight + 64;
        let (command_out, command_in) = direction(&c, capacity, args.seed ^ 0x5EED_C0DE);
        let (report_out, report_in) = direction(&c, capacity, args.seed ^ 0x0EA0_7E57);
        Ok(DelayLink {
            local: DelayLocal {
                commands: command_out,
                reports: report_in,
            },
            remote: DelayRemote {
                commands: command_in,
                reports: report_out,
            },
        })
    }
}

impl Link for DelayLink {
    fn into_ends(self: Box<Self>) -> OpenEnds {
        OpenEnds {
            local: Some(Box::new(self.local)),
            remote: Some(Box::new(self.remote)),
        }
    }
}

mmt_framework::register_plugin!(
    LinkFamily,
    "delay",
    DelayLink,
    "in-process link: one-way delay, jitter and loss in both directions"
);
