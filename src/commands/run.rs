//! `mmt run ENV.ron [--out DIR] [--seed N]`: run an environment and write its
//! run folder: `report.md`, `report.json` and the full log `log.mcap`.

use super::{builtin_registry, Failure};
use indicatif::{ProgressBar, ProgressStyle};
use mmt_framework::report::{report, to_markdown, RunReport};
use mmt_framework::runtime::{build, true_submodel, TickRecord};
use std::path::{Path, PathBuf};

/// Options of `mmt run`.
pub struct RunOptions {
    pub env: PathBuf,
    pub out: Option<PathBuf>,
    pub seed: Option<u64>,
    pub max_seconds: f64,
}

pub(crate) fn io(what: &str, path: &Path) -> impl FnOnce(std::io::Error) -> Failure {
    let (what, path) = (what.to_string(), path.display().to_string());
    move |e| Failure {
        message: format!("error: cannot {what} {path}: {e}"),
        code: 1,
    }
}

/// The environment's name: its file stem.
pub(crate) fn name_of(env: &Path) -> String {
    env.file_stem()
        .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned())
}

/// A finished run.
pub(crate) struct Finished {
    pub report: RunReport,
    /// The right submodel at each record, from the ground truth.
    pub truth: Vec<Option<u16>>,
    pub records: Vec<TickRecord>,
    pub submodels: Vec<String>,
    pub seed: u64,
    pub wall: f64,
}

/// Runs one environment to the end of its scenario (or `max_seconds`).
pub(crate) fn execute(
    env_path: &Path,
    seed: Option<u64>,
    max_seconds: f64,
    bar: &ProgressBar,
) -> Result<Finished, Failure> {
    let mut registry = builtin_registry()?;
    let mut env = mmt_framework::config::load(env_path, &mut registry)?;
    if let Some(seed) = seed {
        env.run.seed = seed;
    }
    let mut lockstep = build(&env, &registry).map_err(|e| Failure {
        message: format!("error: {e}"),
        code: 2,
    })?;
    let max_ticks = (max_seconds * env.run.rate_hz) as usize;
    // Every record the run will keep is allocated before it starts.
    let mut records = Vec::with_capacity(max_ticks);
    let name = name_of(env_path);
    let started = std::time::Instant::now();
    while !lockstep.finished() && records.len() < max_ticks {
        let record = lockstep.step().map_err(|f| Failure {
            message: format!("error: {name} stopped at t = {:.3} s: {f}", lockstep.time()),
            code: 1,
        })?;
        records.push(record);
        if records.len() % 1000 == 0 {
            bar.set_message(format!("{name}: t = {:.0} s simulated", lockstep.time()));
            bar.tick();
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let ids: Vec<String> = env.system.submodels.iter().map(|s| s.id.clone()).collect();
    let rep = report(&name, &ids, |z, obj| true_submodel(&env, z, obj), &records);
    let truth = records
        .iter()
        .map(|r| r.truth.and_then(|g| true_submodel(&env, g.zone, g.object)))
        .collect();
    Ok(Finished {
        report: rep,
        truth,
        records,
        submodels: ids,
        seed: env.run.seed,
        wall,
    })
}

/// Writes `report.json`, `report.md`, `log.mcap` and the plots into `dir`.
pub(crate) fn write_folder(dir: &Path, run: &Finished) -> Result<String, Failure> {
    let rep = &run.report;
    std::fs::create_dir_all(dir).map_err(io("create", dir))?;
    crate::log::write_mcap(&dir.join("log.mcap"), &run.submodels, &run.records).map_err(|e| {
        Failure {
            message: format!("error: writing the log: {e}"),
            code: 1,
        }
    })?;
    let data = crate::plots::PlotData {
        records: &run.records,
        truth: &run.truth,
        submodels: &run.submodels,
        name: &run.report.environment,
    };
    crate::plots::write_plots(dir, &data).map_err(|e| Failure {
        message: format!("error: drawing the plots: {e}"),
        code: 1,
    })?;
    let json = serde_json::to_string_pretty(rep).map_err(|e| Failure {
        message: format!("error: {e}"),
        code: 1,
    })?;
    std::fs::write(dir.join("report.json"), json).map_err(io("write", &dir.join("report.json")))?;
    let md = to_markdown(rep);
    std::fs::write(dir.join("report.md"), &md).map_err(io("write", &dir.join("report.md")))?;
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

pub fn run(o: &RunOptions) -> Result<(), Failure> {
    let bar = spinner();
    let finished = execute(&o.env, o.seed, o.max_seconds, &bar)?;
    bar.finish_and_clear();
    let (rep, wall, seed) = (&finished.report, finished.wall, finished.seed);
    let out = o
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-seed{seed}", rep.environment)));
    let md = write_folder(&out, &finished)?;
    print!("{md}");
    println!(
        "\n{:.1} s simulated in {wall:.2} s ({:.0}x real time); run folder {}",
        rep.duration,
        rep.duration / wall.max(1e-9),
        out.display()
    );
    Ok(())
}
