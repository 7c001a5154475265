//! The default build already has every feature that `--features franka`
//! turns on in crates the workspace shares (plugins/franka/Cargo.toml asks
//! for them, and says why): a build with all features then compiles
//! franka-rs and what only it uses, not the physics engine and the Zenoh
//! stack a second time. When franka-rs asks for more, this test names the
//! crate and the features to add there.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// Every registry package of the workspace's graph (normal, build and dev
/// edges, as `cargo test` resolves it) with each feature set it is built
/// with.
fn graph(all_features: bool) -> BTreeMap<String, BTreeSet<String>> {
    let mut cargo = Command::new(env!("CARGO"));
    cargo.current_dir(env!("CARGO_MANIFEST_DIR")).args([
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
    ]);
    if all_features {
        cargo.arg("--all-features");
    }
    let out = cargo.output().expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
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
         all-features steps compile them again; ask for these in plugins/franka/Cargo.toml:\n{}",
        changed.join("\n")
    );
}
