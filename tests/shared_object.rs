//! Shared-object plugins end to end: the example crate is built as a cdylib
//! by the test itself, loaded through an environment file, and used; a build
//! with a wrong declaration, a missing file, a library that is not a plugin
//! and a kind registered twice are each refused with a clear error.

use mmt_framework::config;
use mmt_framework::geometry::Placement;
use mmt_framework::plugin::{EstimatorArgs, Regression, SubmodelArgs};
use mmt_framework::registry::{EstimatorFamily, SubmodelFamily};
use mmt_framework::signals::{MasterMotion, RemoteSample, Vec3, Wrench};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const LIB: &str = "libmmt_example_viscous.so";

struct Built {
    dir: PathBuf,
}

/// Builds the example plugin in each of its variants (sound, mismatched
/// declaration, panicking), once per test binary, in a target folder of its
/// own: a variant is a build-time option, and built in the workspace's
/// folder it would overwrite the example's library and test binary there
/// (their file names carry no feature hash) before `cargo test` runs them.
fn built() -> &'static Built {
    static BUILT: OnceLock<Built> = OnceLock::new();
    BUILT.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("shared-object-plugins");
        let target = dir.join("target");
        // The broken builds are a build-time option of the example
        // (MMT_EXAMPLE_FAULT, its build.rs), not features: they exclude each other.
        for (variant, fault) in [
            ("good", ""),
            ("mismatch", "abi-mismatch"),
            ("panics", "panic-on-load"),
            ("panics_on_tick", "panic-on-tick"),
        ] {
            let mut cmd = Command::new(env!("CARGO"));
            cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
                .args([
                    "build",
                    "--quiet",
                    "-p",
                    "mmt-example-viscous",
                    "--target-dir",
                ])
                .arg(&target);
            cmd.env("MMT_EXAMPLE_FAULT", fault);
            let status = cmd.status().expect("cargo runs");
            assert!(
                status.success(),
                "building the example plugin ({variant}) failed"
            );
            let out = dir.join(variant);
            std::fs::create_dir_all(&out).unwrap();
            std::fs::copy(target.join("debug").join(LIB), out.join(LIB)).unwrap();
        }
        // A second copy of the good build, to register its kind twice.
        std::fs::create_dir_all(dir.join("copy")).unwrap();
        std::fs::copy(dir.join("good").join(LIB), dir.join("copy").join(LIB)).unwrap();
        std::fs::write(dir.join("not_a_library.so"), "this is text").unwrap();
        Built { dir }
    })
}

fn lab() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments/thesis/lab.ron")
        .display()
        .to_string()
}

/// Writes an environment that loads `plugins` and uses the plugin's kind for the table.
fn environment(name: &str, plugins: &[&str]) -> PathBuf {
    let list: Vec<String> = plugins.iter().map(|p| format!("{p:?}")).collect();
    let text = format!(
        r#"Environment(
    include: [{lab:?}],
    plugins: [{plugins}],
    system: (
        submodels: [
            (id: "free", kind: "inertial"),
            (id: "table", kind: "viscous_friction", params: (initial_damping: 2.0)),
            (id: "cavity", kind: "cavity_friction"),
        ],
        estimator: (kind: "rls"),
    ),
)
"#,
        lab = lab(),
        plugins = list.join(", ")
    );
    let path = built().dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_shared_object_plugin_loads_from_an_environment_file_and_works() {
    let env_path = environment("uses_plugin.ron", &["good/libmmt_example_viscous.so"]);
    let mut registry = mmt_all::registry().unwrap();
    let env = config::load(&env_path, &mut registry).unwrap_or_else(|e| panic!("{}", e.render()));
    assert_eq!(env.system.submodels[1].kind, "viscous_friction");
    assert_eq!(env.plugins.len(), 1);
    assert!(env.system.submodels[1]
        .params
        .contains("initial_damping: 2.0"));

    // Build the loaded kind through the registry and identify it.
    let table = &env.system.submodels[1];
    let mut model = registry
        .build::<SubmodelFamily>(&table.kind, &table.params, &SubmodelArgs::default())
        .unwrap()
        .into_inner()
        .unwrap();
    assert_eq!(model.initial_parameters(), &[0.5, 2.0]);
    let args = EstimatorArgs {
        parameters: 2,
        rate_hz: 1000.0,
    };
    let mut est = registry
        .build::<EstimatorFamily>("rls", &env.system.estimator.params, &args)
        .unwrap()
        .into_inner()
        .unwrap();
    let (m, b) = (0.35, 1.5);
    let mut rows = [Regression::default(); 2];
    for k in 0..6000 {
        let t = k as f64 * 1e-3;
        let (v, a) = ((7.0 * t).sin() * 0.3, (7.0 * t).cos() * 2.1);
        let sample = RemoteSample {
            t,
            velocity: Vec3::new(v, 0.0, 0.0),
            acceleration: Vec3::new(a, 0.0, 0.0),
            wrench: Wrench {
                force: Vec3::new(m * a + b * v + 0.7 * a, 0.0, 0.0),
                torque: Vec3::zeros(),
            },
            ..Default::default()
        };
        model.regress(&sample, &Placement::FREE, &mut rows);
        est.update(&rows[0].phi[..2], rows[0].y);
    }
    let theta = est.theta();
    assert!(
        (theta[0] - m).abs() < 1e-6 && (theta[1] - b).abs() < 1e-6,
        "{theta:?}"
    );
    let motion = MasterMotion {
        velocity: Vec3::new(0.2, 0.0, 0.0),
        ..Default::default()
    };
    let w = model.render(&motion, &Placement::FREE, theta);
    assert!((w.force.x - b * 0.2).abs() < 1e-5);

    // The resolved environment prints and loads back to the same value.
    let printed = built().dir.join("uses_plugin_resolved.ron");
    std::fs::write(&printed, env.to_ron()).unwrap();
    let again = config::load(&printed, &mut registry).unwrap_or_else(|e| panic!("{}", e.render()));
    assert_eq!(again, env);
}

