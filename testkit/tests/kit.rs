//! The kit on the project's own short scenario: summaries are complete,
//! overrides take effect, machine-specific fields are redacted, bad input
//! is a located error.

use mmt_testkit::{Trial, TrialError};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn a_short_proactive_run_summarises_into_a_reviewed_snapshot() {
    let mut registry = mmt_all::registry().unwrap();
    let summary = Trial::new(root().join("tests/environments/short_proactive.ron"))
        .run(&mut registry)
        .unwrap();
    assert_eq!(summary.environment, "short_proactive");
    assert!(summary.stop.is_none());
    let zones: Vec<&str> = summary.zones.iter().map(|z| z.zone.as_str()).collect();
    assert_eq!(zones, ["Free", "Surface", "Free"]);
    let modes: Vec<(&str, &str)> = summary
        .switches
        .iter()
        .map(|s| (s.mode.as_str(), s.submodel.as_str()))
        .collect();
    assert_eq!(modes.first(), Some(&("detection", "free")));
    assert!(modes.contains(&("recall", "free")), "{modes:?}");
    assert!(summary.wall_seconds > 0.0);
    assert!(summary
        .plugins
        .iter()
        .any(|p| p.family == "robot driver" && p.kind == "sim_franka"));
    mmt_testkit::assert_summary!(summary);
}

#[test]
fn seed_duration_and_scenario_overrides_take_effect() {
    let mut registry = mmt_all::registry().unwrap();
    let env = root().join("environments/thesis/proactive.ron");
    // The thesis protocol is ~76 s; cut at 2 s, it is still in free space.
    let short = Trial::new(&env)
        .seconds(2.0)
        .seed(9)
        .run(&mut registry)
        .unwrap();
    assert_eq!(short.ticks, 2000);
    assert_eq!(short.seed, 9);
    assert_eq!(short.simulated_seconds, 2.0);
    // The touch-table scenario instead of the protocol: three zones in ~6 s.
    let touch = Trial::new(&env)
        .scenario(root().join("environments/scenarios/touch_table.ron"))
        .run(&mut registry)
        .unwrap();
    assert!(
        touch.simulated_seconds < 10.0,
        "{}",
        touch.simulated_seconds
    );
    let zones: Vec<&str> = touch.zones.iter().map(|z| z.zone.as_str()).collect();
    assert_eq!(zones, ["Free", "Surface", "Free"]);
}

#[test]
fn wall_time_and_plugin_sources_are_redacted() {
    let mut registry = mmt_all::registry().unwrap();
    let summary = Trial::new(root().join("environments/thesis/reactive.ron"))
        .seconds(0.01)
        .run(&mut registry)
        .unwrap();
    assert!(summary.wall_seconds > 0.0);
    assert!(summary
        .plugins
        .iter()
        .all(|p| p.source.starts_with("built-in crate")));
    // Both show as placeholders in the snapshot.
    mmt_testkit::assert_summary!(summary);
}

#[test]
fn a_missing_or_malformed_environment_is_a_located_error() {
    let mut registry = mmt_all::registry().unwrap();
    let err = Trial::new("no/such/file.ron")
        .run(&mut registry)
        .unwrap_err();
    assert!(matches!(err, TrialError::Config(_)));
    assert!(err.to_string().contains("no/such/file.ron"), "{err}");
    let bad = std::env::temp_dir().join("mmt-testkit-bad.ron");
    std::fs::write(&bad, "Environment(run: (rate_hz: -5))").unwrap();
    let err = Trial::new(&bad).run(&mut registry).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("mmt-testkit-bad.ron:1:"), "{text}");
}
