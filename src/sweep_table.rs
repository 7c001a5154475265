//! What a sweep measures: one row per run of the grid, and the means over
//! seeds that `sweep.md` tabulates (shared by a whole sweep and a merge of
//! its shards, [`crate::commands::sweep_shard`]).

use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One run of the grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRun {
    pub system: String,
    pub delay_ms: f64,
    pub seed: u64,
    /// Right submodel selected, % of zone time.
    pub right_percent: f64,
    /// The same paired by command (the selection when each command was
    /// sent, where the robot executed it), %.
    #[serde(default)]
    pub right_percent_paired: Option<f64>,
    /// C_t from entry of the first surface and the first cavity zone, s.
    pub convergence_surface: Option<f64>,
    pub convergence_cavity: Option<f64>,
    /// NRMSE of the first surface zone, x/y/z, %: rendered and measured
    /// force of the same tick.
    pub nrmse_surface: [Option<f64>; 3],
    /// The same paired by command: the force rendered when each command
    /// was sent against the force measured executing it (the model's error
    /// without the delay's), %.
    #[serde(default)]
    pub nrmse_surface_paired: [Option<f64>; 3],
    /// RMS rate of change of the device force, N/s: chatter shows here.
    pub force_rate_rms: f64,
    /// Largest device force, N.
    pub max_device_force: f64,
    /// Why the run ended early, if it did.
    pub stopped: Option<String>,
}

/// The mean of the values present, and how many there were.
fn mean(values: impl Iterator<Item = Option<f64>>) -> (Option<f64>, usize, usize) {
    let (mut sum, mut n, mut all) = (0.0, 0, 0);
    for v in values {
        all += 1;
        if let Some(v) = v {
            sum += v;
            n += 1;
        }
    }
    ((n > 0).then(|| sum / n as f64), n, all)
}

/// Means over seeds of one system at one delay.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    pub system: String,
    pub delay_ms: f64,
    pub right_percent: f64,
    #[serde(default)]
    pub right_percent_paired: Option<f64>,
    pub convergence_surface: Option<f64>,
    pub convergence_cavity: Option<f64>,
    /// Seeds whose surface / cavity zone converged, of all seeds.
    pub converged: (usize, usize, usize),
    pub nrmse_surface: [Option<f64>; 3],
    #[serde(default)]
    pub nrmse_surface_paired: [Option<f64>; 3],
    pub force_rate_rms: f64,
    pub max_device_force: f64,
    pub stopped: usize,
    /// Lowest and highest over seeds of what the figure draws: right
    /// submodel paired by command, C_t surface, paired NRMSE surface on its
    /// worst axis, force rate RMS (its error bars).
    pub ranges: [Option<(f64, f64)>; 4],
}

/// The largest of the axes present: the figure's one number per zone.
pub fn worst(axes: &[Option<f64>; 3]) -> Option<f64> {
    axes.iter().flatten().copied().reduce(f64::max)
}

/// Lowest and highest of the values present.
fn range(values: impl Iterator<Item = Option<f64>>) -> Option<(f64, f64)> {
    values.flatten().fold(None, |r, v| match r {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

pub fn rows(runs: &[SweepRun], systems: &[String], delays: &[f64]) -> Vec<SweepRow> {
    let mut out = Vec::new();
    for system in systems {
        for &d in delays {
            let g: Vec<&SweepRun> = runs
                .iter()
                .filter(|r| &r.system == system && r.delay_ms == d)
                .collect();
            let (cs, ns, all) = mean(g.iter().map(|r| r.convergence_surface));
            let (cc, nc, _) = mean(g.iter().map(|r| r.convergence_cavity));
            let axis = |i: usize| mean(g.iter().map(|r| r.nrmse_surface[i])).0;
            let paired = |i: usize| mean(g.iter().map(|r| r.nrmse_surface_paired[i])).0;
            out.push(SweepRow {
                system: system.clone(),
                delay_ms: d,
                right_percent: mean(g.iter().map(|r| Some(r.right_percent)))
                    .0
                    .unwrap_or(0.0),
                right_percent_paired: mean(g.iter().map(|r| r.right_percent_paired)).0,
                convergence_surface: cs,
                convergence_cavity: cc,
                converged: (ns, nc, all),
                nrmse_surface: [axis(0), axis(1), axis(2)],
                nrmse_surface_paired: [paired(0), paired(1), paired(2)],
                force_rate_rms: mean(g.iter().map(|r| Some(r.force_rate_rms)))
                    .0
                    .unwrap_or(0.0),
                max_device_force: g.iter().map(|r| r.max_device_force).fold(0.0, f64::max),
                stopped: g.iter().filter(|r| r.stopped.is_some()).count(),
                ranges: [
                    range(
                        g.iter()
                            .map(|r| r.right_percent_paired.or(Some(r.right_percent))),
                    ),
                    range(g.iter().map(|r| r.convergence_surface)),
                    range(g.iter().map(|r| worst(&r.nrmse_surface_paired))),
                    range(g.iter().map(|r| Some(r.force_rate_rms))),
                ],
            });
        }
    }
    out
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.digits$}"))
}

/// The sweep's table, means over seeds.
pub fn table(rows: &[SweepRow], seeds: u64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| system | delay (ms) | right submodel (%) | right, paired (%) | C_t surface (s) | C_t cavity (s) | NRMSE surface x/y/z (%) | paired NRMSE surface x/y/z (%) | force rate RMS (N/s) | max device force (N) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {:.0} | {:.1} | {} | {} ({}/{}) | {} ({}/{}) | {}/{}/{} | {}/{}/{} | {:.1} | {:.2} |",
            r.system,
            r.delay_ms,
            r.right_percent,
            opt(r.right_percent_paired, 1),
            opt(r.convergence_surface, 3),
            r.converged.0,
            r.converged.2,
            opt(r.convergence_cavity, 3),
            r.converged.1,
            r.converged.2,
            opt(r.nrmse_surface[0], 1),
            opt(r.nrmse_surface[1], 1),
            opt(r.nrmse_surface[2], 1),
            opt(r.nrmse_surface_paired[0], 1),
            opt(r.nrmse_surface_paired[1], 1),
            opt(r.nrmse_surface_paired[2], 1),
            r.force_rate_rms,
            r.max_device_force
        );
    }
    let _ = writeln!(
        s,
        "\nMeans over {seeds} seed(s); C_t is the mean over the seeds that converged (converged/all). The same-instant NRMSE compares rendered and measured force of one tick, so it counts the delay as model error; the paired one compares the force rendered when each command was sent with the force the robot measured executing it. {}",
        if rows.iter().any(|r| r.stopped > 0) {
            "Some runs ended in their safe state (see sweep.json)."
        } else {
            ""
        }
    );
    s
}
