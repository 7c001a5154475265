//! The delay link's two ends: the local site's sends commands and receives
//! reports, the remote site's the other way round, each direction a
//! [`crate::direction`] from one end to the other.

use crate::direction::{Receiver, Sender};
use mmt_framework::plugin::{CommandMsg, Fault, LinkStats, LocalLink, RemoteLink, ReportMsg};

/// The local site's end of the delay link.
pub struct DelayLocal {
    pub(crate) commands: Sender<CommandMsg>,
    pub(crate) reports: Receiver<ReportMsg>,
}

/// The remote site's end of the delay link.
pub struct DelayRemote {
    pub(crate) commands: Receiver<CommandMsg>,
    pub(crate) reports: Sender<ReportMsg>,
}

impl LocalLink for DelayLocal {
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault> {
        self.commands.send(now, *msg);
        Ok(())
    }
    fn receive_report(&mut self, now: f64) -> Option<ReportMsg> {
        self.reports.receive(now)
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        (self.commands.stats, self.reports.stats)
    }
}

impl RemoteLink for DelayRemote {
    fn receive_command(&mut self, now: f64) -> Option<CommandMsg> {
        self.commands.receive(now)
    }
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault> {
        self.reports.send(now, *msg);
        Ok(())
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        (self.commands.stats, self.reports.stats)
    }
}
