//! Each site with its end of the link: what one tick of a site does with
//! the messages (sequence checks, stale drops, the watchdog). The lockstep
//! executor steps both ends on one thread, the threaded one each on its
//! own, a one-site process only its own.

use super::local::{LocalSite, LocalTick};
use super::remote::RemoteSite;
use super::safe_stop::{Culprit, Labels, SafeStop, StopCause};
use crate::plugin::{
    CommandMsg, Detection, EstimateReport, Fault, FaultKind, LinkStats, LocalLink, PeerStatus,
    RemoteLink, ReportMsg, MAX_REPORTS,
};
use crate::record::TickRecord;
use crate::registry::containment::PANICKED;
use crate::registry::Contained;

/// Most remote messages delivered to the local site in one tick.
const MAX_DELIVERED: usize = 8;

/// Fillers for the fixed-size buffers of delivered messages; only the
/// first `n` entries of a buffer are ever read.
const NO_ESTIMATE: EstimateReport = EstimateReport {
    submodel: 0,
    channel: 0,
    theta: [0.0; crate::plugin::MAX_PARAMETERS],
    parameters: 0,
    error: 0.0,
    variance: [0.0; crate::plugin::MAX_PARAMETERS],
    regression: crate::plugin::Regression::UNINFORMATIVE,
};
const NO_DETECTION: Detection = Detection {
    t: 0.0,
    site: crate::plugin::Site::Remote,
    submodel: 0,
    object: None,
    position: crate::signals::Vec3::new(0.0, 0.0, 0.0),
    transition: crate::plugin::Transition::FreeToSurface,
};

/// How long the local site waits for the remote site's reports before it
/// declares the link silent (design §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Watchdog {
    /// Longest gap between two reports once they flow, s.
    pub silence_s: f64,
    /// Longest wait for the first report, s.
    pub startup_s: f64,
}

impl Watchdog {
    /// True if, with the last message at `last` (None before the first),
    /// the link is silent at `now`.
    fn silent(&self, last: Option<f64>, now: f64) -> bool {
        match last {
            Some(at) => now - at > self.silence_s,
            None => now > self.startup_s,
        }
    }

    /// Why it tripped at `t`, the last `what` having come at `last`.
    fn explain(&self, last: Option<f64>, t: f64, what: &str) -> String {
        match last {
            Some(at) => format!(
                "last {what} {:.3} s before, run.watchdog_s = {} s",
                t - at,
                self.silence_s
            ),
            None => format!(
                "none arrived within run.startup_timeout_s = {} s",
                self.startup_s
            ),
        }
    }
}

/// The fault a silent link is reported as.
pub const LINK_SILENT: Fault = Fault::new(
    FaultKind::ReportsSilent,
    "watchdog: the link went silent (no report from the remote site)",
);

/// The fault the remote site's watchdog reports, when it runs in its own
/// process.
pub const LOCAL_SILENT: Fault = Fault::new(
    FaultKind::OperatorSilent,
    "watchdog: the link went silent (nothing authentic from the local site)",
);

/// The local site with its end of the link and the bookkeeping of it: what
/// [`super::build_local_site`] makes for a process of its own, and one half
/// of [`super::BothSites`].
pub struct LocalEnd {
    pub(crate) site: LocalSite,
    link: Contained<dyn LocalLink>,
    /// The link runs on the wall clock (every network link does).
    pub(crate) wall_clock: bool,
    pub(crate) labels: Labels,
    command_seq: u64,
    last_report: u64,
    last_report_at: Option<f64>,
    pub(crate) stale: u64,
    pub(crate) watchdog: Watchdog,
    /// The remote site's newest state and truth, with this tick's estimates
    /// and detection, as the reports delivered them (what a local site in
    /// its own process records for the remote half of a tick).
    latest: Option<ReportMsg>,
}

impl LocalEnd {
    /// `site` with its end of the link (which runs on the wall clock, if
    /// `wall_clock`), its plugins named by `labels`, watching the reports
    /// with `watchdog`.
    pub(crate) fn new(
        site: LocalSite,
        link: Contained<dyn LocalLink>,
        wall_clock: bool,
        labels: Labels,
        watchdog: Watchdog,
    ) -> Self {
        LocalEnd {
            site,
            link,
            wall_clock,
            labels,
            command_seq: 0,
            last_report: 0,
            last_report_at: None,
            stale: 0,
            watchdog,
            latest: None,
        }
    }

