//! `mmt compare A.ron B.ron ... [--out DIR] [--seed N]`: runs each system (in
//! parallel, one thread each) and writes a side-by-side report
//! (`compare.md`, `compare.json`) and the first-contact figure
//! (`first-contact.png`/`.svg`), with each run's own folder inside.

use super::session::{execute, io, spinner, write_folder, Drivers, Pacing};
use super::Failure;
use mmt_framework::report::RunReport;
use std::fmt::Write;
use std::path::PathBuf;

/// Options of `mmt compare`.
pub struct CompareOptions {
    pub envs: Vec<PathBuf>,
    pub out: Option<PathBuf>,
    /// Replace an earlier comparison in the folder (`--overwrite`).
    pub overwrite: bool,
    pub seed: Option<u64>,
    pub max_seconds: f64,
}

fn cell(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{:.*}", digits, v * scale))
}

/// Which zone of a run a row is: its kind, its object and which visit of
/// that object it is (0 the first).
type ZoneKey = (String, Option<String>, usize);

/// The key of each zone in a run's list of (kind, object).
fn keys(zones: &[(String, Option<String>)]) -> Vec<ZoneKey> {
    zones
        .iter()
        .enumerate()
        .map(|(i, (zone, object))| {
            let visit = zones[..i]
                .iter()
                .filter(|(z, o)| z == zone && o == object)
                .count();
            (zone.clone(), object.clone(), visit)
        })
        .collect()
}

/// A run's zones as (kind, object).
fn kinds(r: &RunReport) -> Vec<(String, Option<String>)> {
    r.zones
        .iter()
        .map(|z| (z.zone.clone(), z.object.clone()))
        .collect()
}

/// The rows of the per-zone table: the zones of the run that has the most,
/// in its order, then any zone only another run met. Runs are matched by
/// what a zone is, not by its position: a system that never reaches the
/// table has no Surface row of its own, and its cavity is the others'.
fn rows(runs: &[Vec<ZoneKey>]) -> Vec<ZoneKey> {
    let mut order: Vec<&Vec<ZoneKey>> = runs.iter().collect();
    order.sort_by_key(|r| std::cmp::Reverse(r.len()));
    let mut rows: Vec<ZoneKey> = Vec::new();
    for key in order.into_iter().flatten() {
        if !rows.contains(key) {
            rows.push(key.clone());
        }
    }
    rows
}

/// The side-by-side Markdown: zones aligned by what they are.
pub fn side_by_side(reports: &[RunReport]) -> String {
    let mut s = String::new();
    let names: Vec<&str> = reports.iter().map(|r| r.environment.as_str()).collect();
    let _ = writeln!(s, "# mmt compare: {}\n", names.join(" vs "));
    let _ = writeln!(
        s,
        "| system | duration (s) | right submodel (%) | largest device force (N) |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for r in reports {
        let _ = writeln!(
            s,
            "| {} | {:.1} | {:.1} | {:.2} |",
            r.environment,
            r.duration,
            r.correct_fraction * 100.0,
            r.max_device_force
        );
    }
    let header: Vec<String> = names
        .iter()
        .map(|n| format!("{n} C_t (s) | {n} NRMSE x/y/z (%) | {n} switches"))
        .collect();
    let _ = writeln!(
        s,
        "\n## Per zone (C_t from entry, cf. Tables 7.1 and 7.3)\n"
    );
    let _ = writeln!(s, "| zone | {} |", header.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(3 * reports.len()));
    let keyed: Vec<Vec<ZoneKey>> = reports.iter().map(|r| keys(&kinds(r))).collect();
    for key in rows(&keyed) {
        let (zone, object, visit) = &key;
        let label = format!(
            "{zone}{}{}",
            object
                .as_ref()
                .map_or_else(String::new, |o| format!(" ({o})")),
            if *visit > 0 { " (again)" } else { "" }
        );
        let cells: Vec<String> = reports
            .iter()
            .zip(&keyed)
            .map(|(r, keys)| match keys.iter().position(|k| *k == key) {
                Some(i) => {
                    let z = &r.zones[i];
                    format!(
                        "{} | {}/{}/{} | {}",
                        cell(z.convergence_from_entry, 1.0, 3),
                        cell(z.nrmse[0], 100.0, 1),
                        cell(z.nrmse[1], 100.0, 1),
                        cell(z.nrmse[2], 100.0, 1),
                        z.switches.len()
                    )
                }
                None => "- | - | -".into(),
            })
            .collect();
        let _ = writeln!(s, "| {label} | {} |", cells.join(" | "));
    }
    s
}

