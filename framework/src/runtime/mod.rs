//! The runtime (design §3): a local and a remote site built from an
//! environment, joined by a link, advanced in lockstep in virtual time for
//! simulated rigs.
//!
//! One tick, local then remote:
//!
//! ```text
//! LOCAL  haptic.exchange(force) -> teleop map (clutch) -> virtual position
//!        -> local detectors -> policy(local detections, remote reports)
//!        -> render the selected submodel -> clamp to the device -> next force
//!        -> link.send_command
//! REMOTE link.receive_command -> robot.exchange -> acceleration (A.1)
//!        -> remote detectors -> gated estimators -> link.send_report
//! ```
//!
//! Everything a tick touches is allocated when the run is built.

mod build;
mod ends;
pub mod interrupt;
mod local;
mod lockstep;
mod one_process;
mod plan;
mod realtime;
mod remote;
mod replay;
mod run;
mod safe_stop;
mod site_loop;
mod site_threads;
mod start_line;
mod threaded;

pub use build::{
    build, build_given, build_local_site, build_remote_site, build_with, local_rendering,
    report_names,
};
pub use ends::{LocalEnd, RemoteEnd, Watchdog, LINK_SILENT, LOCAL_SILENT};
pub use local::{LocalRendering, LocalSite};
pub use lockstep::BothSites;
pub use one_process::{run_local_site, run_remote_site, SiteRun};
pub use plan::BuildError;
pub use realtime::{late_ticks_so_far, Deadlines, RealTimeOptions, LATENESS_EDGES_S};
pub use remote::RemoteSite;
pub use replay::{replay_drivers, RecordedTick, ReplayDriver};
pub use run::{Execution, Outcome, Run, Sites};
pub use safe_stop::{Culprit, Labels, SafeStop, StopCause};
pub use threaded::{run_threaded, ThreadedRun};
