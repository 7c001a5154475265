//! Stamps the `mmt` binary with the git commit it is built from, for the
//! provenance every run records (`report.json`, `log.mcap`'s metadata).
//! Outside a git checkout (a source tarball, a crate download) the commit is
//! `unknown`.
//!
//! With the `mujoco` feature it also records where the MuJoCo library is
//! (the run path of the binary and of the tests), so that `mmt` finds the
//! wheel's `libmujoco.so` wherever it is started from.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=MMT_GIT_COMMIT={commit}");
    // Built again when HEAD moves: a checkout or a commit on the branch.
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        println!("cargo:rerun-if-changed={dir}/HEAD");
        if let Some(head) = git(&["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={dir}/{head}");
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
    mujoco_run_path();
}

/// The engine's folder as the binary's run path (see `.ci/mujoco`).
fn mujoco_run_path() {
    println!("cargo:rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_some() {
        if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        }
    }
}
