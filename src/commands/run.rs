//! `mmt run ENV.ron [--out DIR] [--seed N] [--site local|remote]`: run an
//! environment and write its run folder (see [`super::session`]).

use super::session::{conclude, execute, pace, spinner, Drivers, Pacing, RunOptions, Site};
use super::Failure;

/// `mmt run`: both sites in this process, or one of them (`--site`) with
/// the other in another process.
pub fn run(o: &RunOptions) -> Result<(), Failure> {
    if o.site == Some(Site::Remote) {
        return super::remote_site::run(o);
    }
    let bar = spinner();
    let finished = execute(
        &o.env,
        o.seed,
        o.max_seconds,
        super::session::Out {
            given: o.out.clone(),
            default: None,
            overwrite: o.overwrite,
        },
        Pacing {
            realtime: o.realtime,
            live: o.foxglove.as_deref(),
        },
        if o.site == Some(Site::Local) {
            Drivers::LocalSite
        } else {
            Drivers::Rig
        },
        &bar,
    )?;
    bar.finish_and_clear();
    let summary = format!(
        "{:.1} s simulated and logged in {:.2} s ({}); run folder {}",
        finished.report.duration,
        finished.wall,
        pace(finished.report.duration, finished.wall),
        finished.dir.display()
    );
    conclude(&finished, &summary)
}
