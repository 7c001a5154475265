//! Overrides that merge: a later file's section is laid over the
//! included one field by field, lists replaced whole, a plugin's params
//! merged when the kind stays; `load_with_sources` says where each value
//! came from.

use mmt_framework::config::{self, Environment};
use std::path::{Path, PathBuf};

fn environments() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("environments")
}

/// Loads `text` as if it were a file `name` in `environments/improved/`.
fn load(text: &str) -> Result<Environment, config::ConfigError> {
    let mut registry = mmt_all::registry().unwrap();
    let path = environments()
        .join("improved")
        .join("override-under-test.ron");
    config::load_str(&path, text, &mut registry)
}

/// True when the resolved `params` set `name` to `value`.
fn sets(params: &str, name: &str, value: &str) -> bool {
    params.contains(&format!("{name}: {value}"))
}

#[test]
fn a_later_file_that_changes_only_the_grasped_mass_keeps_the_objects() {
    let base = load(r#"Environment(include: ["proactive.ron"])"#).unwrap();
    let heavier = load(
        r#"Environment(include: ["proactive.ron"], world: (grasped: (mass: 0.5)), run: (seed: 7))"#,
    )
    .unwrap();
    assert_eq!(heavier.world.grasped.mass, 0.5);
    assert_eq!(heavier.world.objects, base.world.objects);
    assert_eq!(heavier.world.objects.len(), 2);
    assert_eq!(heavier.world.grasped.size, base.world.grasped.size);
    assert_eq!(
        heavier.world.grasped.gripper_mass,
        base.world.grasped.gripper_mass
    );
    // The run merges too: the seed changes, the rate stays.
    assert_eq!(heavier.run.seed, 7);
    assert_eq!(heavier.run.rate_hz, base.run.rate_hz);
    // Everything else is the included environment's.
    assert_eq!(heavier.system, base.system);
    assert_eq!(heavier.scenario, base.scenario);
    // A list is replaced whole: one object written is the world's only one.
    let one = load(
        r#"Environment(include: ["proactive.ron"], world: (objects: [(id: "table", submodel: "table", shape: Surface(top_centre: (0.5, 0.0, 0.0), size: (0.8, 0.6), thickness: 0.04))]))"#,
    );
    assert_eq!(one.unwrap().world.objects.len(), 1);
}

#[test]
fn a_plugin_of_the_same_kind_merges_its_params_and_another_kind_replaces_them() {
    let base = load(r#"Environment(include: ["multiple-model.ron"])"#).unwrap();
    let policy = |e: &Environment| e.system.policy.clone().unwrap();
    let p = policy(&base).params;
    assert!(
        sets(&p, "zone_memory", "Some(8.0)") && sets(&p, "dwell", "0.02"),
        "{p}"
    );
    let tuned = load(
        r#"Environment(include: ["multiple-model.ron"], system: (policy: (kind: "multiple_model", params: (dwell: 0.1))))"#,
    )
    .unwrap();
    // The dwell changes; the zone memory the included system set is kept;
    // the submodels, estimator and rendering are the included ones.
    let p = policy(&tuned).params;
    assert!(sets(&p, "dwell", "0.1"), "{p}");
    assert!(sets(&p, "zone_memory", "Some(8.0)"), "{p}");
    assert_eq!(tuned.system.submodels, base.system.submodels);
    assert_eq!(tuned.system.estimator, base.system.estimator);
    assert_eq!(tuned.system.rendering, base.system.rendering);
    // Another kind: its own defaults, nothing of the other plugin's.
    let other = load(
        r#"Environment(include: ["multiple-model.ron"], system: (policy: (kind: "ree_selector")))"#,
    )
    .unwrap();
    assert_eq!(policy(&other).kind, "ree_selector");
    assert!(!policy(&other).params.contains("zone_memory"));
    // A bad value in the later layer is located there, in its own file.
    let e = load(
        r#"Environment(include: ["multiple-model.ron"], system: (policy: (kind: "multiple_model", params: (dwell: -1.0))))"#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("override-under-test.ron:1:"), "{e}");
    assert!(e.contains("system.policy.params.dwell"), "{e}");
}

#[test]
fn a_partial_system_needs_what_no_file_gave_and_says_so() {
    let e = load(
        r#"Environment(include: ["../thesis/lab.ron", "../thesis/protocol.ron", "../rigs/sim.ron"], system: (submodels: [(id: "free", kind: "inertial")]))"#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("the system has no estimator"), "{e}");
    assert!(e.contains("system.estimator"), "{e}");
    let e = load(
        r#"Environment(include: ["../thesis/proactive.ron"], rig: (haptic: (kind: "sim_omega6")), link: (kind: "delay"))"#,
    );
    // The rig merges: the robot driver is the included one's.
    let env = e.unwrap();
    assert_eq!(env.rig.unwrap().robot.kind, "sim_franka");
}

#[test]
fn origins_name_the_file_each_value_came_from() {
    let mut registry = mmt_all::registry().unwrap();
    let dir = std::env::temp_dir().join(format!("mmt-origins-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("heavier.ron");
    let lab = environments().join("thesis").join("proactive.ron");
    std::fs::write(
        &file,
        format!(
            "Environment(include: [{:?}], world: (grasped: (mass: 0.5)))",
            lab.display().to_string()
        ),
    )
    .unwrap();
    let (_, sources) = config::load_with_sources(&file, &mut registry).unwrap();
    let origins = &sources.origins;
    let from = |field: &str| {
        origins
            .iter()
            .find(|(f, _)| f == field)
            .map(|(_, p)| p.file_name().unwrap().to_string_lossy().into_owned())
    };
    assert_eq!(from("world.grasped.mass").as_deref(), Some("heavier.ron"));
    assert_eq!(from("world.grasped.size").as_deref(), Some("lab.ron"));
    assert_eq!(from("world.objects").as_deref(), Some("lab.ron"));
    assert_eq!(from("scenario.steps").as_deref(), Some("protocol.ron"));
    assert_eq!(from("world.objects[0].id"), None, "a list is one value");
    // Every file read, the one loaded first.
    let names: Vec<_> = sources
        .files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names[0], "heavier.ron");
    for f in ["proactive.ron", "lab.ron", "protocol.ron", "sim.ron"] {
        assert!(names.iter().any(|n| n == f), "{f} not in {names:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_later_file_that_changes_only_the_operator_keeps_the_start_and_the_steps() {
    let base = load(r#"Environment(include: ["proactive.ron"])"#).unwrap();
    let faster =
        load(r#"Environment(include: ["proactive.ron"], scenario: (operator: (speed: 0.08)))"#)
            .unwrap();
    let (b, f) = (base.scenario.unwrap(), faster.scenario.unwrap());
    assert_eq!(f.operator.speed, 0.08);
    assert_eq!(f.operator.press_stiffness, b.operator.press_stiffness);
    assert_eq!(f.start.value, b.start.value);
    assert_eq!(f.steps.len(), b.steps.len());
    // Steps are a list: written, they replace the included ones whole.
    let held = load(
        r#"Environment(include: ["proactive.ron"], scenario: (steps: [Hold(duration: 1.0)]))"#,
    )
    .unwrap()
    .scenario
    .unwrap();
    assert_eq!(held.steps.len(), 1);
    assert_eq!(held.start.value, b.start.value);
    // With no start anywhere, the scenario section is named.
    let err = load(
        r#"Environment(include: ["../thesis/lab.ron", "system.ron"], scenario: (steps: [Hold(duration: 1.0)]))"#,
    )
    .unwrap_err();
    assert!(
        err.message.contains("the scenario has no `start`"),
        "{}",
        err.render()
    );
    assert_eq!(
        err.field.as_deref(),
        Some("scenario.start"),
        "{}",
        err.render()
    );
}

#[test]
fn a_path_parameter_is_relative_to_the_file_that_wrote_it_not_the_working_directory() {
    // The two-machines link names its key "link.key": beside link.ron,
    // whichever folder mmt runs in and whichever file includes it.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("mmt-path-rule-{}", std::process::id()));
    let inner = dir.join("inner");
    std::fs::create_dir_all(&inner).unwrap();
    std::fs::write(
        inner.join("link.ron"),
        r#"Environment(link: (kind: "zenoh", params: (session: "p", key_file: "keys/link.key")))"#,
    )
    .unwrap();
    let thesis = root.join("environments/thesis/proactive.ron");
    std::fs::write(
        dir.join("top.ron"),
        format!(
            "Environment(include: [{:?}, \"inner/link.ron\"])",
            thesis.display().to_string()
        ),
    )
    .unwrap();
    let key = |env: &mmt_framework::config::Environment| -> String {
        let params = &env.link.as_ref().unwrap().params;
        let fields = mmt_framework::params::span::raw_fields(params).unwrap();
        let (_, v) = fields.into_iter().find(|(k, _)| k == "key_file").unwrap();
        ron::from_str(&v).unwrap()
    };
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&dir.join("top.ron"), &mut registry).unwrap();
    assert_eq!(key(&env), inner.join("keys/link.key").display().to_string());

    // Written again in the including file, it is relative to that one.
    std::fs::write(
        dir.join("top.ron"),
        format!(
            "Environment(include: [{:?}, \"inner/link.ron\"], link: (kind: \"zenoh\", params: (key_file: \"mine.key\")))",
            thesis.display().to_string()
        ),
    )
    .unwrap();
    let env = mmt_framework::config::load(&dir.join("top.ron"), &mut registry).unwrap();
    assert_eq!(key(&env), dir.join("mine.key").display().to_string());

    // An absolute path stays as written.
    let absolute = dir.join("elsewhere/abs.key").display().to_string();
    std::fs::write(
        dir.join("top.ron"),
        format!(
            "Environment(include: [{:?}], link: (kind: \"zenoh\", params: (session: \"p\", key_file: {absolute:?})))",
            thesis.display().to_string()
        ),
    )
    .unwrap();
    let env = mmt_framework::config::load(&dir.join("top.ron"), &mut registry).unwrap();
    assert_eq!(key(&env), absolute);
    std::fs::remove_dir_all(&dir).unwrap();
}
