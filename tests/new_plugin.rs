//! `mmt new-plugin`: the generated crate builds out of tree, with its
//! target folder outside it, passes its own tests and clippy's lints, and its
//! generated trial loads it as a shared object through the environment file
//! it came with and runs it on the simulated rig.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::mmt;

/// The target folder the shared-object tests use too, so that the framework
/// and its dependencies compile once for both.
fn target_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("shared-object-plugins/target")
}

/// A rustc wrapper that compiles with clippy's lints and every warning
/// denied, as `cargo clippy --all-targets -- -D warnings` does. Cargo puts
/// a workspace wrapper only around the workspace's own crates (here the
/// generated one), so `cargo test` through it lints the crate in the build
/// it makes anyway: a separate `cargo clippy` would check every dependency
/// a second time, in check mode (43 s of the first crate's 180 on two
/// cores).
fn clippy_wrapper() -> &'static Path {
    static WRAPPER: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    WRAPPER.get_or_init(|| {
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
        let sysroot = Command::new(rustc)
            .args(["--print", "sysroot"])
            .output()
            .expect("rustc runs");
        let sysroot = String::from_utf8_lossy(&sysroot.stdout).trim().to_string();
        let driver = Path::new(&sysroot).join("bin/clippy-driver");
        assert!(
            driver.is_file(),
            "no clippy-driver in {sysroot}/bin: the test lints the generated crate (rustup component add clippy)"
        );
        let script = Path::new(env!("CARGO_TARGET_TMPDIR")).join("clippy-deny-warnings");
        let text = format!("#!/bin/sh\nexec '{}' \"$@\" -D warnings\n", driver.display());
        std::fs::write(&script, text).unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
        script
    })
}

