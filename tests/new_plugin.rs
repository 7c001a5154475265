//! `mmt new-plugin`: the generated crate builds, passes its own tests and
//! clippy, loads as a shared object through the environment file it came
//! with, and runs on the simulated rig.

use mmt_testkit::Trial;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::mmt;

/// The target folder the shared-object tests use too, so that the framework
/// and its dependencies compile once for both.
fn target_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("shared-object-plugins/target")
}

fn cargo(dir: &Path, args: &[&str]) {
    let out = Command::new(env!("CARGO"))
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", target_dir())
        .args(args)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {args:?} failed in {}:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_generated_submodel_plugin_builds_loads_and_runs_as_generated() {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR")).join("new-plugin");
    let _ = std::fs::remove_dir_all(&base);
    let dir = base.join("damped_inertia");
    let dir_arg = dir.display().to_string();
    let out = mmt(&[
        "new-plugin",
        "damped_inertia",
        "--family",
        "submodel",
        "--dir",
        &dir_arg,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "Cargo.toml",
        "Cargo.lock",
        "src/lib.rs",
        "environments/damped_inertia.ron",
        "README.md",
    ] {
        assert!(dir.join(f).is_file(), "{f} was not written");
    }
    // Its own tests and lints pass as generated.
    cargo(&dir, &["test", "--quiet"]);
    cargo(
        &dir,
        &["clippy", "--quiet", "--all-targets", "--", "-D", "warnings"],
    );
    cargo(&dir, &["build", "--quiet"]);
    // Where the generated environment file expects the shared object.
    let lib = "libdamped_inertia.so";
    std::fs::create_dir_all(dir.join("target/debug")).unwrap();
    std::fs::copy(
        target_dir().join("debug").join(lib),
        dir.join("target/debug").join(lib),
    )
    .unwrap();

    let mut registry = mmt_all::registry().unwrap();
    let summary = Trial::new(dir.join("environments/damped_inertia.ron"))
        .run(&mut registry)
        .unwrap_or_else(|e| panic!("{e}"));
    let free = summary.plugins.iter().find(|p| p.id == "free").unwrap();
    assert_eq!(free.kind, "damped_inertia");
    assert!(
        free.source.contains("shared object") && free.source.ends_with(lib),
        "{}",
        free.source
    );
    assert!(summary.stop.is_none(), "{:?}", summary.stop);
    let zones: Vec<&str> = summary.zones.iter().map(|z| z.zone.as_str()).collect();
    assert_eq!(zones, ["Free", "Surface", "Free"]);
    // The generated model is identified in free space: C_t exists and the
    // mass comes out within 50 g of the simulated 0.35 kg.
    let first = &summary.zones[0];
    assert!(first.convergence_from_entry.is_some());
    assert!(first.mass_error.unwrap().abs() < 0.05, "{first:?}");
}

#[test]
fn new_plugin_refuses_bad_names_unknown_families_and_used_folders() {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR")).join("new-plugin-refusals");
    std::fs::create_dir_all(base.join("used")).unwrap();
    std::fs::write(base.join("used/keep.txt"), "mine").unwrap();
    let used = base.join("used").display().to_string();
    let out = mmt(&["new-plugin", "fine_name", "--dir", &used]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("exists and is not empty"));
    assert_eq!(
        std::fs::read_to_string(base.join("used/keep.txt")).unwrap(),
        "mine"
    );
    let out = mmt(&["new-plugin", "Bad Name"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not a plugin name"));
    let out = mmt(&["new-plugin", "fine_name", "--family", "policy"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("there is no template for the `policy` family yet"));
}
