//! `mmt replay` and `mmt export` on a recorded short run: replaying through
//! its own configuration reproduces the run exactly; through the other
//! system it produces a report; the CSV export has every tick; bad input is
//! a clear error.

use std::path::{Path, PathBuf};

use std::sync::OnceLock;

use crate::common::mmt;

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("replay")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The recorded run: the short proactive scenario, once per test binary.
fn recorded() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let out = dir("recorded");
        let o = mmt(&[
            "run",
            "tests/environments/short_proactive.ron",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    })
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

#[test]
fn replaying_through_its_own_configuration_reproduces_the_run_exactly() {
    let log = recorded().join("log.mcap");
    let out = dir("same");
    let o = mmt(&[
        "replay",
        log.to_str().unwrap(),
        "--env",
        "tests/environments/short_proactive.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (report(recorded()), report(&out));
    assert_eq!(a["ticks"], b["ticks"]);
    // Switch timeline, C_t, NRMSE, parameter errors: bit for bit.
    assert_eq!(a["zones"], b["zones"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("recorded ticks of"));
    // A replay says it is one, and of which file, by its content.
    let used = &b["provenance"]["recording"];
    assert_eq!(used["path"], log.to_str().unwrap());
    assert_eq!(used["ticks"], a["ticks"]);
    let bytes = std::fs::read(&log).unwrap();
    let sha = <sha2::Sha256 as sha2::Digest>::digest(&bytes);
    assert_eq!(used["sha256"], hex::encode(sha));
    assert!(
        a["provenance"].get("recording").is_none(),
        "a run of the rig has none"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let title = md.lines().next().unwrap();
    assert_eq!(
        title,
        format!("# mmt replay: {} through short_proactive", log.display())
    );
    assert!(md.contains("A replay, open loop"), "{md}");
}

#[test]
fn replaying_through_the_reactive_system_scores_the_same_session() {
    let log = recorded().join("log.mcap");
    let out = dir("reactive");
    let o = mmt(&[
        "replay",
        log.to_str().unwrap(),
        "--env",
        "tests/environments/short_reactive.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (report(recorded()), report(&out));
    assert_eq!(a["ticks"], b["ticks"]);
    let zones = |r: &serde_json::Value| -> Vec<String> {
        r["zones"]
            .as_array()
            .unwrap()
            .iter()
            .map(|z| z["zone"].as_str().unwrap().to_string())
            .collect()
    };
    // The same session (ground truth) ...
    assert_eq!(zones(&a), zones(&b));
    // ... scored by a policy that switches by estimation error instead.
    let modes: Vec<String> = b["zones"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|z| z["switches"].as_array().unwrap().iter())
        .map(|s| s["mode"].as_str().unwrap().to_string())
        .collect();
    assert!(modes.iter().all(|m| m == "estimation"), "{modes:?}");
    assert!(out.join("report.md").is_file() && out.join("timeline.png").is_file());
}

#[test]
fn export_writes_one_csv_per_topic_with_every_tick() {
    let log = recorded().join("log.mcap");
    let out = dir("csv");
    let o = mmt(&[
        "export",
        log.to_str().unwrap(),
        "--csv",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ticks = report(recorded())["ticks"].as_u64().unwrap() as usize;
    let master = std::fs::read_to_string(out.join("master.csv")).unwrap();
    let mut lines = master.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,clutch,position_x_m,position_y_m,position_z_m,velocity_x_m_per_s,velocity_y_m_per_s,velocity_z_m_per_s")
    );
    assert_eq!(lines.count(), ticks);
    let measured = std::fs::read_to_string(out.join("force_measured.csv")).unwrap();
    let row: Vec<f64> = measured
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    assert_eq!(row.len(), 7);
    assert!(
        measured.starts_with("t_s,force_x_N,force_y_N,force_z_N,torque_x_N_m,"),
        "{}",
        &measured[..80]
    );
    let estimates = std::fs::read_to_string(out.join("estimates.csv")).unwrap();
    // θ under the names and units the submodels declare, not theta_i.
    assert!(
        estimates.starts_with("t_s,channel,error_N,submodel,m_kg,mu\n"),
        "{}",
        &estimates[..80]
    );
    let switches = std::fs::read_to_string(out.join("switches.csv")).unwrap();
    assert!(
        switches.starts_with("t_s,mode,submodel,m_kg,mu\n"),
        "{}",
        &switches[..80]
    );
    // A free-space switch leaves μ empty; a table switch fills it.
    let free = switches.lines().nth(1).unwrap();
    assert!(free.ends_with(','), "{free}");
    assert!(
        switches.lines().any(|l| l.split(',').nth(2) == Some("1")
            && l.split(',')
                .nth(4)
                .is_some_and(|mu| mu.parse::<f64>().is_ok())),
        "{switches}"
    );
    assert!(estimates.lines().count() > ticks, "one row per estimate");
    let ids = std::fs::read_to_string(out.join("submodels.csv")).unwrap();
    assert_eq!(ids, "submodel,id\n0,free\n1,table\n2,cavity\n");
    for f in [
        "slave.csv",
        "switches.csv",
        "detections.csv",
        "truth.csv",
        "force_device.csv",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn a_file_that_is_not_a_run_log_is_a_clear_error() {
    let bad = dir("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(bad.join("x.mcap"), "not mcap").unwrap();
    let path = bad.join("x.mcap");
    let o = mmt(&[
        "replay",
        path.to_str().unwrap(),
        "--env",
        "tests/environments/short_reactive.ron",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a readable mcap log"));
    let o = mmt(&["export", "no/such.mcap", "--csv", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read no/such.mcap"));
}
