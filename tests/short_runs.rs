//! A short deterministic scenario (free space onto the table and off again)
//! through both systems: the switch timeline and the report tables are
//! snapshots, so any change in physics, estimation, detection or switching
//! shows up for review.

use mmt_framework::config;
use mmt_framework::report::{report, to_markdown};
use mmt_framework::runtime::build;
use std::path::Path;

fn short_report(system: &str) -> String {
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("tests/environments/short_{system}.ron"));
    let env = config::load(&path, &mut registry).unwrap_or_else(|e| panic!("{}", e.render()));
    let mut run = build(&env, &registry).unwrap();
    let mut records = Vec::with_capacity(20_000);
    while !run.finished() && records.len() < 20_000 {
        records.push(run.step().unwrap());
    }
    assert!(run.finished());
    let names = mmt_framework::runtime::report_names(&env, &registry).unwrap();
    let r = report(
        &format!("short_{system}"),
        &names,
        |z, o| env.true_submodel(z, o),
        &records,
    );
    assert_eq!(r.zones.len(), 3, "free, table, free");
    to_markdown(&r)
}

#[test]
fn short_scenario_proactive() {
    let md = short_report("proactive");
    assert!(md.contains("recall -> free"));
    insta::assert_snapshot!(md);
}

#[test]
fn short_scenario_reactive() {
    insta::assert_snapshot!(short_report("reactive"));
}
