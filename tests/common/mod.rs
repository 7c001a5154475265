//! Helpers shared by integration tests.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Builds the example plugin `mmt-example-stribeck` into
/// `<root>/target/release`, the path `environments/thesis/proactive-stiction.ron`
/// names (whatever CARGO_TARGET_DIR says), and returns the library's path.
pub fn build_stribeck_plugin() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(env!("CARGO"))
        .current_dir(root)
        .args([
            "build",
            "--quiet",
            "--release",
            "-p",
            "mmt-example-stribeck",
        ])
        .arg("--target-dir")
        .arg(root.join("target"))
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building mmt-example-stribeck failed");
    let lib = root.join("target/release/libmmt_example_stribeck.so");
    assert!(lib.is_file());
    lib
}
