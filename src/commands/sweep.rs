//! `mmt sweep A.ron [B.ron ...] --delay 0,50,100,250,500,1000 --seeds N`:
//! every system over a grid of one-way delays (the `delay` link, ms) and
//! seeds, run in parallel over the machine's cores (rayon), without logs.
//! Writes `sweep.md` (means over seeds), `sweep.json` (every run) and
//! `sweep.png`/`.svg`: identification accuracy, C_t, NRMSE and the
//! rendered force's stability against delay, one line per system.
//! `--shard K/N` runs one shard of the grid and `--merge` joins shards
//! ([`super::sweep_shard`]).

use super::session::io;
use super::sweep_shard::{Grid, Shard, SweepFile};
use super::{builtin_registry, Failure};
use crate::sweep_table::{rows, table, SweepRun};
use indicatif::{ProgressBar, ProgressStyle};
use mmt_framework::registry::LinkFamily;
use mmt_framework::report::report;
use mmt_framework::runtime::{report_names, Execution, Run, Sites};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of `mmt sweep`.
pub struct SweepOptions {
    pub envs: Vec<PathBuf>,
    pub delays_ms: Vec<f64>,
    pub seeds: u64,
    pub out: Option<PathBuf>,
    /// Replace an earlier sweep in the folder (`--overwrite`).
    pub overwrite: bool,
    pub max_seconds: f64,
    /// Run only this shard of the grid.
    pub shard: Option<Shard>,
    /// Merge these shards' folders instead of running.
    pub merge: Vec<PathBuf>,
}

fn one(
    env: &Path,
    system: &str,
    delay_ms: f64,
    seed: u64,
    max_seconds: f64,
) -> Result<SweepRun, Failure> {
    let mut registry = builtin_registry()?;
    let mut e = mmt_framework::config::load(env, &mut registry)?;
    e.run.seed = seed;
    let delay = registry.get::<LinkFamily>("delay").ok_or_else(|| Failure {
        message: "internal error: the delay link is not registered".into(),
        code: 1,
    })?;
    let params = (delay.factory.resolve)(Some(&format!("(one_way_s: {})", delay_ms / 1000.0)))
        .map_err(|f| Failure {
            message: format!("error: delay {delay_ms} ms: {}", f.message),
            code: 2,
        })?;
    e.link = Some(mmt_framework::config::PluginEntry {
        kind: "delay".into(),
        params,
    });
    let run = Run::build(&e, &registry, Sites::Both).map_err(|b| Failure {
        message: format!("error: {}: {b}", env.display()),
        code: 2,
    })?;
    let max_ticks = (max_seconds * e.run.rate_hz) as usize;
    let mut records = Vec::with_capacity(max_ticks.min(200_000));
    let execution = Execution::Virtual {
        max_ticks: max_ticks as u64,
    };
    let done = run.execute(execution, &mut |r| {
        records.push(r);
        true
    });
    let stopped = done.stop.map(|s| s.to_string());
    let names = report_names(&e, &registry).map_err(|b| Failure {
        message: format!("error: {}: {b}", env.display()),
        code: 2,
    })?;
    let system = system.to_string();
    let rep = report(&system, &names, |z, o| e.true_submodel(z, o), &records);
    let first = |zone: &str| rep.zones.iter().find(|z| z.zone == zone);
    let rate = e.run.rate_hz;
    let squares: f64 = records
        .windows(2)
        .map(|w| ((w[1].device.force - w[0].device.force) * rate).norm_squared())
        .sum();
    Ok(SweepRun {
        system,
        delay_ms,
        seed,
        right_percent: 100.0 * rep.correct_fraction,
        right_percent_paired: rep.correct_fraction_paired.map(|f| 100.0 * f),
        convergence_surface: first("Surface").and_then(|z| z.convergence_from_entry),
        convergence_cavity: first("Cavity").and_then(|z| z.convergence_from_entry),
        nrmse_surface: first("Surface")
            .map_or([None; 3], |z| z.nrmse.map(|n| n.map(|n| 100.0 * n))),
        nrmse_surface_paired: first("Surface")
            .map_or([None; 3], |z| z.nrmse_paired.map(|n| n.map(|n| 100.0 * n))),
        force_rate_rms: (squares / records.len().max(2) as f64).sqrt(),
        max_device_force: rep.max_device_force,
        stopped,
    })
}