pub fn run(o: &CompareOptions) -> Result<(), Failure> {
    if o.envs.len() < 2 {
        return Err(Failure {
            message: "error: mmt compare needs at least two environments".into(),
            code: 2,
        });
    }
    let names: Vec<String> = super::session::distinct_names(&o.envs);
    let default = PathBuf::from("runs").join(format!("compare-{}", names.join("-")));
    let (out, moved) = super::run_folder::claim(o.out.clone(), default, o.overwrite)?;
    if let Some(note) = moved {
        eprintln!("{note}");
    }
    let bar = spinner();
    let results: Vec<Result<super::session::Finished, Failure>> = std::thread::scope(|scope| {
        let handles: Vec<_> = o
            .envs
            .iter()
            .zip(&names)
            .map(|(env, name)| {
                let bar = bar.clone();
                let dir = out.join(name);
                scope.spawn(move || {
                    execute(
                        env,
                        o.seed,
                        o.max_seconds,
                        // The comparison's folder is claimed: what its
                        // runs' folders hold is an earlier comparison's.
                        super::session::Out {
                            given: Some(dir),
                            default: None,
                            overwrite: true,
                        },
                        Pacing::default(),
                        Drivers::Rig,
                        &bar,
                    )
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(Failure {
                        message: "error: a run panicked".into(),
                        code: 1,
                    })
                })
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut runs = Vec::new();
    for r in results {
        runs.push(r?);
    }
    // Named apart where two files share a stem (thesis/ and improved/).
    let reports: Vec<RunReport> = runs
        .iter()
        .zip(&names)
        .map(|(r, name)| RunReport {
            environment: name.clone(),
            ..r.report.clone()
        })
        .collect();
    for r in &runs {
        write_folder(r)?;
    }
    // A run that ended in its safe state is not a result to compare.
    if let Some(r) = runs.iter().find(|r| r.stop.is_some()) {
        return Err(super::session::stopped(
            &r.report.environment,
            r.stop.as_ref().unwrap(),
            &r.dir,
        ));
    }
    let md = side_by_side(&reports);
    std::fs::write(out.join("compare.md"), &md).map_err(io("write", &out.join("compare.md")))?;
    let json = serde_json::to_string_pretty(&reports).map_err(|e| Failure {
        message: format!("error: {e}"),
        code: 1,
    })?;
    std::fs::write(out.join("compare.json"), json)
        .map_err(io("write", &out.join("compare.json")))?;
    let contacts: Vec<crate::plots::FirstContact> = runs
        .iter()
        .zip(&reports)
        .map(|(r, report)| crate::plots::FirstContact {
            name: &report.environment,
            records: &r.records,
            report,
        })
        .collect();
    crate::plots::write_first_contact(&out, &contacts).map_err(|e| Failure {
        message: format!("error: the first-contact figure in {}: {e}", out.display()),
        code: 1,
    })?;
    print!("{md}");
    println!("\nside-by-side report {}", out.join("compare.md").display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zones(list: &[(&str, Option<&str>)]) -> Vec<ZoneKey> {
        let list: Vec<(String, Option<String>)> = list
            .iter()
            .map(|(z, o)| (z.to_string(), o.map(str::to_string)))
            .collect();
        keys(&list)
    }

    #[test]
    fn zones_are_matched_by_what_they_are_not_by_position() {
        // The reactive system never reaches the table: its second zone is
        // the cavity, the others' fourth.
        let reactive = zones(&[("Free", None), ("Cavity", Some("block")), ("Free", None)]);
        let proactive = zones(&[
            ("Free", None),
            ("Surface", Some("table")),
            ("Free", None),
            ("Cavity", Some("block")),
            ("Free", None),
        ]);
        let rows = rows(&[reactive.clone(), proactive.clone()]);
        assert_eq!(rows, proactive);
        assert_eq!(reactive[1], ("Cavity".into(), Some("block".into()), 0));
        assert_eq!(rows.iter().position(|k| *k == reactive[1]), Some(3));
        // A zone only the shorter run met gets a row of its own.
        let other = zones(&[("Surface", Some("bench"))]);
        assert_eq!(super::rows(&[proactive, other]).len(), 6);
    }
}