    /// One local tick at `now`: the reports that arrived (in sequence, stale
    /// ones dropped), the watchdog, the site's tick, the command out.
    pub(crate) fn step(&mut self, now: f64) -> Result<LocalTick, (Culprit, Fault)> {
        let mut estimates = [NO_ESTIMATE; MAX_REPORTS * MAX_DELIVERED];
        let mut detections = [NO_DETECTION; MAX_DELIVERED];
        let (mut ne, mut nd) = (0, 0);
        let mut robot = None;
        if let Some(latest) = &mut self.latest {
            latest.estimates = [None; MAX_REPORTS];
            latest.detection = None;
        }
        for _ in 0..MAX_DELIVERED {
            let Some(report) = self.link.call(None, |l| l.receive_report(now)) else {
                break;
            };
            if report.seq <= self.last_report {
                self.stale += 1;
                continue;
            }
            self.last_report = report.seq;
            self.last_report_at = Some(now);
            self.keep_latest(&report);
            robot = Some(report.state.position);
            if let Some(m) = &report.map {
                self.site.update_map(m);
            }
            for e in report.estimates.iter().flatten() {
                estimates[ne] = *e;
                ne += 1;
            }
            if let Some(d) = report.detection {
                detections[nd] = d;
                nd += 1;
            }
        }
        if self.watchdog.silent(self.last_report_at, now) {
            return Err((Culprit::Link, LINK_SILENT));
        }
        let local = self
            .site
            .tick(now, &estimates[..ne], &detections[..nd], robot)
            .map_err(|f| (Culprit::Haptic, f))?;
        let mut local = local;
        if let Some(target) = local.command {
            self.command_seq += 1;
            local.command_seq = self.command_seq;
            let msg = CommandMsg {
                seq: self.command_seq,
                sent: now,
                target,
            };
            self.link
                .call(Err(PANICKED), |l| l.send_command(now, &msg))
                .map_err(|f| (Culprit::Link, f))?;
        }
        Ok(local)
    }

    /// The remote half of this tick as the reports delivered it; None
    /// before the first report.
    pub(crate) fn latest_remote(&self) -> Option<&ReportMsg> {
        self.latest.as_ref()
    }

    fn keep_latest(&mut self, report: &ReportMsg) {
        let latest = self.latest.get_or_insert(ReportMsg {
            detection: None,
            estimates: [None; MAX_REPORTS],
            ..*report
        });
        latest.seq = report.seq;
        latest.sent = report.sent;
        latest.command = report.command;
        latest.state = report.state;
        latest.truth = report.truth;
        // The newest report's map object: each report carries one in turn,
        // so the record holds every object of a learned map as it changes.
        latest.map = report.map.or(latest.map);
        latest.detection = latest.detection.or(report.detection);
        let mut free = latest.estimates.iter_mut().filter(|e| e.is_none());
        for e in report.estimates.iter().flatten() {
            match free.next() {
                Some(slot) => *slot = Some(*e),
                None => break,
            }
        }
    }

    /// Why the watchdog tripped at `t`.
    pub(crate) fn silence(&self, t: f64) -> String {
        self.watchdog.explain(self.last_report_at, t, "report")
    }

    /// Details of a fault of this end.
    pub(crate) fn detail(&self, culprit: Culprit, cause: &StopCause, t: f64) -> Option<String> {
        match (cause, culprit) {
            (StopCause::Fault(f), Culprit::Link) if f.kind == FaultKind::ReportsSilent => {
                Some(self.silence(t))
            }
            (StopCause::Fault(f), _) => f.detail().map(str::to_string),
            _ => None,
        }
    }
}

/// The remote site with its end of the link and the bookkeeping of it: what
/// [`super::build_remote_site`] makes for a process of its own, and one half
/// of [`super::BothSites`].
pub struct RemoteEnd {
    pub(crate) site: RemoteSite,
    link: Contained<dyn RemoteLink>,
    pub(crate) labels: Labels,
    last_command: u64,
    report_seq: u64,
    pub(crate) stale: u64,
    /// The watchdog on what the remote end hears from the local site
    /// ([`Link::peer`]); only a remote site in its own process has one.
    pub(crate) watchdog: Option<Watchdog>,
    heard: Option<f64>,
}

impl RemoteEnd {
    /// `site` with its end of the link, its plugins named by `labels`,
    /// watching the local site with `watchdog` when it runs in a process of
    /// its own.
    pub(crate) fn new(
        site: RemoteSite,
        link: Contained<dyn RemoteLink>,
        labels: Labels,
        watchdog: Option<Watchdog>,
    ) -> Self {
        RemoteEnd {
            site,
            link,
            labels,
            last_command: 0,
            report_seq: 0,
            stale: 0,
            watchdog,
            heard: None,
        }
    }

    /// One remote tick at `now`: the newest command that arrived, the
    /// site's tick, the report out.
    pub(crate) fn step(&mut self, now: f64) -> Result<ReportMsg, (Culprit, Fault)> {
        if let Some(w) = &self.watchdog {
            self.heard = self.peer().heard;
            if w.silent(self.heard, now) {
                return Err((Culprit::Link, LOCAL_SILENT));
            }
        }
        let mut target = None;
        while let Some(cmd) = self.link.call(None, |l| l.receive_command(now)) {
            if cmd.seq <= self.last_command {
                self.stale += 1;
                continue;
            }
            self.last_command = cmd.seq;
            target = Some(cmd.target);
        }
        let mut msg = self.site.tick(target).map_err(|f| (Culprit::Robot, f))?;
        self.report_seq += 1;
        msg.seq = self.report_seq;
        msg.sent = now;
        msg.command = self.last_command;
        self.link
            .call(Err(PANICKED), |l| l.send_report(now, &msg))
            .map_err(|f| (Culprit::Link, f))?;
        Ok(msg)
    }

