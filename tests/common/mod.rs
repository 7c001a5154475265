//! Helpers shared by integration tests.

// Each test binary links the helpers it uses; the others are unused there.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `mmt` binary under test with `args`, from the repository's
/// root (so that relative environment paths resolve), and waits for it.
pub fn mmt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("mmt runs")
}

/// The Python of the pinned virtual environment `name` (tests/NAME/
/// requirements.txt), installed by `.ci/python-venv` when missing or
/// changed: an independent reference tool a test checks mmt with.
pub fn python_venv(name: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let venv = Command::new("bash")
        .arg(root.join(".ci/python-venv"))
        .arg(name)
        .output()
        .expect("bash");
    assert!(
        venv.status.success(),
        "installing tests/{name}/requirements.txt failed (needs python3 with venv and PyPI): {}",
        String::from_utf8_lossy(&venv.stderr)
    );
    root.join("target").join(name).join("venv/bin/python")
}

/// Makes sure the example plugin `mmt-example-stribeck` is built, and
/// returns the library `environments/thesis/proactive-stiction.ron` loads
/// (`cargo:` finds it in the workspace's target folder). It is built as
/// `cargo test --workspace` builds it, with that command's features, so
/// under `cargo test --workspace` nothing is compiled again (a `cargo build
/// -p` would resolve other features and compile the framework and its
/// dependencies anew).
pub fn build_stribeck_plugin() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(env!("CARGO"))
        .current_dir(root)
        .args(["test", "--quiet", "--workspace", "--no-run"])
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building the workspace's tests failed");
    mmt_framework::config::cargo_library::locate(&root.join("plugins/examples/stribeck"))
        .unwrap_or_else(|e| panic!("{}", e.message))
}

/// Exports the run folder `out`'s `log.mcap` to `out/csv` with `mmt export`
/// and returns the text of its `stop.csv`: the log must be finished and
/// readable to its end.
pub fn exported_stop(out: &Path) -> String {
    let csv = out.join("csv");
    let export = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("export")
        .arg(out.join("log.mcap"))
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        export.status.success(),
        "{}",
        String::from_utf8_lossy(&export.stderr)
    );
    std::fs::read_to_string(csv.join("stop.csv")).unwrap()
}

/// The shipped environment `name` (a path under `environments/`) run with
/// `seed` by the testkit: its records and its report, scored as `mmt run`
/// scores it. Panics when the run stops early.
pub fn scored_run(
    name: &str,
    seed: u64,
) -> (
    Vec<mmt_framework::record::TickRecord>,
    mmt_framework::report::RunReport,
) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments")
        .join(name);
    scored_run_of(&path, name, seed)
}

/// [`scored_run`] of the environment file at `path`, reported as `name`.
pub fn scored_run_of(
    path: &Path,
    name: &str,
    seed: u64,
) -> (
    Vec<mmt_framework::record::TickRecord>,
    mmt_framework::report::RunReport,
) {
    let mut registry = mmt_all::registry().unwrap();
    let (summary, records) = mmt_testkit::Trial::new(path)
        .seed(seed)
        .run_records(&mut registry)
        .unwrap();
    assert!(summary.stop.is_none(), "{name}: {:?}", summary.stop);
    let e = mmt_framework::config::load(path, &mut registry).unwrap();
    let names = mmt_framework::runtime::report_names(&e, &registry).unwrap();
    let r = mmt_framework::report::report(name, &names, |z, o| e.true_submodel(z, o), &records);
    (records, r)
}

/// Every device force of a run finite and within the omega.6's 12 N.
pub fn assert_within_masters_limit(name: &str, records: &[mmt_framework::record::TickRecord]) {
    for rec in records {
        let f = rec.device.force;
        assert!(
            f.iter().all(|c| c.is_finite()),
            "{name} at {}: {f:?}",
            rec.t
        );
        assert!(f.norm() <= 12.0 + 1e-9, "{name} at {}: {}", rec.t, f.norm());
    }
}

/// The acceptance bound on rendering: every contact zone of `r` (every
/// zone, with `free_too`), first visits included, within the JND (NRMSE
/// below 10 % per axis) or, on an axis the zone hardly moves, where noise
/// dominates its small range, within 1.5x its noise floor; and no one-tick
/// device-force step above the improved systems' rate bound (200 N/s at
/// 1 kHz: 0.2 N).
pub fn assert_rendered(name: &str, r: &mmt_framework::report::RunReport, free_too: bool) {
    for z in r.zones.iter().filter(|z| free_too || z.zone != "Free") {
        for axis in 0..3 {
            let (n, floor) = (z.nrmse[axis].unwrap(), z.noise_floor[axis].unwrap());
            assert!(
                n < 0.10 || n <= 1.5 * floor,
                "{name}, {} on {:?} at {:.2} s, axis {axis}: NRMSE {n:.3}, noise floor {floor:.3}",
                z.zone,
                z.object,
                z.start
            );
        }
        assert!(
            z.max_device_step <= 0.2 + 1e-9,
            "{name}, {} at {:.2} s: a one-tick device-force step of {:.3} N",
            z.zone,
            z.start,
            z.max_device_step
        );
    }
}
