//! `mmt replay RUN.mcap --env OTHER.ron [--out DIR]`: feeds a recorded run's
//! master and robot signals through another system configuration, open loop
//! (its estimators, detectors and policy see what the recorded system saw),
//! and writes the same run folder as `mmt run`, so that one recorded session
//! scores many policies.

use super::session::{conclude, execute, name_of, spinner};
use super::Failure;
use crate::recording::Recording;
use std::path::PathBuf;

/// Options of `mmt replay`.
pub struct ReplayOptions {
    pub recording: PathBuf,
    pub env: PathBuf,
    pub out: Option<PathBuf>,
    /// Replace an earlier result in the folder (`--overwrite`).
    pub overwrite: bool,
}

pub fn run(o: &ReplayOptions) -> Result<(), Failure> {
    let invalid = |message: String| Failure {
        message: format!("error: {message}"),
        code: 2,
    };
    let recording = Recording::read(&o.recording).map_err(invalid)?;
    let ticks = recording.ticks().map_err(invalid)?;
    let n = ticks.len();
    let bytes = std::fs::read(&o.recording).map_err(super::io("read", &o.recording))?;
    let used = mmt_framework::report::RecordingUse {
        path: o.recording.display().to_string(),
        sha256: hex::encode(<sha2::Sha256 as sha2::Digest>::digest(&bytes)),
        ticks: n,
    };
    let out = super::session::Out {
        given: o.out.clone(),
        default: Some(PathBuf::from("runs").join(format!(
            "replay-{}-through-{}",
            name_of(&o.recording.with_extension("")),
            name_of(&o.env)
        ))),
        overwrite: o.overwrite,
    };
    let bar = spinner();
    let finished = execute(
        &o.env,
        None,
        f64::INFINITY,
        out,
        super::session::Pacing::default(),
        super::session::Drivers::Replay(ticks, used),
        &bar,
    )?;
    bar.finish_and_clear();
    let summary = format!(
        "{n} recorded ticks of {} replayed through {} in {:.2} s ({}); run folder {}",
        o.recording.display(),
        o.env.display(),
        finished.wall,
        super::session::pace(finished.report.duration, finished.wall),
        finished.dir.display()
    );
    conclude(&finished, &summary)
}