    /// Details of a fault of this end at `t`.
    pub(crate) fn detail(&self, culprit: Culprit, cause: &StopCause, t: f64) -> Option<String> {
        match (cause, culprit, &self.watchdog) {
            (StopCause::Fault(f), Culprit::Link, Some(watchdog))
                if f.kind == FaultKind::OperatorSilent =>
            {
                Some(watchdog.explain(self.heard, t, "message heard"))
            }
            (StopCause::Fault(f), _, _) => f.detail().map(str::to_string),
            _ => None,
        }
    }
}

/// What both ends' bookkeeping answers about their link end.
macro_rules! link_end_queries {
    ($end:ty) => {
        impl $end {
            /// The first panic of this site's plugins, else of its link end.
            pub(crate) fn contained_panic(&self) -> Option<(Culprit, &str)> {
                self.site.contained_panic().or_else(|| self.link_panic())
            }
            /// The link end's panic, if it panicked.
            pub(crate) fn link_panic(&self) -> Option<(Culprit, &str)> {
                self.link.panic().map(|m| (Culprit::Link, m))
            }
            /// What the link end counted (nothing, once it panicked).
            pub fn link_stats(&self) -> (LinkStats, LinkStats) {
                self.link.read(Default::default(), |l| l.stats())
            }
            /// What the link end measured (off the tick path).
            pub(crate) fn link_notes(&self) -> Vec<String> {
                self.link.read(Vec::new(), |l| l.notes())
            }
            /// What the link end has heard from the other end.
            pub(crate) fn peer(&self) -> PeerStatus {
                self.link.read(PeerStatus::default(), |l| l.peer())
            }
            /// The link's summary for the report as this end saw it,
            /// `ends` naming where the link's ends ran.
            pub fn link_summary(&self, ends: &str) -> crate::record::LinkSummary {
                let (commands, reports) = self.link_stats();
                crate::record::LinkSummary {
                    ends: ends.into(),
                    commands,
                    reports,
                    out_of_order: self.stale,
                    notes: self.link_notes(),
                }
            }
        }
    };
}

link_end_queries!(LocalEnd);
link_end_queries!(RemoteEnd);

impl LocalEnd {
    /// Tells the remote end the operator is done.
    pub(crate) fn finish_link(&mut self, now: f64) {
        self.link.call((), |l| l.finish(now));
    }

    /// How long the scripted operator's session lasts, s, if it knows.
    pub fn session_length(&self) -> Option<f64> {
        self.site.session_length()
    }
}

/// The record of one tick from both sites' products.
pub(crate) fn record(t: f64, local: &LocalTick, remote: &ReportMsg) -> TickRecord {
    TickRecord {
        t,
        master: local.master.position,
        master_velocity: local.master.velocity,
        clutch: local.master.clutch,
        virtual_position: local.virtual_position,
        rendered: local.rendered,
        device: local.device,
        selection: local.selection,
        switched: local.switched,
        local_detection: local.detection,
        belief: local.belief,
        command: local.command_seq,
        remote: *remote,
    }
}

/// What a safe stop records, before the safe actions fill in their outcome.
pub(crate) struct Cause {
    pub tick: u64,
    pub t: f64,
    pub culprit: Culprit,
    pub cause: StopCause,
    pub detail: Option<String>,
    pub record: Option<TickRecord>,
    /// The drivers were deactivated already (the stop is a deactivation's
    /// fault): no safe action calls them again.
    pub ended: bool,
}

impl Cause {
    /// A stop at tick `tick`, time `t`, with no detail or record yet.
    pub fn new(tick: u64, t: f64, culprit: Culprit, cause: StopCause) -> Self {
        Cause {
            tick,
            t,
            culprit,
            cause,
            detail: None,
            record: None,
            ended: false,
        }
    }

    /// The stop, named with `labels`, after the safe actions' outcomes; in
    /// a one-site run, `elsewhere` is the site whose safe action is the
    /// other process's.
    pub fn into_stop(
        self,
        labels: &Labels,
        master_zeroed: bool,
        robot_held: Option<crate::signals::Vec3>,
        elsewhere: Option<crate::plugin::Site>,
    ) -> Box<SafeStop> {
        Box::new(SafeStop {
            tick: self.tick,
            t: self.t,
            plugin: labels.name(self.culprit),
            cause: self.cause,
            detail: self.detail,
            master_zeroed,
            robot_held,
            elsewhere,
            record: self.record,
            deactivating: self.ended,
        })
    }
}