fn redact(text: &str) -> String {
    let canonical = built().dir.canonicalize().unwrap();
    text.replace(&canonical.display().to_string(), "[PLUGINS]")
        .replace(&built().dir.display().to_string(), "[PLUGINS]")
        .replace(env!("CARGO_MANIFEST_DIR"), "[ROOT]")
        .replace(mmt_framework::RUSTC_VERSION, "[RUSTC]")
        .replace(mmt_framework::FRAMEWORK_VERSION, "[FRAMEWORK]")
        .replace(mmt_framework::SOURCE_FINGERPRINT, "[SOURCE]")
}

#[test]
fn a_mismatched_declaration_is_refused_naming_the_file_and_both_versions() {
    let env_path = environment("mismatch.ron", &["mismatch/libmmt_example_viscous.so"]);
    let mut registry = mmt_all::registry().unwrap();
    let err = config::load(&env_path, &mut registry).unwrap_err();
    let message = err.message.clone();
    assert!(
        message.contains("mismatch/libmmt_example_viscous.so"),
        "{message}"
    );
    assert!(message.contains("0.0.0-mismatch"), "{message}");
    assert!(
        message.contains(mmt_framework::FRAMEWORK_VERSION),
        "{message}"
    );
    assert!(message.contains(&format!(
        "plugin ABI {}",
        mmt_framework::registry::PLUGIN_ABI_VERSION + 100
    )));
    assert_eq!(err.field.as_deref(), Some("plugins[0]"));
    assert!(
        registry.get::<SubmodelFamily>("viscous_friction").is_none(),
        "nothing registered"
    );
    // Wide enough that line wrapping does not depend on where the checkout is.
    insta::assert_snapshot!(redact(&err.render_with_width(1000)));
}

#[test]
fn a_kind_registered_twice_names_both_sources() {
    let env_path = environment(
        "twice.ron",
        &[
            "good/libmmt_example_viscous.so",
            "copy/libmmt_example_viscous.so",
        ],
    );
    let mut registry = mmt_all::registry().unwrap();
    let err = config::load(&env_path, &mut registry).unwrap_err();
    let message = redact(&err.message);
    assert!(
        message.contains("submodel kind `viscous_friction` is registered twice"),
        "{message}"
    );
    assert!(
        message.contains("[PLUGINS]/good/libmmt_example_viscous.so"),
        "{message}"
    );
    assert!(
        message.contains("[PLUGINS]/copy/libmmt_example_viscous.so"),
        "{message}"
    );
}

#[test]
fn a_plugin_that_panics_while_loading_is_refused_and_the_host_goes_on() {
    let mut registry = mmt_all::registry().unwrap();
    let err = registry
        .load_library(&built().dir.join("panics").join(LIB))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(
            "failed to register: it panicked: the example plugin was built to panic while loading"
        ),
        "{err}"
    );
    assert!(registry.get::<SubmodelFamily>("viscous_friction").is_none());
    assert!(registry.get::<SubmodelFamily>("inertial").is_some());
}