fn cargo(dir: &Path, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO"))
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", target_dir())
        .env("RUSTC_WORKSPACE_WRAPPER", clippy_wrapper())
        .args(args)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {args:?} failed in {}:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Generates a `family` crate called `name` out of tree, runs its tests
/// (the generated trial `trial` among them) with the target folder outside
/// the crate, and its lints; returns the crate's folder.
fn generate_and_test(family: &str, name: &str, trial: &str) -> PathBuf {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR")).join("new-plugin");
    let dir = base.join(name);
    let _ = std::fs::remove_dir_all(&dir);
    let dir_arg = dir.display().to_string();
    let out = mmt(&["new-plugin", name, "--family", family, "--dir", &dir_arg]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "Cargo.toml".to_string(),
        "Cargo.lock".to_string(),
        "src/lib.rs".to_string(),
        format!("environments/{name}.ron"),
        "tests/trial.rs".to_string(),
        "README.md".to_string(),
    ] {
        assert!(dir.join(&f).is_file(), "{f} was not written");
    }
    // No absolute path of this machine: the framework, the testkit and
    // the environments are named relative to the file that names them.
    let checkout = Path::new(env!("CARGO_MANIFEST_DIR"))
        .canonicalize()
        .unwrap();
    for f in ["Cargo.toml".to_string(), format!("environments/{name}.ron")] {
        let text = std::fs::read_to_string(dir.join(&f)).unwrap();
        assert!(
            !text.contains(&checkout.display().to_string()),
            "{f} names the checkout's absolute path:\n{text}"
        );
    }
    // Its own tests, the trial on the simulated rig among them, pass as
    // generated, built with clippy's lints denied (`clippy_wrapper`): the
    // crate has no target that `cargo test` does not build. The trial
    // finds the library that `cargo test` built under the target folder
    // outside the crate.
    let tests = cargo(&dir, &["test", "--", "--test-threads", "2"]);
    assert!(tests.contains(&format!("{trial} ... ok")), "{tests}");
    assert!(
        !dir.join("target").exists(),
        "the build went inside the crate"
    );
    dir
}

#[test]
fn a_generated_submodel_plugin_builds_loads_and_runs_as_generated() {
    let dir = generate_and_test(
        "submodel",
        "damped_inertia",
        "the_plugin_loads_from_its_shared_object_and_identifies_the_mass_on_the_rig",
    );
    // And `mmt` finds the library `cargo test` built, through the same file
    // (what `cargo build` writes is found the same way: the unit tests of
    // mmt_framework::config::cargo_library).
    let env = dir.join("environments/damped_inertia.ron");
    let out = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .env("CARGO_TARGET_DIR", target_dir())
        .args(["check", &env.display().to_string()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let resolved = String::from_utf8_lossy(&out.stdout);
    let built = target_dir().join("debug/deps/libdamped_inertia.so");
    assert!(
        resolved.contains(&built.display().to_string()),
        "{resolved}"
    );
}

#[test]
fn a_generated_estimator_plugin_builds_loads_and_identifies_as_generated() {
    generate_and_test(
        "estimator",
        "drift_kalman",
        "the_estimator_loads_from_its_shared_object_and_identifies_the_mass_on_the_rig",
    );
}

#[test]
fn a_generated_detector_plugin_builds_loads_and_detects_as_generated() {
    generate_and_test(
        "detector",
        "residual_contact",
        "the_detector_loads_from_its_shared_object_and_finds_the_table_on_the_rig",
    );
}

#[test]
fn a_generated_policy_plugin_builds_loads_and_switches_as_generated() {
    generate_and_test(
        "policy",
        "ree_switch",
        "the_policy_loads_from_its_shared_object_and_renders_the_right_submodel_on_the_rig",
    );
}

#[test]
fn the_lint_wrapper_refuses_code_clippy_warns_about() {
    // What makes a lint in a generated crate fail its build: clippy's
    // `needless_return` is a warning, denied here.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("lint-wrapper");
    std::fs::create_dir_all(&dir).unwrap();
    let source = dir.join("needless.rs");
    std::fs::write(&source, "pub fn one() -> u32 {\n    return 1;\n}\n").unwrap();
    let compile = |file: &Path| {
        Command::new(clippy_wrapper())
            .current_dir(&dir)
            .args(["rustc", "--edition", "2021", "--crate-type", "lib"])
            .arg("--emit=metadata")
            .arg(file)
            .output()
            .expect("the wrapper runs")
    };
    let out = compile(&source);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("clippy::needless_return"), "{stderr}");
    // The same code without the lint compiles.
    let clean = dir.join("clean.rs");
    std::fs::write(&clean, "pub fn one() -> u32 {\n    1\n}\n").unwrap();
    let out = compile(&clean);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    let out = mmt(&["new-plugin", "fine_name", "--family", "robot"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("there is no template for the `robot` family")
            && stderr.contains("submodel, estimator, detector, policy"),
        "{stderr}"
    );
}

#[test]
fn an_installed_mmt_finds_its_source_or_says_how_to_point_it_there() {
    // An installed binary, run from a folder in no checkout, after the
    // checkout it was built from has gone (MMT_TEST_BUILT_FROM stands in).
    let root = std::fs::canonicalize(env!("CARGO_MANIFEST_DIR")).unwrap();
    let away = std::env::temp_dir().join(format!("mmt-installed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&away);
    std::fs::create_dir_all(away.join("bin")).unwrap();
    let installed = away.join("bin/mmt");
    std::fs::copy(env!("CARGO_BIN_EXE_mmt"), &installed).unwrap();
    let new_plugin = |cwd: &Path, source: Option<&Path>, dir: &str| {
        let mut c = Command::new(&installed);
        c.current_dir(cwd)
            .env("MMT_TEST_BUILT_FROM", away.join("deleted-checkout"))
            .env_remove("MMT_SOURCE")
            .args(["new-plugin", "spring_two", "--dir", dir]);
        if let Some(s) = source {
            c.env("MMT_SOURCE", s);
        }
        c.output().unwrap()
    };
    let framework_of = |dir: &Path| {
        let toml = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
        toml.lines()
            .find(|l| l.starts_with("mmt-framework"))
            .unwrap()
            .to_string()
    };
    // Nowhere to find it: a clear refusal that writes nothing.
    let o = new_plugin(&away, None, "lost");
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("cannot find the mmt source")
            && stderr.contains("MMT_SOURCE")
            && stderr.contains("--framework"),
        "{stderr}"
    );
    assert!(!away.join("lost").exists());
    // MMT_SOURCE that is not a checkout is named as such.
    let o = new_plugin(&away, Some(&away), "wrong");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not an mmt checkout"));
    // MMT_SOURCE names the checkout: the crate depends on its framework,
    // by a path relative to the crate (no absolute path of this machine).
    let framework = root.join("framework").canonicalize().unwrap();
    let depends_on = |krate: &Path| {
        let line = framework_of(krate);
        let path = line
            .strip_prefix("mmt-framework = { path = \"")
            .and_then(|l| l.strip_suffix("\" }"))
            .unwrap_or_else(|| panic!("{line}"));
        assert!(Path::new(path).is_relative(), "{line}");
        krate.join(path).canonicalize().unwrap()
    };
    let o = new_plugin(&away, Some(&root), "by_source");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(depends_on(&away.join("by_source")), framework);
    assert!(away.join("by_source/Cargo.lock").is_file());
    // Run from inside a checkout, it is that checkout's framework.
    let inside = root.join("plugins");
    let target = away.join("from_inside");
    let o = new_plugin(&inside, None, target.to_str().unwrap());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(depends_on(&target), framework);
    let _ = std::fs::remove_dir_all(&away);
}

/// The `[profile.dev.package.NAME]` opt-levels of `manifest`, in order.
fn opt_levels(manifest: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = manifest.lines().map(str::trim).collect();
    lines
        .windows(2)
        .filter_map(|w| {
            let name = w[0]
                .strip_prefix("[profile.dev.package.")?
                .strip_suffix(']')?;
            let level = w[1].strip_prefix("opt-level = ")?;
            Some((name.trim_matches('"').to_string(), level.to_string()))
        })
        .collect()
}

#[test]
fn a_generated_crate_optimises_what_the_workspace_optimises_for_its_tests() {
    // A workspace's profile does not reach a crate outside it: the template
    // repeats every setting that concerns a crate a generated plugin's
    // trial builds (the physics, the framework, the simulation-side
    // plugins), so its tests run as fast as the workspace's, and the two
    // can share compiled dependencies.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let workspace = opt_levels(&std::fs::read_to_string(root.join("Cargo.toml")).unwrap());
    let template = opt_levels(
        &std::fs::read_to_string(root.join("templates/common/Cargo.toml.tmpl")).unwrap(),
    );
    // Zenoh, the hardware drivers and the MuJoCo rig are no part of a trial
    // (the testkit leaves them out).
    let trial_builds = |name: &str| {
        (name.starts_with("mmt-") && !["mmt-zenoh", "mmt-franka", "mmt-mujoco"].contains(&name))
            || ["rapier3d-f64", "parry3d-f64", "glamx", "glam"].contains(&name)
    };
    let expected: Vec<_> = workspace
        .into_iter()
        .filter(|(name, _)| trial_builds(name))
        .collect();
    assert!(expected.len() >= 10, "{expected:?}");
    for e in &expected {
        assert!(
            template.contains(e),
            "the template lacks {e:?}: {template:?}"
        );
    }
}
