//! What every command that runs an environment shares (`run`, `compare`,
//! `replay`, `sweep` and either `--site`): its options, how a run executes
//! into a run folder (`report.md`, `report.json`, the full log `log.mcap`
//! and the plots), how it ends, and the errors it reports. Commands depend
//! on this module; it depends on none of them.

use super::{builtin_registry, Failure};
use crate::log::{LogHeader, McapLog};
use indicatif::{ProgressBar, ProgressStyle};
use mmt_framework::record::TickRecord;
use mmt_framework::report::{
    plugins_used, report, to_markdown, DropMeter, Provenance, RunReport, StopSummary,
};
use mmt_framework::runtime::{report_names, Execution, RealTimeOptions, Run, SafeStop, Sites};
use std::path::{Path, PathBuf};

/// Records in flight between the run and the log writer.
const LOG_QUEUE: usize = 4096;

/// Options of `mmt run`.
pub struct RunOptions {
    pub env: PathBuf,
    pub out: Option<PathBuf>,
    /// Replace an earlier result in the run folder (`--overwrite`).
    pub overwrite: bool,
    pub seed: Option<u64>,
    pub max_seconds: f64,
    /// Pace in real time with these options (None: as fast as possible).
    pub realtime: Option<RealTime>,
    /// Run one site only, the other being another process (`--site`).
    pub site: Option<Site>,
    /// Serve the log live to Foxglove on this address (`--foxglove`).
    pub foxglove: Option<String>,
}

pub use mmt_framework::plugin::Site;

/// `--realtime` options.
#[derive(Clone, Copy, Debug, Default)]
pub struct RealTime {
    pub sched_fifo: Option<i32>,
    pub lock_memory: bool,
}

pub(crate) use super::io;

fn internal(what: &str) -> impl FnOnce(String) -> Failure + '_ {
    move |e| Failure {
        message: format!("error: {what}: {e}"),
        code: 1,
    }
}

/// How fast `simulated` seconds went by in `wall` seconds, as a user reads
/// it: "64x real time" for a virtual run, "0.23x real time" for a real-time
/// one slowed by its drivers' setup (a real arm's approach), never "0x".
pub(crate) fn pace(simulated: f64, wall: f64) -> String {
    let factor = simulated / wall.max(1e-9);
    match factor {
        f if f >= 10.0 => format!("{f:.0}x real time"),
        f if f >= 1.0 => format!("{f:.1}x real time"),
        f => format!("{f:.2}x real time"),
    }
}

/// The environment's name: its file stem.
pub(crate) fn name_of(env: &Path) -> String {
    env.file_stem()
        .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned())
}

/// Names of environments shown side by side: their file stems, each
/// prefixed with its folder's name where two stems are the same
/// (`thesis-proactive` and `improved-proactive`).
pub(crate) fn distinct_names(envs: &[PathBuf]) -> Vec<String> {
    let stems: Vec<String> = envs.iter().map(|e| name_of(e)).collect();
    stems
        .iter()
        .zip(envs)
        .map(|(stem, env)| {
            let twice = stems.iter().filter(|s| *s == stem).count() > 1;
            let folder = env
                .parent()
                .and_then(|p| p.file_name())
                .map(|f| f.to_string_lossy().into_owned());
            match (twice, folder) {
                (true, Some(folder)) => format!("{folder}-{stem}"),
                _ => stem.clone(),
            }
        })
        .collect()
}

/// A finished run.
pub(crate) struct Finished {
    pub report: RunReport,
    /// The right submodel at each record, from the ground truth.
    pub truth: Vec<Option<u16>>,
    pub records: Vec<TickRecord>,
    pub submodels: Vec<String>,
    pub wall: f64,
    /// The run folder.
    pub dir: PathBuf,
    /// The safe stop the run ended in, if a plugin panicked or faulted.
    pub stop: Option<Box<SafeStop>>,
}

/// Where a run's driver signals come from.
pub(crate) enum Drivers {
    /// The environment's rig, both sites in this process.
    Rig,
    /// The rig's haptic device only: the remote site is another process.
    LocalSite,
    /// A recording, open loop, and what it is.
    Replay(
        Vec<mmt_framework::runtime::RecordedTick>,
        mmt_framework::report::RecordingUse,
    ),
}

/// How a run is paced and watched.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Pacing<'a> {
    /// Pace in real time with these options (None: as fast as possible,
    /// unless the link needs the wall clock).
    pub realtime: Option<RealTime>,
    /// Serve the log live to Foxglove on this address.
    pub live: Option<&'a str>,
}

