//! The lockstep executor for simulated rigs: both sites and the link advance
//! together in virtual time, as fast as the CPU allows, deterministically.

use super::local::LocalSite;
use super::record::{TickRecord, MAX_ESTIMATES};
use super::remote::RemoteSite;
use super::safe_stop::{Culprit, Labels, SafeStop, StopCause};
use crate::plugin::{
    CommandMsg, Detection, EstimateReport, Fault, Link, LinkStats, ReportMsg, RobotState,
    MAX_REPORTS,
};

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
};
const NO_DETECTION: Detection = Detection {
    t: 0.0,
    site: crate::plugin::Site::Remote,
    submodel: 0,
    object: None,
    position: crate::signals::Vec3::new(0.0, 0.0, 0.0),
    transition: crate::plugin::Transition::FreeToSurface,
};

/// A lockstep run.
pub struct Lockstep {
    local: LocalSite,
    remote: RemoteSite,
    link: Box<dyn Link>,
    dt: f64,
    tick: u64,
    command_seq: u64,
    report_seq: u64,
    last_command: u64,
    last_report: u64,
    stale: u64,
    labels: Labels,
    stopped: Option<Box<SafeStop>>,
    watchdog: Watchdog,
    last_report_at: Option<f64>,
}

/// How long the local site waits for the remote site's reports before it
/// declares the link silent (DESIGN §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Watchdog {
    /// Longest gap between two reports once they flow, s.
    pub silence_s: f64,
    /// Longest wait for the first report, s.
    pub startup_s: f64,
}

impl Default for Watchdog {
    fn default() -> Self {
        Watchdog {
            silence_s: f64::INFINITY,
            startup_s: f64::INFINITY,
        }
    }
}

/// The fault a silent link is reported as.
pub const LINK_SILENT: Fault = Fault {
    what: "watchdog: the link went silent (no report from the remote site)",
};

impl Lockstep {
    /// Joins two sites by a link.
    pub fn new(local: LocalSite, remote: RemoteSite, link: Box<dyn Link>, rate_hz: f64) -> Self {
        Lockstep {
            local,
            remote,
            link,
            dt: 1.0 / rate_hz,
            tick: 0,
            command_seq: 0,
            report_seq: 0,
            last_command: 0,
            last_report: 0,
            stale: 0,
            labels: Labels::default(),
            stopped: None,
            watchdog: Watchdog::default(),
            last_report_at: None,
        }
    }

    /// Arms the watchdog.
    pub fn with_watchdog(mut self, watchdog: Watchdog) -> Self {
        self.watchdog = watchdog;
        self
    }

    /// Names the run's plugins in its errors.
    pub fn with_labels(mut self, labels: Labels) -> Self {
        self.labels = labels;
        self
    }

    /// The safe stop the run ended in, if it did.
    pub fn stopped(&self) -> Option<&SafeStop> {
        self.stopped.as_deref()
    }

