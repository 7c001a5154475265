//! CI's steps share their compiled crates. The default build already has
//! every feature that `--features franka` and `--features mujoco` turn on
//! in crates the workspace shares (plugins/franka/Cargo.toml and
//! plugins/mujoco/Cargo.toml ask for them, and say why): a build with all
//! features then compiles franka-rs, mujoco-rs and what only they use, not
//! the physics engine and the Zenoh stack a second time. When either asks
//! for more, this test names the crate and the features to add there. And
//! the workspace's proc macros are compiled alike by `cargo build` and
//! `cargo test`, so the final all-features build reuses the test build's
//! workspace crates.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// What `cargo ARGS` prints, run in the workspace; a failure is the test's.
fn cargo(args: &[&str]) -> Vec<u8> {
    let out = Command::new(env!("CARGO"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Every registry package of the workspace's graph (normal, build and dev
/// edges, as `cargo test` resolves it) with each feature set it is built
/// with.
fn graph(all_features: bool) -> BTreeMap<String, BTreeSet<String>> {
    let mut args = vec![
        "tree",
        "--workspace",
        "--locked",
        "-e",
        "normal,build,dev",
        "--prefix",
        "none",
        "--no-dedupe",
        "-f",
        "{p}|{f}",
    ];
    if all_features {
        args.push("--all-features");
    }
    let out = cargo(&args);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out).lines() {
        let line = line.replace(" (*)", "").replace(" (proc-macro)", "");
        let Some((package, features)) = line.split_once('|') else {
            continue;
        };
        // Path packages (the workspace's own) carry their folder.
        if package.contains('(') {
            continue;
        }
        let entry = graph.entry(package.trim().to_string()).or_default();
        entry.insert(features.trim().to_string());
    }
    graph
}

#[test]
fn the_franka_feature_changes_no_shared_crate_s_features() {
    let (default, all) = (graph(false), graph(true));
    assert!(
        default.keys().any(|p| p.starts_with("rapier3d-f64 ")),
        "the graph was not read: {default:?}"
    );
    let changed: Vec<String> = all
        .iter()
        .filter_map(|(package, features)| {
            let before = default.get(package)?;
            (before != features).then(|| format!("{package}: {before:?} -> {features:?}"))
        })
        .collect();
    assert!(
        changed.is_empty(),
        "--all-features changes the features of crates the default build shares, so CI's \
         all-features steps compile them again; ask for these in the Cargo.toml of the plugin whose feature turns them on (plugins/franka, plugins/mujoco):\n{}",
        changed.join("\n")
    );
}

/// The workspace's own proc-macro crates, from `cargo metadata`.
fn workspace_proc_macros() -> Vec<String> {
    let out = cargo(&["metadata", "--no-deps", "--locked", "--format-version", "1"]);
    let metadata: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let packages = metadata["packages"].as_array().unwrap();
    packages
        .iter()
        .filter(|p| {
            p["targets"].as_array().unwrap().iter().any(|t| {
                t["kind"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|k| k == "proc-macro")
            })
        })
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect()
}

/// The settings of `[profile.dev.package.<name>]` in the workspace's
/// manifest, one `key = value` per line.
fn dev_profile_of(manifest: &str, name: &str) -> Vec<String> {
    let header = format!("[profile.dev.package.{name}]");
    let mut lines = manifest.lines().map(str::trim);
    if !lines.any(|l| l == header) {
        return Vec::new();
    }
    lines
        .take_while(|l| !l.starts_with('['))
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.replace(' ', ""))
        .collect()
}

#[test]
fn the_workspace_s_proc_macros_are_compiled_alike_by_cargo_build_and_cargo_test() {
    // `cargo test` compiles a proc macro for the host alone, without debug
    // info (cargo's build-override default); `cargo build --workspace`
    // compiles it as a member with the dev profile's line tables. Two
    // builds of the macro give every crate that uses it (the framework,
    // and so the whole workspace) a second hash: CI's all-features build
    // compiled the workspace again (60-100 s). One explicit setting makes
    // the two builds one.
    let macros = workspace_proc_macros();
    assert!(
        macros.iter().any(|m| m == "mmt-derive"),
        "no proc macro found: {macros:?}"
    );
    let manifest =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml")).unwrap();
    for name in &macros {
        let settings = dev_profile_of(&manifest, name);
        assert!(
            settings.iter().any(|s| s == "debug=false"),
            "the workspace's Cargo.toml lacks `[profile.dev.package.{name}]` with `debug = false` \
             (it has {settings:?}), so `cargo build` and `cargo test` compile {name} differently"
        );
    }
}
