//! The corpus of malformed environment files under `tests/malformed/`: each
//! must fail with a located diagnostic (file, line, column, and the field
//! path where there is one), snapshotted as rendered, without colour.

use mmt_framework::config::{self, ConfigError};
use std::path::Path;
use std::process::Command;

fn load_relative(path: &Path) -> Result<config::Environment, ConfigError> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let relative = path.strip_prefix(root).unwrap_or(path);
    let mut registry = mmt_all::registry().unwrap();
    config::load(relative, &mut registry)
}

#[test]
fn every_malformed_file_gets_a_located_diagnostic() {
    let mut count = 0;
    insta::glob!("malformed/*.ron", |path| {
        count += 1;
        let err = load_relative(path).expect_err("a malformed file must not load");
        let file = err.file.as_ref().expect("the diagnostic names a file");
        assert!(file.starts_with("tests/malformed"), "{}", file.display());
        assert!(
            err.position.is_some(),
            "no line and column: {}",
            err.summary()
        );
        insta::assert_snapshot!(err.render());
    });
    assert!(count >= 20, "the corpus has {count} files");
}

#[test]
fn out_of_range_values_state_the_allowed_range_and_field_path() {
    let cases = [
        (
            "lambda_above_one",
            "system.estimator.params.lambda",
            "(0, 1]",
        ),
        ("lambda_zero", "system.estimator.params.lambda", "(0, 1]"),
        (
            "negative_initial_mass",
            "system.submodels[0].params.initial_mass",
            "[0, inf)",
        ),
        ("negative_grasped_mass", "world.grasped.mass", "(0, inf)"),
        ("zero_ree_window", "run.ree_window", "1 or more"),
        ("negative_rate", "run.rate_hz", "[10, 10000] Hz"),
        // Accepted before, and then aborted, hung or ran nonsense.
        ("huge_ree_window", "run.ree_window", "at most 1000000"),
        ("rate_too_high", "run.rate_hz", "[10, 10000] Hz"),
        ("rate_too_low", "run.rate_hz", "[10, 10000] Hz"),
        ("huge_scaling", "run.scaling", "(0, 100]"),
        (
            "rub_cycles_max",
            "scenario.steps[1].Rub.cycles",
            "1 to 10000",
        ),
        (
            "hold_forever",
            "scenario.steps[0].Hold.duration",
            "[0, 3600] s",
        ),
        ("zero_speed", "scenario.steps[0].MoveTo.speed", "(0, 2] m/s"),
        (
            "huge_hand_stiffness",
            "scenario.operator.hand_stiffness",
            "(0, 1e5] N/m",
        ),
        (
            "nan_target",
            "scenario.steps[0].MoveTo.target",
            "every component must be finite",
        ),
        (
            "huge_press",
            "scenario.steps[0].PressDown.force",
            "[0, 100] N",
        ),
    ];
    for (file, field, range) in cases {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/malformed/{file}.ron"));
        let err = load_relative(&path).unwrap_err();
        assert_eq!(
            err.field.as_deref(),
            Some(field),
            "{file}: {}",
            err.summary()
        );
        assert!(err.message.contains(range), "{file}: {}", err.message);
    }
}

#[test]
fn an_unknown_kind_lists_the_registered_kinds_and_suggests_the_nearest() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/malformed/unknown_submodel_kind.ron");
    let err = load_relative(&path).unwrap_err();
    let help = err.help.clone().unwrap();
    assert!(
        help.contains("cavity_friction, inertial, planar_friction"),
        "{help}"
    );
    assert!(help.contains("did you mean `planar_friction`?"), "{help}");
    assert_eq!(err.position, Some((6, 33)));
}

/// A folder of its own under the test's temporary directory.
fn scratch(name: &str) -> std::path::PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("diagnostics")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn load_at(path: &Path) -> Result<config::Environment, ConfigError> {
    let mut registry = mmt_all::registry().unwrap();
    config::load(path, &mut registry)
}