    /// Virtual time of the next tick, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.dt
    }

    /// Messages dropped as stale or out of order.
    pub fn stale(&self) -> u64 {
        self.stale
    }

    /// The link's counts (towards remote, towards local).
    pub fn link_stats(&self) -> (LinkStats, LinkStats) {
        self.link.stats()
    }

    /// True when the local site's scripted operator has finished, or the
    /// run was put in its safe state.
    pub fn finished(&self) -> bool {
        self.stopped.is_some() || self.local.finished()
    }

    /// True when the robot driver paces the run with its own clock.
    pub fn robot_paces(&self) -> bool {
        self.remote.robot_paces()
    }

    /// The first plugin of the run that panicked, with the message.
    fn contained_panic(&self) -> Option<(Culprit, &str)> {
        self.local
            .contained_panic()
            .or_else(|| self.remote.contained_panic())
            .or_else(|| self.link.contained_panic().map(|m| (Culprit::Link, m)))
    }

    /// Advances both sites by one tick. A plugin panic or a driver or link
    /// fault puts the rig in its safe state and ends the run: this call and
    /// every later one return the [`SafeStop`].
    pub fn step(&mut self) -> Result<TickRecord, Box<SafeStop>> {
        if let Some(stop) = &self.stopped {
            return Err(stop.clone());
        }
        let t = self.time();
        let tick = self.tick + 1;
        let outcome = self.advance();
        // A panic is the root cause of whatever fault it left behind.
        let (culprit, cause, record) = match (self.contained_panic(), outcome) {
            (None, Ok(record)) => return Ok(record),
            (Some((c, m)), outcome) => (c, StopCause::Panicked(m.to_string()), outcome.ok()),
            (None, Err((c, fault))) => (c, StopCause::Fault(fault.what), None),
        };
        let detail = match (&cause, culprit) {
            (StopCause::Fault(_), Culprit::Haptic) => self.local.haptic_fault_detail(),
            (StopCause::Fault(_), Culprit::Robot) => self.remote.robot_fault_detail(),
            (StopCause::Fault(w), Culprit::Link) if *w == LINK_SILENT.what => {
                Some(match self.last_report_at {
                    Some(at) => format!(
                        "last report {:.3} s before, run.watchdog_s = {} s",
                        t - at,
                        self.watchdog.silence_s
                    ),
                    None => format!(
                        "none arrived within run.startup_timeout_s = {} s",
                        self.watchdog.startup_s
                    ),
                })
            }
            _ => None,
        };
        let master_zeroed = self.local.zero_master();
        let robot_held = self.remote.hold();
        let stop = Box::new(SafeStop {
            tick,
            t,
            plugin: self.labels.name(culprit),
            cause,
            detail,
            master_zeroed,
            robot_held,
            record,
        });
        self.stopped = Some(stop.clone());
        Err(stop)
    }

    fn advance(&mut self) -> Result<TickRecord, (Culprit, Fault)> {
        let now = self.time();
        // Reports that reached the local site by now, in sequence order.
        let mut estimates = [NO_ESTIMATE; MAX_REPORTS * MAX_DELIVERED];
        let mut detections = [NO_DETECTION; MAX_DELIVERED];
        let (mut ne, mut nd) = (0, 0);
        for _ in 0..MAX_DELIVERED {
            let Some(report) = self.link.receive_report(now) else {
                break;
            };
            if report.seq <= self.last_report {
                self.stale += 1;
                continue;
            }
            self.last_report = report.seq;
            self.last_report_at = Some(now);
            for e in report.estimates.iter().flatten() {
                estimates[ne] = *e;
                ne += 1;
            }
            if let Some(d) = report.detection {
                detections[nd] = d;
                nd += 1;
            }
        }
        let silent = match self.last_report_at {
            Some(at) => now - at > self.watchdog.silence_s,
            None => now > self.watchdog.startup_s,
        };
        if silent {
            return Err((Culprit::Link, LINK_SILENT));
        }
        let local = self
            .local
            .tick(now, &estimates[..ne], &detections[..nd])
            .map_err(|f| (Culprit::Haptic, f))?;
        if let Some(target) = local.command {
            self.command_seq += 1;
            self.link
                .send_command(
                    now,
                    &CommandMsg {
                        seq: self.command_seq,
                        sent: now,
                        target,
                    },
                )
                .map_err(|f| (Culprit::Link, f))?;
        }
        // The remote site acts on the newest command that has arrived.
        let mut target = None;
        while let Some(cmd) = self.link.receive_command(now) {
            if cmd.seq <= self.last_command {
                self.stale += 1;
                continue;
            }
            self.last_command = cmd.seq;
            target = Some(cmd.target);
        }
        let remote = self.remote.tick(target).map_err(|f| (Culprit::Robot, f))?;
        self.report_seq += 1;
        self.link
            .send_report(
                now,
                &ReportMsg {
                    seq: self.report_seq,
                    sent: now,
                    state: remote.state,
                    estimates: remote.estimates,
                    detection: remote.detection,
                },
            )
            .map_err(|f| (Culprit::Link, f))?;
        self.tick += 1;
        Ok(record(
            now,
            &local,
            &remote.state,
            remote.estimates,
            remote.detection,
            remote.truth,
        ))
    }
}

fn record(
    t: f64,
    local: &super::local::LocalTick,
    state: &RobotState,
    estimates: [Option<EstimateReport>; MAX_ESTIMATES],
    remote_detection: Option<Detection>,
    truth: Option<crate::plugin::GroundTruth>,
) -> TickRecord {
    TickRecord {
        t,
        master: local.master.position,
        clutch: local.master.clutch,
        virtual_position: local.virtual_position,
        slave_position: state.position,
        slave_velocity: state.velocity,
        measured: state.wrench,
        rendered: local.rendered,
        device: local.device,
        selection: local.selection,
        switched: local.switched,
        local_detection: local.detection,
        remote_detection,
        estimates,
        truth,
    }
}
