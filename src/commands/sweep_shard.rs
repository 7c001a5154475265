//! Sweeps that outgrow one machine: `mmt sweep --shard K/N` runs every N-th
//! run of the grid from the K-th, so a Slurm job array (`--shard
//! $((SLURM_ARRAY_TASK_ID))/$SLURM_ARRAY_TASK_COUNT`), GNU parallel or any
//! batch scheduler spreads one sweep over many machines; `mmt sweep
//! --merge DIR...` reads the shards' `sweep.json`, checks that they are the
//! shards of one grid and that none is missing, and writes the same
//! tables and figures as the grid run whole.

use super::Failure;
use crate::sweep_table::{SweepRow, SweepRun};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Which part of the grid a run of `mmt sweep` covers: shard `index` of
/// `count`, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not a shard: write K/N with 1 <= K <= N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse::<u64>().map_err(|_| bad())?,
            n.trim().parse::<u64>().map_err(|_| bad())?,
        );
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// True when grid run `i` (0-based, in grid order) is this shard's.
    pub fn takes(&self, i: usize) -> bool {
        i as u64 % self.count == self.index - 1
    }
}

/// The grid a sweep ran (or a shard of it): what `--merge` checks the
/// shards agree on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// The systems' names, in the order given.
    pub systems: Vec<String>,
    /// One-way delays, ms.
    pub delays_ms: Vec<f64>,
    /// Seeds 1..=seeds.
    pub seeds: u64,
    /// Stop each run after this much simulated time, s.
    pub max_seconds: f64,
    /// The shard this file holds; None for a whole grid (or a merge).
    pub shard: Option<Shard>,
}

impl Grid {
    /// Runs in the whole grid.
    pub fn size(&self) -> usize {
        self.systems.len() * self.delays_ms.len() * self.seeds as usize
    }

    /// Where a run sits in grid order (system, delay, seed), if it belongs.
    pub fn position(&self, r: &SweepRun) -> Option<usize> {
        let s = self.systems.iter().position(|x| *x == r.system)?;
        let d = self.delays_ms.iter().position(|x| *x == r.delay_ms)?;
        let k = r.seed.checked_sub(1).filter(|k| *k < self.seeds)? as usize;
        Some((s * self.delays_ms.len() + d) * self.seeds as usize + k)
    }
}

/// What a sweep writes to `sweep.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepFile {
    pub grid: Grid,
    pub rows: Vec<SweepRow>,
    pub runs: Vec<SweepRun>,
}

fn refuse(message: String) -> Failure {
    Failure { message, code: 2 }
}

/// Reads the shards' `sweep.json` under `dirs` and returns the whole
/// grid's runs in grid order.
pub fn merge(dirs: &[PathBuf]) -> Result<(Grid, Vec<SweepRun>), Failure> {
    let mut grid: Option<(Grid, PathBuf)> = None;
    let mut slots: Vec<Option<SweepRun>> = Vec::new();
    let mut seen = Vec::new();
    for dir in dirs {
        let path = dir.join("sweep.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| refuse(format!("error: {}: {e}", path.display())))?;
        let file: SweepFile = serde_json::from_str(&text).map_err(|e| {
            refuse(format!(
                "error: {}: not the sweep.json of an mmt sweep: {e}",
                path.display()
            ))
        })?;
        let shard = file.grid.shard.ok_or_else(|| {
            refuse(format!(
                "error: {} holds a whole grid, not a shard: there is nothing to merge it with",
                path.display()
            ))
        })?;
        let whole = Grid {
            shard: None,
            ..file.grid.clone()
        };
        match &grid {
            None => {
                slots = vec![None; whole.size()];
                grid = Some((whole.clone(), path.clone()));
            }
            Some((g, first)) if *g != whole => {
                return Err(refuse(format!(
                    "error: {} is a shard of another grid than {}: {:?} against {:?}",
                    path.display(),
                    first.display(),
                    whole,
                    g
                )))
            }
            Some((g, first)) if seen.iter().any(|s: &Shard| s.count != shard.count) => {
                return Err(refuse(format!(
                    "error: {} is shard {}/{}, but {} was split into {} (grid {:?})",
                    path.display(),
                    shard.index,
                    shard.count,
                    first.display(),
                    seen[0].count,
                    g.systems
                )))
            }
            _ => {}
        }
        if seen.contains(&shard) {
            return Err(refuse(format!(
                "error: shard {}/{} is given twice ({})",
                shard.index,
                shard.count,
                path.display()
            )));
        }
        seen.push(shard);
        let g = &grid.as_ref().expect("set above").0;
        for run in file.runs {
            let i = g
                .position(&run)
                .filter(|i| shard.takes(*i))
                .ok_or_else(|| {
                    refuse(format!(
                        "error: {} holds a run ({}, {} ms, seed {}) that is not shard {}/{}'s",
                        path.display(),
                        run.system,
                        run.delay_ms,
                        run.seed,
                        shard.index,
                        shard.count
                    ))
                })?;
            slots[i] = Some(run);
        }
    }
    let (grid, _) =
        grid.ok_or_else(|| refuse("error: --merge needs at least one folder".into()))?;
    let count = seen[0].count;
    let missing: Vec<String> = (1..=count)
        .filter(|k| !seen.iter().any(|s| s.index == *k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(refuse(format!(
            "error: the shards given do not cover the grid: shard {} missing",
            missing.join(", ")
        )));
    }
    let runs = slots
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.ok_or_else(|| {
                refuse(format!(
                    "error: run {i} of the grid is in no shard's sweep.json (a shard that did not finish?)"
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((grid, runs))
}

/// The default folder of a merge: beside the first shard's, `-merged`.
pub fn merged_folder(dirs: &[PathBuf]) -> PathBuf {
    let first = dirs
        .first()
        .map(PathBuf::as_path)
        .unwrap_or(Path::new("runs/sweep"));
    let name = first
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    first.with_file_name(format!("{name}-merged"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_split_the_grid_without_overlap() {
        let shards: Vec<Shard> = (1..=3).map(|k| format!("{k}/3").parse().unwrap()).collect();
        for i in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.takes(i)).count(), 1, "run {i}");
        }
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