#[test]
fn files_that_are_not_mmt_plugins_are_refused() {
    let mut registry = mmt_all::registry().unwrap();
    let err = registry
        .load_library(&built().dir.join("not_a_library.so"))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("cannot load plugin library"), "{err}");
    let err = registry
        .load_library(&built().dir.join("missing.so"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("does not exist"), "{err}");
    // A real shared library that declares nothing.
    let libm = [
        "/lib/x86_64-linux-gnu/libm.so.6",
        "/usr/lib/x86_64-linux-gnu/libm.so.6",
        "/lib64/libm.so.6",
    ]
    .into_iter()
    .map(PathBuf::from)
    .find(|p| p.exists());
    if let Some(libm) = libm {
        let err = registry.load_library(&libm).unwrap_err().to_string();
        assert!(
            err.contains("is not an mmt plugin: it exports no MMT_PLUGIN_DECLARATION")
                && err.contains("`mmt_framework::declare_plugin!();`"),
            "{err}"
        );
    }
}

#[test]
fn mmt_plugins_lists_a_loaded_kind() {
    let lib = built().dir.join("good").join(LIB);
    let out = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .args(["plugins", "--load"])
        .arg(&lib)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains(
            "viscous_friction (mmt-example-viscous, loaded from libmmt_example_viscous.so)"
        ),
        "{text}"
    );
    assert!(text.contains("initial_damping        = 1.0"), "{text}");
    let out = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .args(["plugins", "--json", "--load"])
        .arg(&lib)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // The JSON form names the library it came from, as an absolute path.
    let library = lib.canonicalize().unwrap().display().to_string();
    assert!(
        text.contains(&format!("\"library\": {library:?}")),
        "{text}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .args(["plugins", "--load"])
        .arg(built().dir.join("mismatch").join(LIB))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("0.0.0-mismatch"));
}

/// Containment: the plugin's submodel panics in its 100th
/// regression, inside the shared object. The run must end in the safe state
/// with an error naming the plugin, and the log must be complete and readable.
#[test]
fn a_plugin_that_panics_on_its_100th_tick_stops_the_run_in_the_safe_state() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = format!(
        r#"Environment(
    include: [
        "{root}/environments/thesis/lab.ron",
        "{root}/environments/scenarios/touch_table.ron",
        "{root}/environments/rigs/sim.ron",
    ],
    plugins: ["panics_on_tick/{LIB}"],
    system: (
        submodels: [
            (id: "free", kind: "inertial"),
            (id: "table", kind: "viscous_friction"),
            (id: "cavity", kind: "cavity_friction"),
        ],
        estimator: (kind: "rls"),
        gating: All,
        policy: (kind: "ree_selector"),
    ),
)
"#
    );
    let env = built().dir.join("panics_on_tick.ron");
    std::fs::write(&env, text).unwrap();
    let out_dir = built().dir.join("panics_on_tick_run");
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("run")
        .arg(&env)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let lib = built()
        .dir
        .join("panics_on_tick")
        .join(LIB)
        .canonicalize()
        .unwrap();
    let expected = format!(
        "error: panics_on_tick stopped: submodel `table` (kind `viscous_friction`, crate `mmt-example-viscous` in shared object {}) on the remote site panicked in tick 100 (t = 0.099 s): the example plugin was built to panic on its 100th tick\nsafe state: zero force on the master; robot holding at (",
        lib.display()
    );
    assert!(stderr.contains(&expected), "{stderr}");
    assert!(stderr.contains("the log up to that tick is"), "{stderr}");

    // The log is a finished MCAP file (summary and all) holding every tick
    // up to and including the failing one, and the reason it ended.
    let bytes = std::fs::read(out_dir.join("log.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    assert!(summary.stats.is_some());
    let mut per_topic = std::collections::BTreeMap::<String, usize>::new();
    let mut stop = None;
    let mut last_device = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let value: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
        match m.channel.topic.as_str() {
            "/stop" => stop = Some(value),
            "/force/device" => last_device = Some(value),
            _ => {}
        }
    }
    assert_eq!(per_topic["/master"], 100, "{per_topic:?}");
    let stop = stop.expect("a /stop message");
    assert_eq!(stop["tick"], 100);
    assert_eq!(stop["cause"], "panicked");
    assert_eq!(stop["master_zeroed"], true);
    assert!(stop["plugin"]
        .as_str()
        .unwrap()
        .contains("viscous_friction"));
    assert_eq!(stop["robot_held"].as_array().map(Vec::len), Some(3));
    // The failing tick's rendering was the free-space model's: finite.
    let force = last_device.unwrap()["force"].clone();
    assert!(force
        .as_array()
        .unwrap()
        .iter()
        .all(|f| f.as_f64().unwrap().is_finite()));
    // The report of the run so far was written too.
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["ticks"], 100);
}