#[test]
fn includes_nest_at_most_32_deep_and_only_regular_files_of_bounded_size_are_read() {
    // A chain of 40 includes (2 200 overflowed the stack).
    let d = scratch("deep");
    for i in 0..40 {
        std::fs::write(
            d.join(format!("{i}.ron")),
            format!("Environment(include: [\"{}.ron\"])", i + 1),
        )
        .unwrap();
    }
    std::fs::write(d.join("40.ron"), "Environment()").unwrap();
    let err = load_at(&d.join("0.ron")).unwrap_err();
    assert!(
        err.message.contains("nest more than 32 deep"),
        "{}",
        err.summary()
    );
    assert_eq!(err.field.as_deref(), Some("include"));

    // A device and a directory are not environment files (a FIFO blocked
    // the loader, /dev/zero was read without end).
    let d = scratch("special");
    for (name, target) in [("zero", "/dev/zero"), ("folder", d.to_str().unwrap())] {
        let file = d.join(format!("{name}.ron"));
        std::fs::write(&file, format!("Environment(include: [\"{target}\"])")).unwrap();
        let err = load_at(&file).unwrap_err();
        assert!(
            err.message.contains("not a regular file"),
            "{name}: {}",
            err.summary()
        );
        assert!(err.position.is_some(), "{name}: located at the include");
    }
    if Command::new("mkfifo")
        .arg(d.join("pipe"))
        .status()
        .is_ok_and(|s| s.success())
    {
        let file = d.join("fifo.ron");
        std::fs::write(&file, "Environment(include: [\"pipe\"])").unwrap();
        let err = load_at(&file).unwrap_err();
        assert!(
            err.message.contains("not a regular file"),
            "{}",
            err.summary()
        );
    }
    // Larger than 4 MiB.
    let big = d.join("big.ron");
    std::fs::write(&big, vec![b' '; (4 << 20) + 1]).unwrap();
    let err = load_at(&big).unwrap_err();
    assert!(
        err.message.contains("larger than 4 MiB"),
        "{}",
        err.summary()
    );
}

#[test]
fn a_leading_byte_order_mark_is_accepted() {
    // It read as "Expected opening `(`".
    let d = scratch("bom");
    let env = Path::new(env!("CARGO_MANIFEST_DIR")).join("environments/thesis/proactive.ron");
    let file = d.join("bom.ron");
    let text = format!(
        "\u{feff}Environment(include: [{:?}])",
        env.display().to_string()
    );
    std::fs::write(&file, text).unwrap();
    load_at(&file).unwrap_or_else(|e| panic!("{}", e.render()));
}

#[test]
fn an_integer_in_any_ron_notation_is_a_number_and_a_bom_is_accepted() {
    // `0x3E8` was read as 0 and refused as out of range.
    let d = scratch("notation");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = format!(
        "\u{feff}Environment(include: [\"{}\"], run: (rate_hz: 0x3E8, ree_window: 0b1100100))",
        root.join("environments/thesis/reactive.ron").display()
    );
    std::fs::write(d.join("hex.ron"), text).unwrap();
    let env = load_at(&d.join("hex.ron")).unwrap();
    assert_eq!(env.run.rate_hz, 1000.0);
    assert_eq!(env.run.ree_window, 100);
}

#[test]
fn a_start_resting_on_a_surface_or_in_a_pocket_is_not_inside_an_object() {
    let d = scratch("resting");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, start) in [
        // On the thesis table (top at z = 0): the cube's centre 40 mm up.
        ("table", "(0.45, 0.0, 0.04)"),
        // On the pocket's floor (the block's top 0.10, 30 mm deep).
        ("pocket", "(0.55, 0.20, 0.11)"),
    ] {
        let text = format!(
            "Environment(include: [\"{}\"], scenario: (start: {start}, steps: [Hold(duration: 0.5)]))",
            root.join("environments/thesis/reactive.ron").display()
        );
        let path = d.join(format!("{name}.ron"));
        std::fs::write(&path, text).unwrap();
        assert!(
            load_at(&path).is_ok(),
            "{name}: {}",
            load_at(&path).unwrap_err().summary()
        );
    }
}
