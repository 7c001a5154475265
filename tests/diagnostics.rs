//! The corpus of malformed environment files under `tests/malformed/`: each
//! must fail with a located diagnostic (file, line, column, and the field
//! path where there is one), snapshotted as rendered, without colour.

use mmt_framework::config::{self, ConfigError};
use std::path::Path;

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
        ("negative_rate", "run.rate_hz", "(0, inf)"),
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