/// What the run hands the log writer.
// A stop comes once per run, a tick every millisecond: boxing the stop to
// even out the variants would save nothing that matters.
#[allow(clippy::large_enum_variant)]
enum LogItem {
    Tick(TickRecord),
    Stop(SafeStop),
}

/// The folder a run writes into: the user's, or `default`, or when that is
/// `None` too, `runs/<name>-seed<seed>`; claimed by [`run_folder::claim`]
/// (`overwrite` replaces an earlier result there).
///
/// [`run_folder::claim`]: super::run_folder::claim
#[derive(Clone, Debug, Default)]
pub(crate) struct Out {
    pub given: Option<PathBuf>,
    pub default: Option<PathBuf>,
    pub overwrite: bool,
}

/// Runs one environment to the end of its scenario (or `max_seconds`) into
/// the folder `out` claims. The log leaves the run through a
/// bounded queue to a writer thread that writes `log.mcap` as the run goes.
pub(crate) fn execute(
    env_path: &Path,
    seed: Option<u64>,
    max_seconds: f64,
    out: Out,
    pacing: Pacing<'_>,
    drivers: Drivers,
    bar: &ProgressBar,
) -> Result<Finished, Failure> {
    let Pacing { realtime, live } = pacing;
    let mut registry = builtin_registry()?;
    let (mut env, sources) = mmt_framework::config::load_with_sources(env_path, &mut registry)?;
    if let Some(seed) = seed {
        env.run.seed = seed;
    }
    let started_unix_ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let replaying = matches!(drivers, Drivers::Replay(..));
    let recording = match &drivers {
        Drivers::Replay(_, used) => Some(used.clone()),
        _ => None,
    };
    let run = match drivers {
        Drivers::LocalSite => Run::build(&env, &registry, Sites::Local),
        Drivers::Rig => Run::build(&env, &registry, Sites::Both),
        Drivers::Replay(ticks, _) => {
            // Open loop: the system sees the recorded signals; what it
            // renders and commands goes nowhere.
            let (haptic, robot) = mmt_framework::runtime::replay_drivers(ticks);
            Run::build_given(
                &env,
                &registry,
                Box::new(haptic),
                Box::new(robot),
                (
                    "the recording's master".into(),
                    "the recording's robot".into(),
                ),
            )
        }
    };
    let run = run.map_err(|e| Failure {
        message: format!("error: {e}"),
        code: 2,
    })?;
    let names = report_names(&env, &registry).map_err(|e| Failure {
        message: format!("error: {e}"),
        code: 2,
    })?;
    let max_ticks = (max_seconds * env.run.rate_hz) as usize;
    let options = |rt: RealTime| RealTimeOptions {
        rate_hz: env.run.rate_hz,
        max_seconds,
        sched_fifo: rt.sched_fifo,
        lock_memory: rt.lock_memory,
    };
    // A network runs on the wall clock (virtual time would outrun it), and
    // so does one site of a two-process run.
    let execution = run.execution(
        realtime.map(options),
        max_ticks as u64,
        options(RealTime::default()),
        replaying,
    );
    let real_time = matches!(execution, Execution::RealTime(_));
    let name = name_of(env_path);
    // A scripted session's length is known: the bar shows the fraction done
    // and an estimate of the time left, in virtual and in real time. A bar
    // another run already measures (compare's) stays a spinner for this one.
    let session = (run.session_length())
        .map(|s| s.min(max_seconds))
        .filter(|s| *s > 0.0 && bar.length().is_none());
    let progress = session.map(|s| {
        bar.set_length((s * 1000.0).round() as u64);
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:30}] {percent:>3}% [{elapsed} < {eta}]")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.clone()
    });
    let default = out
        .default
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{name}-seed{}", env.run.seed)));
    let (dir, moved) = super::run_folder::claim(out.given, default, out.overwrite)?;
    if let Some(note) = moved {
        bar.suspend(|| eprintln!("{note}"));
    }
    let ids: Vec<String> = env.system.submodels.iter().map(|s| s.id.clone()).collect();
    let provenance = Provenance {
        mmt_version: env!("CARGO_PKG_VERSION").to_string(),
        git_commit: env!("MMT_GIT_COMMIT").to_string(),
        environment: env_path.display().to_string(),
        files: sources
            .files
            .iter()
            .map(|f| f.display().to_string())
            .collect(),
        seed: env.run.seed,
        rate_hz: env.run.rate_hz,
        started_unix_ns,
        plugins: plugins_used(&env, &registry),
        recording,
    };
    // Each file as it was read, so the log can rebuild the run on its own.
    let files: Vec<(String, String)> = sources
        .files
        .iter()
        .filter_map(|f| Some((f.display().to_string(), std::fs::read_to_string(f).ok()?)))
        .collect();
    let header = LogHeader {
        provenance: &provenance,
        resolved: &env.to_ron(),
        files: &files,
        wall_clock: real_time,
        world: &env.world,
    };
    let mut log =
        McapLog::create(&dir.join("log.mcap"), &names, &header).map_err(internal("the log"))?;
    if let Some(address) = live {
        let at = log.serve_live(address, &name).map_err(|e| Failure {
            message: format!("error: {e}"),
            code: 1,
        })?;
        bar.suspend(|| {
            eprintln!("live view: ws://{at} (in Foxglove: Open connection, Foxglove WebSocket)")
        });
    }
    let (queue, incoming) = std::sync::mpsc::sync_channel::<LogItem>(LOG_QUEUE);
    // A test hook: a writer that stalls this long at its first record falls
    // behind a real-time run, as one starved of CPU does
    // (tests/starved_writer.rs).
    let mut writer_stall = std::env::var("MMT_TEST_WRITER_STALL_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .map(std::time::Duration::from_millis);
    // Under real time the writer moves the bar; in virtual time the run's
    // loop does (the writer lags it).
    let writer_bar = real_time.then(|| (bar.clone(), progress.is_some(), name.clone()));
    let late_before = mmt_framework::runtime::late_ticks_so_far();
    let writer = std::thread::spawn(move || -> Result<Vec<TickRecord>, String> {
        let mut log = log;
        let mut kept = Vec::new();
        for item in incoming {
            match item {
                LogItem::Tick(r) => {
                    // The writer, not the tick, moves the bar: under real
                    // time the tick must not touch the terminal.
                    // The live line: simulated time and the ticks that
                    // ended past their slot so far.
                    if let Some((bar, measured, name)) =
                        writer_bar.as_ref().filter(|_| kept.len() % 100 == 0)
                    {
                        let late = mmt_framework::runtime::late_ticks_so_far() - late_before;
                        bar.set_message(format!(
                            "{name}: real time, t = {:.1} s, {late} late ticks",
                            r.t
                        ));
                        if *measured {
                            bar.set_position((r.t * 1000.0) as u64);
                        } else {
                            bar.tick();
                        }
                    }
                    log.write(&r)?;
                    kept.push(r);
                    if let Some(d) = writer_stall.take() {
                        std::thread::sleep(d);
                    }
                }
                LogItem::Stop(stop) => log.write_stop(&stop)?,
            }
        }
        let dropped = log.finish()?;
        if dropped > 0 {
            eprintln!("live view: {dropped} messages dropped for clients that fell behind");
        }
        Ok(kept)
    });
    let started = std::time::Instant::now();
    let mut stop = None;
    let mut drops = DropMeter::default();
    let mut deadlines = Vec::new();
    let mut link = None;
    if real_time {
        bar.set_message(format!("{name}: real time, starting"));
    }
    let mut ticks = 0usize;
    let outcome = run.execute(execution, &mut |record| {
        if real_time {
            // The tick must not wait for the writer: a full queue drops the
            // record, and the meter says which (design §9).
            match queue.try_send(LogItem::Tick(record)) {
                Ok(()) => drops.kept(),
                Err(
                    std::sync::mpsc::TrySendError::Full(LogItem::Tick(r))
                    | std::sync::mpsc::TrySendError::Disconnected(LogItem::Tick(r)),
                ) => drops.dropped(&r),
                Err(_) => {}
            }
            return true;
        }
        ticks += 1;
        if ticks % 1000 == 0 {
            bar.set_message(format!("{name}: t = {:.0} s simulated", record.t));
            match &progress {
                Some(p) => p.set_position((record.t * 1000.0) as u64),
                None => bar.tick(),
            }
        }
        // In virtual time a full queue just waits for the writer; a
        // failed writer ends the run (its error is reported below).
        queue.send(LogItem::Tick(record)).is_ok()
    });
    if real_time {
        // In virtual time the failing tick's record went to the log with
        // the others; in real time it is the stop's.
        if let Some(r) = outcome.stop.as_ref().and_then(|s| s.record) {
            let _ = queue.send(LogItem::Tick(r));
        }
        let mut ds = outcome.deadlines;
        if let Some(d) = ds.first_mut() {
            d.notes.push(format!(
                "log: {} tick records dropped because the writer fell behind",
                drops.ticks()
            ));
        }
        deadlines = ds;
        link = Some(outcome.link);
    }
    // Why the run ended, after its failing tick's record: the log is
    // finished as usual, so it stays complete and readable.
    if let Some(safe) = outcome.stop {
        let _ = queue.send(LogItem::Stop((*safe).clone()));
        stop = Some(safe);
    }
    drop(queue);
    let records = writer
        .join()
        .map_err(|_| internal("the log writer")("panicked".into()))?
        .map_err(internal("writing the log"))?;
    let wall = started.elapsed().as_secs_f64();
    let mut rep = report(&name, &names, |z, obj| env.true_submodel(z, obj), &records);
    rep.deadlines = deadlines;
    rep.link = link;
    rep.stop = stop.as_deref().map(StopSummary::of);
    rep.set_dropped(drops.finish());
    rep.provenance = Some(provenance);
    rep.map = mmt_framework::report::map_report(&env, &records);
    let truth = records
        .iter()
        .map(|r| {
            r.remote
                .truth
                .and_then(|g| env.true_submodel(g.zone, g.object))
        })
        .collect();
    Ok(Finished {
        report: rep,
        truth,
        records,
        submodels: ids,
        wall,
        dir,
        stop,
    })
}

