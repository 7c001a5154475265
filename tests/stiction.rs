//! The example shared-object plugin `stribeck_friction`
//! (plugins/examples/stribeck) end to end: the test builds it with cargo
//! where `environments/thesis/proactive-stiction.ron` expects it, loads it
//! through that file, runs the thesis protocol through it with the test kit
//! and compares with the built-in planar friction of `proactive.ron`.

use mmt_testkit::{Summary, Trial};
use std::path::Path;

mod common;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn surface(s: &Summary) -> [f64; 3] {
    let z = s.zones_of("Surface").next().expect("a surface zone");
    z.nrmse_percent.map(|n| n.expect("an NRMSE"))
}

#[test]
fn the_stiction_plugin_loads_through_its_environment_and_lowers_the_planar_nrmse() {
    let lib = common::build_stribeck_plugin();
    let mut registry = mmt_all::registry().unwrap();
    let stiction = Trial::new(root().join("environments/thesis/proactive-stiction.ron"))
        .run(&mut registry)
        .unwrap();
    let table = stiction.plugins.iter().find(|p| p.id == "table").unwrap();
    assert_eq!(table.kind, "stribeck_friction");
    assert_eq!(
        table.source,
        format!(
            "crate `mmt-example-stribeck` in shared object {}",
            lib.canonicalize().unwrap().display()
        )
    );
    assert!(stiction.stop.is_none(), "{:?}", stiction.stop);

    let mut registry = mmt_all::registry().unwrap();
    let planar = Trial::new(root().join("environments/thesis/proactive.ron"))
        .run(&mut registry)
        .unwrap();
    // Same detections, updates and recalls: only the table's model differs.
    let timeline = |s: &Summary| -> Vec<(String, String)> {
        s.switches
            .iter()
            .map(|w| (w.mode.clone(), w.submodel.clone()))
            .collect()
    };
    assert_eq!(timeline(&stiction), timeline(&planar));
    // The stick phase is what the built-in model misses along the slide (x);
    // across it (y) and normal to the table (z) both render the same.
    let (with, without) = (surface(&stiction), surface(&planar));
    // With eq. 5.5's K = 400 N/m in both (seed 1): 26.7 % against 31.5 %.
    assert!(with[0] < without[0] - 3.0, "x: {with:?} vs {without:?}");
    assert!(
        (with[1] - without[1]).abs() < 0.5,
        "y: {with:?} vs {without:?}"
    );
    assert!(
        (with[2] - without[2]).abs() < 0.5,
        "z: {with:?} vs {without:?}"
    );
    mmt_testkit::assert_summary!(stiction);
}
