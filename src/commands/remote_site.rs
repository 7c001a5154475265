//! `mmt run ENV --site remote`: the robot's machine. Runs the remote site in
//! real time until the local site says goodbye (or its watchdog puts the
//! robot in its hold), and writes `remote.md` and `remote.json`: ticks,
//! deadlines and what the link counted, refused frames among them. The
//! zones are scored by the local process, which has the records.

use super::session::{io, name_of, RunOptions};
use super::{builtin_registry, Failure};
use mmt_framework::record::LinkSummary;
use mmt_framework::runtime::{Deadlines, Execution, RealTimeOptions, Run, Sites};
use serde::Serialize;
use std::fmt::Write;
use std::path::PathBuf;

/// What the remote process writes.
#[derive(Serialize)]
struct RemoteSummary {
    environment: String,
    ticks: u64,
    /// The local site said it finished.
    local_finished: bool,
    deadlines: Deadlines,
    link: LinkSummary,
    /// The safe stop, if the run ended in one.
    stop: Option<String>,
}

fn to_markdown(s: &RemoteSummary) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# {} (remote site)\n", s.environment);
    let end = match (&s.stop, s.local_finished) {
        (Some(_), _) => "stopped in its safe state",
        (None, true) => "the local site finished",
        (None, false) => "the time limit passed",
    };
    let _ = writeln!(md, "{} ticks; ended because {end}.", s.ticks);
    mmt_framework::report::deadlines_markdown(&mut md, &s.deadlines);
    mmt_framework::report::link_markdown(&mut md, &s.link);
    if let Some(stop) = &s.stop {
        let _ = writeln!(md, "\n## Safe stop\n\n{stop}");
    }
    md
}

pub fn run(o: &RunOptions) -> Result<(), Failure> {
    let mut registry = builtin_registry()?;
    let mut env = mmt_framework::config::load(&o.env, &mut registry)?;
    if let Some(seed) = o.seed {
        env.run.seed = seed;
    }
    let run = Run::build(&env, &registry, Sites::Remote).map_err(|e| Failure {
        message: format!("error: {e}"),
        code: 2,
    })?;
    let name = name_of(&o.env);
    let default = PathBuf::from("runs").join(format!("{name}-seed{}-remote", env.run.seed));
    let (dir, moved) = super::run_folder::claim(o.out.clone(), default, o.overwrite)?;
    if let Some(note) = moved {
        eprintln!("{note}");
    }
    let rt = o.realtime.unwrap_or_default();
    let options = RealTimeOptions {
        rate_hz: env.run.rate_hz,
        max_seconds: o.max_seconds,
        sched_fifo: rt.sched_fifo,
        lock_memory: rt.lock_memory,
    };
    eprintln!(
        "{name}: remote site up; waiting for the local site (run.startup_timeout_s = {} s)",
        env.run.startup_timeout_s
    );
    // A remote site records nothing: the local process logs the run.
    let done = run.execute(Execution::RealTime(options), &mut |_| true);
    let deadlines = done.deadlines.into_iter().next().unwrap_or_default();
    let summary = RemoteSummary {
        environment: name.clone(),
        ticks: deadlines.ticks,
        local_finished: done.peer_finished,
        deadlines,
        link: done.link,
        stop: done.stop.as_ref().map(|s| s.to_string()),
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Failure {
        message: format!("error: remote.json: {e}"),
        code: 1,
    })?;
    std::fs::write(dir.join("remote.json"), json).map_err(io("write", &dir.join("remote.json")))?;
    let md = to_markdown(&summary);
    std::fs::write(dir.join("remote.md"), &md).map_err(io("write", &dir.join("remote.md")))?;
    if let Some(stop) = &summary.stop {
        return Err(Failure {
            message: format!(
                "error: {name} (remote site) stopped: {stop}\nits summary is in {}",
                dir.display()
            ),
            code: 1,
        });
    }
    print!("{md}");
    println!("\nremote site folder {}", dir.display());
    Ok(())
}
