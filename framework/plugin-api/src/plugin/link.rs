//! The link family: transport between the local and the remote site
//! (design §3). Messages are fixed-size values so that sending does not allocate.

use super::{Detection, EstimateReport, Fault, GroundTruth, RobotState};
use crate::signals::Vec3;

/// Which ends of the link this process runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinkEnds {
    /// Both sites in this process (`mmt run` without `--site`).
    #[default]
    Both,
    /// The operator's site only (`--site local`): the link sends commands
    /// and receives reports; the remote end is another process.
    Local,
    /// The robot's site only (`--site remote`): the link receives commands
    /// and sends reports.
    Remote,
}

/// What a link is built with besides its config.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkArgs {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Seed of the link's random processes (jitter, loss).
    pub seed: u64,
    /// Which ends this process runs. A link that joins two processes opens
    /// only these; an in-process link may refuse anything but `Both`.
    pub ends: LinkEnds,
}

/// What one end of a link has heard from the other, for the watchdog of a
/// site that runs in its own process (design §3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PeerStatus {
    /// Time on this end's clock of the last authentic message from the
    /// peer (a command, report or heartbeat), s; None before the first.
    pub heard: Option<f64>,
    /// The peer said it finished its run normally.
    pub finished: bool,
    /// Something authentic from the peer has arrived, perhaps not yet
    /// taken by the site: the link is up. A local site in its own process
    /// starts ticking only then (a link between processes must report it).
    pub reachable: bool,
}

/// Counts of what a link did with the messages it was given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct LinkStats {
    /// Messages sent.
    pub sent: u64,
    /// Messages delivered.
    pub delivered: u64,
    /// Messages lost on purpose (loss emulation).
    pub lost: u64,
    /// Messages dropped because the link's buffer was full.
    pub overflowed: u64,
    /// Messages refused on arrival: not authentic (wrong key, tampered) or
    /// of another schema version.
    pub rejected: u64,
    /// Messages dropped on arrival as too late (older than the link's
    /// staleness bound).
    pub late: u64,
}

impl LinkStats {
    /// Field-wise sum (the two ends of a split link each count their side).
    pub fn merged(self, other: LinkStats) -> LinkStats {
        LinkStats {
            sent: self.sent + other.sent,
            delivered: self.delivered + other.delivered,
            lost: self.lost + other.lost,
            overflowed: self.overflowed + other.overflowed,
            rejected: self.rejected + other.rejected,
            late: self.late + other.late,
        }
    }
}

/// Most estimate reports one remote message carries.
pub const MAX_REPORTS: usize = 8;

/// Local → remote: the commanded pose.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommandMsg {
    /// Sequence number.
    pub seq: u64,
    /// Send time on the local clock, s.
    pub sent: f64,
    /// Target object position, world frame, m.
    pub target: Vec3,
}

/// Remote → local: kinematics, wrench, estimates and detections of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReportMsg {
    /// Sequence number.
    pub seq: u64,
    /// Send time on the remote clock, s.
    pub sent: f64,
    /// Sequence number of the newest command the remote site had received
    /// when its robot made this tick's exchange (the command it executed);
    /// 0 before the first. The report pairs what was rendered when a command
    /// was sent with what the robot measured executing it, so that a
    /// delay, jitter or loss on the link is not scored as model error.
    pub command: u64,
    /// Robot state of the tick.
    pub state: RobotState,
    /// Estimate reports of the tick.
    pub estimates: [Option<EstimateReport>; MAX_REPORTS],
    /// A remote detection made this tick.
    pub detection: Option<Detection>,
    /// The simulator's ground truth of the tick, so that a local site in
    /// another process can score zones; the local site uses it for the
    /// record only, never to render or select.
    pub truth: Option<GroundTruth>,
    /// One object of a learned map (`mmt_framework::mapping`), the objects taken
    /// in turn, one per report, so that a report lost on the link is made
    /// good by a later one and the message stays one size. `None` when the
    /// map is not learned or holds nothing yet.
    pub map: Option<super::MapObject>,
}

/// The local site's end of a link: commands out, reports in. `now` is the
/// local site's clock, s.
pub trait LocalLink: Send {
    /// Sends a command towards the remote site.
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault>;
    /// The next report due at the local site by `now`, if any.
    fn receive_report(&mut self, now: f64) -> Option<ReportMsg>;
    /// What this end counted: of the commands (it sends them) and of the
    /// reports (it receives them). The run's summary adds both ends.
    fn stats(&self) -> (LinkStats, LinkStats);
    /// The local site finished its run normally at `now`: a link to another
    /// process tells the remote end, so that it ends too rather than wait
    /// for its watchdog.
    fn finish(&mut self, _now: f64) {}
    /// What this end has heard from the remote end. An in-process link
    /// answers the default; only a site in its own process asks.
    fn peer(&self) -> PeerStatus {
        PeerStatus::default()
    }
    /// What this end measured, a line each, for the run's report (called
    /// after the run, off the tick path).
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
}

/// The remote site's end of a link: commands in, reports out. `now` is the
/// remote site's clock, s.
pub trait RemoteLink: Send {
    /// The next command due at the remote site by `now`, if any.
    fn receive_command(&mut self, now: f64) -> Option<CommandMsg>;
    /// Sends a report towards the local site.
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault>;
    /// What this end counted: of the commands (it receives them) and of
    /// the reports (it sends them).
    fn stats(&self) -> (LinkStats, LinkStats);
    /// What this end has heard from the local end (commands, heartbeats,
    /// its goodbye), for the watchdog of a remote site in its own process.
    fn peer(&self) -> PeerStatus {
        PeerStatus::default()
    }
    /// What this end measured, a line each, for the run's report.
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
}

/// The ends of a link this process runs ([`LinkArgs::ends`]).
pub struct OpenEnds {
    /// The local site's end (with `LinkEnds::Both` or `Local`).
    pub local: Option<Box<dyn LocalLink>>,
    /// The remote site's end (with `LinkEnds::Both` or `Remote`).
    pub remote: Option<Box<dyn RemoteLink>>,
}

/// A link plugin as configured: what it opened for the ends this process
/// runs. Each end is its own object, so that the sites can run on two
/// threads or in two processes; an in-process link joins its two ends
/// with queues, a network link each to its socket.
pub trait Link: Send {
    /// Hands over the ends opened for [`LinkArgs::ends`]; called once,
    /// when the run is built.
    fn into_ends(self: Box<Self>) -> OpenEnds;
    /// True if the link runs on the wall clock (a real network): the run
    /// must then run in real time too, since virtual time would outrun it.
    fn wall_clock(&self) -> bool {
        false
    }
}
