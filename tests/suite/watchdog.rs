//! The watchdog: when the link goes silent, the master is at zero force and
//! the robot holds within `run.watchdog_s`; a link that never delivers trips
//! `run.startup_timeout_s`.

use mmt_framework::plugin::{
    CommandMsg, Fault, FaultKind, Link, LinkArgs, LinkStats, LocalLink, OpenEnds, RemoteLink,
    ReportMsg,
};
use mmt_framework::registry::{Configure, LinkFamily};
use mmt_framework::runtime::{build, StopCause, LINK_SILENT};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
struct SilentAfterConfig {
    /// Time from which nothing is delivered.
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::non_negative")]
    after_s: f64,
}

impl Default for SilentAfterConfig {
    fn default() -> Self {
        SilentAfterConfig { after_s: 1.0 }
    }
}

/// A zero-delay link that goes silent (cable pulled) at `after_s`; with
/// `fails`, the remote end's own device fails then instead, with a fault
/// that reads like the watchdog's: the runtime must tell them apart by
/// kind, not by text.
struct SilentAfter {
    after: f64,
    fails: bool,
}

impl Configure<LinkFamily> for SilentAfter {
    type Config = SilentAfterConfig;
    fn configure(c: SilentAfterConfig, _: &LinkArgs) -> Result<Self, String> {
        Ok(SilentAfter {
            after: c.after_s,
            fails: false,
        })
    }
}

impl Link for SilentAfter {
    fn into_ends(self: Box<Self>) -> OpenEnds {
        let (command_out, command_in) = sync_channel(4);
        let (report_out, report_in) = sync_channel(4);
        OpenEnds {
            local: Some(Box::new(SilentLocal {
                after: self.after,
                commands: command_out,
                reports: report_in,
            })),
            remote: Some(Box::new(SilentRemote {
                after: self.after,
                fails: self.fails,
                commands: command_in,
                reports: report_out,
            })),
        }
    }
}

struct SilentLocal {
    after: f64,
    commands: SyncSender<CommandMsg>,
    reports: Receiver<ReportMsg>,
}

impl LocalLink for SilentLocal {
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault> {
        if now < self.after {
            let _ = self.commands.try_send(*msg);
        }
        Ok(())
    }
    fn receive_report(&mut self, _: f64) -> Option<ReportMsg> {
        self.reports.try_recv().ok()
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        Default::default()
    }
}

struct SilentRemote {
    after: f64,
    fails: bool,
    commands: Receiver<CommandMsg>,
    reports: SyncSender<ReportMsg>,
}

impl RemoteLink for SilentRemote {
    fn receive_command(&mut self, _: f64) -> Option<CommandMsg> {
        self.commands.try_recv().ok()
    }
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault> {
        if now >= self.after && self.fails {
            return Err(Fault::device(LINK_SILENT.what));
        }
        if now < self.after {
            let _ = self.reports.try_send(*msg);
        }
        Ok(())
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        Default::default()
    }
}

mmt_framework::register_plugin!(
    LinkFamily,
    "silent_after",
    SilentAfter,
    "test link that delivers nothing after a given time"
);

/// [`SilentAfter`] whose remote end's device fails at `after_s`.
struct FailsAfter(SilentAfter);

impl Configure<LinkFamily> for FailsAfter {
    type Config = SilentAfterConfig;
    fn configure(c: SilentAfterConfig, args: &LinkArgs) -> Result<Self, String> {
        let mut link = SilentAfter::configure(c, args)?;
        link.fails = true;
        Ok(FailsAfter(link))
    }
}

impl Link for FailsAfter {
    fn into_ends(self: Box<Self>) -> OpenEnds {
        Box::new(self.0).into_ends()
    }
}

mmt_framework::register_plugin!(
    LinkFamily,
    "fails_after",
    FailsAfter,
    "test link whose device fails after a given time"
);

fn environment(name: &str, link: &str, run: &str) -> std::path::PathBuf {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("watchdog");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(
        &path,
        format!(
            r#"Environment(
    include: [
        "{root}/environments/thesis/lab.ron",
        "{root}/environments/scenarios/touch_table.ron",
        "{root}/environments/rigs/sim.ron",
        "{root}/environments/systems/proactive.ron",
    ],
    link: {link},
    run: {run},
)
"#
        ),
    )
    .unwrap();
    path
}

#[test]
fn a_link_that_goes_silent_stops_the_run_within_the_watchdog_time() {
    let path = environment(
        "silent.ron",
        r#"(kind: "silent_after", params: (after_s: 1.0))"#,
        "(rate_hz: 1000, seed: 1, watchdog_s: 0.05)",
    );
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let mut run = build(&env, &registry).unwrap();
    let mut last_ok = None;
    let stop = loop {
        match run.step() {
            Ok(r) => last_ok = Some(r),
            Err(stop) => break stop,
        }
    };
    // The last report left at t = 0.999 s; silence is declared on the first
    // tick more than 50 ms later.
    assert!((stop.t - 1.050).abs() < 0.0015, "{}", stop.t);
    assert_eq!(stop.cause, StopCause::Fault(LINK_SILENT));
    assert!(
        stop.plugin.starts_with("link `silent_after`"),
        "{}",
        stop.plugin
    );
    assert!(
        stop.detail
            .as_deref()
            .unwrap()
            .contains("run.watchdog_s = 0.05 s"),
        "{stop}"
    );
    assert!(stop.master_zeroed);
    assert!(stop.robot_held.is_some());
    assert!(last_ok.unwrap().t < stop.t);
}

#[test]
fn a_link_that_never_delivers_trips_the_startup_timeout() {
    let path = environment(
        "never.ron",
        r#"(kind: "silent_after", params: (after_s: 0.0))"#,
        "(rate_hz: 1000, seed: 1, startup_timeout_s: 0.2)",
    );
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    let mut run = build(&env, &registry).unwrap();
    let stop = (0..1000).find_map(|_| run.step().err()).unwrap();
    assert!((stop.t - 0.201).abs() < 1e-9, "{}", stop.t);
    assert!(
        stop.detail
            .as_deref()
            .unwrap()
            .contains("run.startup_timeout_s = 0.2 s"),
        "{stop}"
    );
}

#[test]
fn a_delay_below_the_watchdog_time_runs_to_the_end() {
    let path = environment(
        "delayed.ron",
        r#"(kind: "delay", params: (one_way_s: 0.25, jitter_s: 0.02, loss: 0.05))"#,
        "(rate_hz: 1000, seed: 1)",
    );
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    let mut run = build(&env, &registry).unwrap();
    while !run.finished() {
        run.step().unwrap();
    }
}

#[test]
fn a_device_fault_worded_like_the_watchdog_is_not_explained_as_one() {
    let path = environment(
        "fails.ron",
        r#"(kind: "fails_after", params: (after_s: 1.0))"#,
        "(rate_hz: 1000, seed: 1, watchdog_s: 0.05)",
    );
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let mut run = build(&env, &registry).unwrap();
    let stop = loop {
        if let Err(stop) = run.step() {
            break stop;
        }
    };
    // It stops on the tick the device failed, not a watchdog time later.
    assert!((stop.t - 1.0).abs() < 0.0015, "{}", stop.t);
    let StopCause::Fault(fault) = stop.cause else {
        panic!("{stop}");
    };
    assert_eq!(fault.kind, FaultKind::Device);
    assert_eq!(fault.what, LINK_SILENT.what);
    // No watchdog explanation for what the watchdog did not find.
    assert_eq!(stop.detail, None, "{stop}");
}