pub fn run(o: &SweepOptions) -> Result<(), Failure> {
    if !o.merge.is_empty() {
        let (grid, runs) = super::sweep_shard::merge(&o.merge)?;
        let out = claim(o, super::sweep_shard::merged_folder(&o.merge))?;
        return write(&out, grid, runs);
    }
    if o.delays_ms.iter().any(|d| !d.is_finite() || *d < 0.0) {
        return Err(Failure {
            message: "error: --delay takes non-negative milliseconds, e.g. 0,50,100".into(),
            code: 2,
        });
    }
    if o.seeds == 0 {
        return Err(Failure {
            message: "error: --seeds must be at least 1".into(),
            code: 2,
        });
    }
    // Every file loads before the grid starts: a typo fails at once.
    for env in &o.envs {
        let mut registry = builtin_registry()?;
        mmt_framework::config::load(env, &mut registry)?;
    }
    let systems: Vec<String> = super::session::distinct_names(&o.envs);
    // Claimed before the grid runs: a refusal comes at once, not after it.
    let out = claim(o, {
        let mut name = format!("sweep-{}", systems.join("-"));
        if let Some(s) = o.shard {
            name += &format!("-shard-{}-of-{}", s.index, s.count);
        }
        PathBuf::from("runs").join(name)
    })?;
    // Grid order: system, delay, seed. A shard takes every N-th from its K-th.
    let grid: Vec<(&PathBuf, &String, f64, u64)> = o
        .envs
        .iter()
        .zip(&systems)
        .flat_map(|(e, name)| {
            o.delays_ms
                .iter()
                .flat_map(move |d| (1..=o.seeds).map(move |s| (e, name, *d, s)))
        })
        .enumerate()
        .filter(|(i, _)| o.shard.is_none_or(|s| s.takes(*i)))
        .map(|(_, run)| run)
        .collect();
    let bar = ProgressBar::new(grid.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs [{elapsed} < {eta}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let runs: Vec<SweepRun> = grid
        .par_iter()
        .map(|(e, name, d, s)| {
            let r = one(e, name, *d, *s, o.max_seconds);
            bar.inc(1);
            r
        })
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();
    let grid = Grid {
        systems,
        delays_ms: o.delays_ms.clone(),
        seeds: o.seeds,
        max_seconds: o.max_seconds,
        shard: o.shard,
    };
    write(&out, grid, runs)
}

/// The sweep's folder: `--out` or `default`, by [`super::run_folder::claim`].
fn claim(o: &SweepOptions, default: PathBuf) -> Result<PathBuf, Failure> {
    let (out, moved) = super::run_folder::claim(o.out.clone(), default, o.overwrite)?;
    if let Some(note) = moved {
        eprintln!("{note}");
    }
    Ok(out)
}

/// Writes the table, the JSON and the figures of `runs` over `grid` to `out`.
fn write(out: &Path, grid: Grid, runs: Vec<SweepRun>) -> Result<(), Failure> {
    let rows = rows(&runs, &grid.systems, &grid.delays_ms);
    std::fs::create_dir_all(out).map_err(io("create", out))?;
    let part = grid.shard.map_or(String::new(), |s| {
        format!(
            " (shard {}/{}: {} of {} runs)",
            s.index,
            s.count,
            runs.len(),
            grid.size()
        )
    });
    let md = format!(
        "# mmt sweep: {} over one-way delays {:?} ms{part}\n\n{}",
        grid.systems.join(", "),
        grid.delays_ms,
        table(&rows, grid.seeds)
    );
    std::fs::write(out.join("sweep.md"), &md).map_err(io("write", &out.join("sweep.md")))?;
    let systems = grid.systems.clone();
    let count = runs.len();
    let file = SweepFile { grid, rows, runs };
    let json = serde_json::to_string_pretty(&file).map_err(|e| Failure {
        message: format!("error: {e}"),
        code: 1,
    })?;
    std::fs::write(out.join("sweep.json"), json).map_err(io("write", &out.join("sweep.json")))?;
    crate::plots::write_sweep(out, &file.rows, &systems).map_err(|e| Failure {
        message: format!("error: drawing the sweep: {e}"),
        code: 1,
    })?;
    print!("{md}");
    println!("\n{count} runs; folder {}", out.display());
    Ok(())
}