/// The error a run that ended in its safe state exits with: 130 when the
/// operator interrupted it, else 1.
pub(crate) fn stopped(name: &str, stop: &SafeStop, dir: &Path) -> Failure {
    if stop.cause == mmt_framework::runtime::StopCause::Interrupted {
        return Failure {
            message: format!(
                "{name}: {stop}\nthe log up to that tick is {}; the report and plots of the run so far are in {}",
                dir.join("log.mcap").display(),
                dir.display()
            ),
            code: 130,
        };
    }
    Failure {
        message: format!(
            "error: {name} stopped: {stop}\nthe log up to that tick is {}; the report and plots of the run so far are in {}",
            dir.join("log.mcap").display(),
            dir.display()
        ),
        code: 1,
    }
}

/// Writes `report.json`, `report.md` and the plots into the run's folder.
pub(crate) fn write_folder(run: &Finished) -> Result<String, Failure> {
    let (dir, rep) = (&run.dir, &run.report);
    let data = crate::plots::PlotData {
        records: &run.records,
        truth: &run.truth,
        submodels: &run.submodels,
        name: &rep.environment,
    };
    crate::plots::write_plots(dir, &data).map_err(internal("drawing the plots"))?;
    let json =
        serde_json::to_string_pretty(rep).map_err(|e| internal("report.json")(e.to_string()))?;
    std::fs::write(dir.join("report.json"), json).map_err(io("write", &dir.join("report.json")))?;
    let md = to_markdown(rep);
    std::fs::write(dir.join("report.md"), &md).map_err(io("write", &dir.join("report.md")))?;
    // A given map that touch did not change has no learned map to write.
    if let Some(m) = rep
        .map
        .as_ref()
        .filter(|m| m.given.is_empty() || !m.learned.is_empty())
    {
        let path = dir.join("learned-map.ron");
        std::fs::write(&path, &m.fragment).map_err(io("write", &path))?;
        let plot = crate::plots::MapPlot {
            name: &rep.environment,
            truth: &m.truth,
            learned: &m.learned,
            records: &run.records,
        };
        crate::plots::write_map(dir, &plot).map_err(internal("drawing the learned map"))?;
    }
    Ok(md)
}

/// A spinner on the terminal, hidden when stderr is not one.
pub(crate) fn spinner() -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{elapsed}]")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar
}

/// Writes the run folder, turns a safe stop into the run's error, else
/// prints the report and `summary`.
pub(crate) fn conclude(finished: &Finished, summary: &str) -> Result<(), Failure> {
    let md = write_folder(finished)?;
    if let Some(stop) = &finished.stop {
        return Err(stopped(&finished.report.environment, stop, &finished.dir));
    }
    print!("{md}");
    println!("\n{summary}");
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_slow_real_time_run_is_not_shown_as_0x() {
        assert_eq!(super::pace(76.2, 1.0), "76x real time");
        assert_eq!(super::pace(10.0, 4.0), "2.5x real time");
        assert_eq!(super::pace(2.4, 10.63), "0.23x real time");
    }
}
