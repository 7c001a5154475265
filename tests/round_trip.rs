//! Every shipped environment that loads prints back as RON that loads to
//! the same resolved environment; include-only fragments are skipped. The
//! shared object an environment loads is built first.

use mmt_framework::config;
use std::path::Path;

mod common;

#[test]
fn shipped_environments_print_back_to_the_same_value() {
    // proactive-stiction.ron loads this example plugin by path.
    common::build_stribeck_plugin();
    let mut registry = mmt_all::registry().unwrap();
    let mut complete = 0;
    insta::glob!("../environments", "**/*.ron", |path| {
        let env = match config::load(path, &mut registry) {
            Ok(env) => env,
            // A fragment meant to be included (a world, a system, a rig).
            Err(e)
                if e.message.contains("has no `system` section")
                    || e.message.contains("has no `world` section") =>
            {
                return
            }
            Err(e) => panic!("{}", e.render()),
        };
        let printed = env.to_ron();
        // Loaded from the same folder, so relative plugin paths still resolve.
        let again = config::load_str(path, &printed, &mut registry)
            .unwrap_or_else(|e| panic!("{}\n{printed}", e.render()));
        assert_eq!(again, env, "{}", path.display());
        complete += 1;
    });
    assert!(complete >= 2, "reactive and proactive");
    assert!(Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments/thesis/reactive.ron")
        .exists());
}

#[test]
fn included_sections_are_replaced_by_the_including_file() {
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("environments/thesis/reactive.ron");
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "Environment(include:",
        "Environment(run: (rate_hz: 500, seed: 9), include:",
    );
    assert!(text.contains("rate_hz: 500"));
    let env = config::load_str(&path, &text, &mut registry).unwrap();
    assert_eq!(env.run.rate_hz, 500.0);
    assert_eq!(env.run.seed, 9);
    // The world still comes from lab.ron.
    assert_eq!(env.world.objects.len(), 2);
    assert_eq!(env.world.grasped.mass, 0.35);
}
