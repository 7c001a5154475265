//! The `mmt` binary: `plugins` and `check`, their output and exit codes.

use std::process::Output;

mod common;
use common::mmt;

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

/// Catches a built-in kind silently dropped by the linker, or a changed
/// parameter, unit or default.
#[test]
fn plugins_lists_every_builtin_kind_with_parameters_and_defaults() {
    let out = mmt(&["plugins"]);
    assert!(out.status.success(), "{}", stderr(&out));
    insta::assert_snapshot!(stdout(&out));
}

/// The JSON form holds what the listing does: the same kinds, each
/// parameter with its unit, range, default and doc.
#[test]
fn plugins_json_describes_every_listed_kind_and_parameter() {
    let listing = stdout(&mmt(&["plugins"]));
    let out = mmt(&["plugins", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("valid JSON");
    assert_eq!(doc["schema"], "mmt-plugins/1");
    let kinds = doc["kinds"].as_array().unwrap();
    // Every `  kind (source)` line of the listing is one entry, in order.
    let listed: Vec<&str> = listing
        .lines()
        .filter(|l| l.starts_with("  ") && !l.starts_with("   ") && l.contains(" ("))
        .map(|l| l.trim().split(' ').next().unwrap())
        .collect();
    let described: Vec<&str> = kinds.iter().map(|k| k["kind"].as_str().unwrap()).collect();
    assert_eq!(described, listed);
    let rls = kinds
        .iter()
        .find(|k| k["family"] == "estimator" && k["kind"] == "rls")
        .unwrap();
    assert!(
        rls["library"].is_null() && rls["origin"] == "mmt-estimators",
        "{rls}"
    );
    let lambda = &rls["params"][0];
    assert_eq!(lambda["name"], "lambda");
    assert_eq!(lambda["unit"], "-");
    assert_eq!(lambda["range"], "(0, 1]");
    assert_eq!(lambda["default"], "0.999");
    assert!(lambda["doc"].as_str().unwrap().contains("λ"), "{lambda}");
    // As many parameter lines in the listing as parameters described.
    let params: usize = kinds
        .iter()
        .map(|k| k["params"].as_array().unwrap().len())
        .sum();
    let lines = listing
        .lines()
        .filter(|l| l.starts_with("    ") && l.split_whitespace().nth(1) == Some("="))
        .count();
    assert_eq!(params, lines);
}

#[test]
fn check_prints_the_resolved_thesis_environment() {
    let out = mmt(&["check", "environments/thesis/reactive.ron"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for kind in ["inertial", "planar_friction", "cavity_friction", "rls"] {
        assert!(
            text.contains(&format!("kind: \"{kind}\"")),
            "{kind} missing"
        );
    }
    insta::assert_snapshot!(text);
}

/// `--explain` says which file each value came from, after a resolved
/// environment that still loads (the explanation is RON comments).
#[test]
fn check_explain_names_the_file_of_each_value_and_stays_loadable() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("check-explain");
    std::fs::create_dir_all(&dir).unwrap();
    let heavier = dir.join("heavier.ron");
    let proactive = std::fs::canonicalize("environments/thesis/proactive.ron").unwrap();
    std::fs::write(
        &heavier,
        format!(
            "Environment(include: [{:?}], world: (grasped: (mass: 0.5)))",
            proactive.display().to_string()
        ),
    )
    .unwrap();
    let out = mmt(&["check", heavier.to_str().unwrap(), "--explain"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let line = |field: &str| {
        text.lines()
            .find(|l| l.starts_with("//") && l.split_whitespace().nth(1) == Some(field))
            .unwrap_or_else(|| panic!("no {field} in {text}"))
            .to_string()
    };
    assert!(line("world.grasped.mass").ends_with("heavier.ron"));
    assert!(line("world.objects").ends_with("lab.ron"));
    assert!(line("system.policy.kind").ends_with("proactive.ron"));
    assert!(text.contains("mass: 0.5"));
    let resolved = dir.join("resolved.ron");
    std::fs::write(&resolved, &text).unwrap();
    let again = mmt(&["check", resolved.to_str().unwrap()]);
    assert!(again.status.success(), "{}", stderr(&again));
}

#[test]
fn invalid_input_exits_2_with_a_located_diagnostic() {
    let out = mmt(&["check", "tests/malformed/lambda_above_one.ron"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("tests/malformed/lambda_above_one.ron:5:51"),
        "{err}"
    );
    assert!(err.contains("system.estimator.params.lambda"), "{err}");

    let out = mmt(&["check", "environments/no_such_file.ron"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("cannot read environment file"),
        "{}",
        stderr(&out)
    );
}

/// Completion scripts name every subcommand; an unknown shell is a usage
/// error.
#[test]
fn completions_cover_every_subcommand() {
    for shell in ["bash", "zsh", "fish"] {
        let out = mmt(&["completions", shell]);
        assert!(out.status.success(), "{}", stderr(&out));
        let script = stdout(&out);
        for sub in ["check", "run", "compare", "sweep", "export", "new-plugin"] {
            assert!(script.contains(sub), "{shell}: no {sub}");
        }
    }
    assert_eq!(mmt(&["completions", "tcsh"]).status.code(), Some(2));
}

#[test]
fn usage_errors_are_reported_by_clap() {
    let out = mmt(&["frobnicate"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("unrecognized subcommand"));
}

#[test]
fn check_prints_the_resolved_proactive_environment() {
    let out = mmt(&["check", "environments/thesis/proactive.ron"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("gating: Detected"));
    assert!(text.contains("kind: \"model_manager\""));
    insta::assert_snapshot!(text);
}

#[test]
fn run_writes_both_reports_for_the_proactive_system() {
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("run-proactive");
    let _ = std::fs::remove_dir_all(&out);
    let o = mmt(&[
        "run",
        "environments/thesis/proactive.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Convergence time C_t"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let zones = json["zones"].as_array().unwrap();
    let names: Vec<&str> = zones.iter().map(|z| z["zone"].as_str().unwrap()).collect();
    assert_eq!(names, ["Free", "Surface", "Free", "Cavity", "Free"]);
    // The log: every channel is present and every switch of the report is in it.
    let bytes = std::fs::read(out.join("log.mcap")).unwrap();
    let mut per_topic = std::collections::BTreeMap::<String, usize>::new();
    let mut slaves = std::collections::BTreeMap::new();
    let mut firsts = std::collections::BTreeMap::new();
    let mut world = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let message: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        let schema: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        if !per_topic.contains_key(&m.channel.topic) {
            assert_conforms(&m.channel.topic, &message, &schema, &schema);
            firsts.insert(m.channel.topic.clone(), message.clone());
        }
        *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
        // The 3D view's object frame is where the robot holds the object.
        match m.channel.topic.as_str() {
            "/slave" => {
                slaves.insert(m.log_time, message["position"].clone());
            }
            "/foxglove/tf" => {
                let object = &message["transforms"][0];
                assert_eq!(object["child_frame_id"], "object");
                let p = &object["translation"];
                assert_eq!(
                    serde_json::json!([p["x"], p["y"], p["z"]]),
                    slaves[&m.log_time]
                );
            }
            "/foxglove/scene" if world.is_none() => world = Some(message),
            _ => {}
        }
    }
    assert_layout_reads(&firsts);
    // The first scene draws every object of the lab, with its id.
    let world = world.unwrap();
    let ids: Vec<&str> = world["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect();
    assert_eq!(
        ids,
        [
            "world/table",
            "world/cavity_block",
            "grasped",
            "proxy",
            "forces"
        ]
    );
    for topic in [
        "/master",
        "/slave",
        "/force/measured",
        "/force/rendered",
        "/force/device",
        "/estimates",
        "/detections",
        "/switches",
        "/truth",
        "/foxglove/tf",
        "/foxglove/scene",
    ] {
        assert!(
            per_topic.get(topic).is_some_and(|n| *n > 0),
            "{topic} missing: {per_topic:?}"
        );
    }
    let ticks = json["ticks"].as_u64().unwrap() as usize;
    assert_eq!(per_topic["/master"], ticks);
    // The 3D view at 50 Hz of run time, one transform message per frame.
    let frames = (json["duration"].as_f64().unwrap() * 50.0).round() as usize;
    assert!(
        per_topic["/foxglove/scene"].abs_diff(frames) <= 1,
        "{} scene messages for {frames} frames",
        per_topic["/foxglove/scene"]
    );
    assert_eq!(per_topic["/foxglove/tf"], per_topic["/foxglove/scene"]);
    assert_eq!(
        per_topic["/switches"], 8,
        "detection, update x3 and two recalls"
    );
    // The log and the report say what produced them: the same
    // provenance in both, and every environment file attached, as read.
    let provenance = &json["provenance"];
    assert_eq!(provenance["seed"], 1);
    assert_eq!(provenance["mmt_version"], env!("CARGO_PKG_VERSION"));
    assert!(!provenance["git_commit"].as_str().unwrap().is_empty());
    let plugins = provenance["plugins"].as_array().unwrap();
    assert!(plugins
        .iter()
        .any(|p| p["kind"] == "model_manager" && p["family"] == "policy"));
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let metadata: Vec<_> = summary
        .metadata_indexes
        .iter()
        .map(|i| mcap::read::metadata(&bytes, i).unwrap())
        .collect();
    let mmt = metadata.iter().find(|m| m.name == "mmt").unwrap();
    assert_eq!(mmt.metadata["seed"], "1");
    assert_eq!(mmt.metadata["git_commit"], provenance["git_commit"]);
    let logged: serde_json::Value = serde_json::from_str(&mmt.metadata["plugins"]).unwrap();
    assert_eq!(&logged, &provenance["plugins"]);
    let environment = metadata.iter().find(|m| m.name == "environment").unwrap();
    assert!(environment.metadata["resolved"].contains("kind: \"model_manager\""));
    let attached: Vec<_> = summary
        .attachment_indexes
        .iter()
        .map(|i| mcap::read::attachment(&bytes, i).unwrap())
        .collect();
    let protocol = attached
        .iter()
        .find(|a| a.name.ends_with("protocol.ron"))
        .expect("the protocol is attached");
    assert_eq!(
        protocol.data.as_ref(),
        std::fs::read("environments/thesis/protocol.ron").unwrap()
    );
    assert_eq!(
        attached.len(),
        provenance["files"].as_array().unwrap().len()
    );
    // In virtual time, log_time is the run's time from 0.
    let first = mcap::MessageStream::new(&bytes)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    assert!(first.log_time < 1_000_000_000, "{}", first.log_time);
    // The figures, as PNG and SVG.
    for stem in ["timeline", "parameters", "forces"] {
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert!(
            png.starts_with(b"\x89PNG") && png.len() > 10_000,
            "{stem}.png"
        );
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("time (s)"),
            "{stem}.svg"
        );
        // A bar per run of one submodel, not a dot per tick (the timeline
        // was 15 000 circles, 1.4 MB).
        assert!(svg.matches("<circle").count() < 100, "{stem}.svg");
    }
    // Re-entered zones are recalled: no estimation wait.
    for z in zones.iter().filter(|z| z["revisit"].as_bool().unwrap()) {
        assert_eq!(z["convergence_from_entry"].as_f64(), Some(0.0));
    }
}

#[test]
fn a_learned_map_run_writes_its_map_as_a_world_that_loads_and_draws_it() {
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("run-learned-map");
    let _ = std::fs::remove_dir_all(&out);
    let o = mmt(&[
        "run",
        "tests/environments/short_learned_map.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let objects = json["map"]["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 1, "{objects:?}");
    assert_eq!(objects[0]["truth"], "table");
    assert!(objects[0]["position_error"].as_f64().unwrap() < 0.002);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Map learned from touch"), "{md}");
    for figure in ["learned-map.png", "learned-map.svg"] {
        assert!(
            std::fs::metadata(out.join(figure)).unwrap().len() > 1000,
            "{figure}"
        );
    }
    // The fragment is a world a user can put in an environment file.
    let fragment = std::fs::read_to_string(out.join("learned-map.ron")).unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let reuse = out.join("reuse.ron");
    std::fs::write(
        &reuse,
        format!(
            "Environment(include: [\"{root}/environments/scenarios/touch_table.ron\", \"{root}/environments/rigs/sim.ron\", \"{root}/environments/improved/system.ron\"],\n{fragment})\n"
        ),
    )
    .unwrap();
    let o = mmt(&["check", reuse.to_str().unwrap()]);
    assert!(o.status.success(), "{}\n{fragment}", stderr(&o));
    assert!(stdout(&o).contains("learned_0"), "{}", stdout(&o));
}

#[test]
fn run_reports_an_invalid_environment_with_exit_2() {
    let o = mmt(&["run", "environments/thesis/lab.ron"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no `system` section"), "{}", stderr(&o));
}

#[test]
fn run_refuses_a_policy_whose_detectors_the_system_lacks() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-detectors");
    std::fs::create_dir_all(&dir).unwrap();
    let thesis = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("environments/thesis");
    let env = dir.join("manager.ron");
    std::fs::write(
        &env,
        format!(
            r#"Environment(
    include: ["{0}/lab.ron", "{0}/protocol.ron", "{0}/../rigs/sim.ron"],
    system: (
        submodels: [(id: "free", kind: "inertial"), (id: "table", kind: "planar_friction"), (id: "cavity", kind: "cavity_friction")],
        estimator: (kind: "rls"),
        policy: (kind: "model_manager"),
    ),
)"#,
            thesis.display()
        ),
    )
    .unwrap();
    let o = mmt(&[
        "run",
        env.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("policy model_manager: the model manager needs a local and a remote transition detector"), "{err}");
}

#[test]
fn compare_writes_a_side_by_side_report_of_the_two_systems() {
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare");
    let _ = std::fs::remove_dir_all(&out);
    let o = mmt(&[
        "compare",
        "tests/environments/short_reactive.ron",
        "tests/environments/short_proactive.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(
        md.contains("| short_reactive |") && md.contains("| short_proactive |"),
        "{md}"
    );
    assert!(md.contains("| Surface (table) |"), "{md}");
    for name in ["short_reactive", "short_proactive"] {
        assert!(out.join(name).join("report.json").is_file());
    }
    // The first-contact figure: a panel per system, at its first contact.
    let svg = std::fs::read_to_string(out.join("first-contact.svg")).unwrap();
    for name in ["short_reactive", "short_proactive"] {
        assert!(svg.contains(&format!("{name}: first contact")), "{name}");
    }
    assert!(svg.contains("rendered (local model)") && svg.contains("measured (F/T)"));
    assert!(
        std::fs::metadata(out.join("first-contact.png"))
            .unwrap()
            .len()
            > 10_000
    );
    let one = mmt(&["compare", "tests/environments/short_reactive.ron"]);
    assert_eq!(one.status.code(), Some(2));
}

#[test]
fn check_refuses_a_scripted_operator_with_no_scenario_to_play() {
    // The simulated rig without a scenario: a run would hold still for
    // the default --max-seconds and exit 0, having done nothing.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-no-scenario");
    std::fs::create_dir_all(&dir).unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let idle = dir.join("idle.ron");
    let parts = ["thesis/lab", "rigs/sim", "systems/proactive"];
    let includes: Vec<String> = parts
        .iter()
        .map(|p| format!("\"{root}/environments/{p}.ron\""))
        .collect();
    std::fs::write(
        &idle,
        format!("Environment(include: [{}])", includes.join(", ")),
    )
    .unwrap();
    let out = mmt(&["check", idle.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stdout(&out));
    let err = stderr(&out);
    assert!(
        err.contains("scenario: the haptic driver `sim_omega6` is a scripted operator"),
        "{err}"
    );
    // With the thesis protocol it is the thesis experiment, and passes.
    let played = dir.join("played.ron");
    let with_protocol = format!(
        "{}, \"{root}/environments/thesis/protocol.ron\"",
        includes.join(", ")
    );
    std::fs::write(&played, format!("Environment(include: [{with_protocol}])")).unwrap();
    let out = mmt(&["check", played.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn check_finds_what_a_run_would_meet_before_its_first_tick() {
    // A missing link key (found only by `run` before), and an environment
    // with no link section.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-preflight");
    std::fs::create_dir_all(&dir).unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let no_key = dir.join("no-key.ron");
    std::fs::write(
        &no_key,
        format!(
            "Environment(include: [\"{root}/environments/thesis/proactive.ron\"], link: (kind: \"zenoh\", params: (session: \"s\", key_file: \"{}/absent.key\")))",
            dir.display()
        ),
    )
    .unwrap();
    let out = mmt(&["check", no_key.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stdout(&out));
    let err = stderr(&out);
    assert!(err.contains("loads, but a run of it would fail"), "{err}");
    assert!(
        err.contains("link.params: cannot read the link key file"),
        "{err}"
    );
    assert!(err.contains("mmt keygen"), "{err}");

    let no_link = dir.join("no-link.ron");
    std::fs::write(
        &no_link,
        format!(
            "Environment(include: [\"{root}/environments/thesis/lab.ron\", \"{root}/environments/thesis/protocol.ron\", \"{root}/environments/systems/reactive.ron\"])"
        ),
    )
    .unwrap();
    // A surface given the cavity submodel: refused by check, and by run
    // before any driver is configured.
    let out = mmt(&[
        "check",
        "tests/environments/surface_given_the_cavity_submodel.ron",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("world.objects[0].submodel: object `table` is a Surface, but its submodel `table` (kind `cavity_friction`) does not model that shape"),
        "{err}"
    );
    let out = mmt(&[
        "run",
        "tests/environments/surface_given_the_cavity_submodel.ron",
        "--out",
        dir.join("fit").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("does not model that shape"),
        "{}",
        stderr(&out)
    );

    let out = mmt(&["check", no_link.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("rig: the environment has no rig section"),
        "{err}"
    );
    assert!(
        err.contains("link: the environment has no link section"),
        "{err}"
    );
}

/// The shipped Foxglove layout is whole (every panel it places is
/// configured) and every message path its panels plot names a topic of the
/// log and a field the topic's messages have (`/force/measured.force[2]`).
fn assert_layout_reads(firsts: &std::collections::BTreeMap<String, serde_json::Value>) {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/foxglove-layout.json"),
    )
    .unwrap();
    let layout: serde_json::Value = serde_json::from_str(&text).unwrap();
    let configs = layout["configById"].as_object().unwrap();
    fn placed(node: &serde_json::Value, out: &mut Vec<String>) {
        match node {
            serde_json::Value::String(id) => out.push(id.clone()),
            node => {
                placed(&node["first"], out);
                placed(&node["second"], out);
            }
        }
    }
    let mut panels = Vec::new();
    placed(&layout["layout"], &mut panels);
    let mut configured: Vec<&String> = configs.keys().collect();
    configured.sort();
    let mut shown: Vec<&String> = panels.iter().collect();
    shown.sort();
    assert_eq!(shown, configured, "panels placed against panels configured");
    let mut paths: Vec<String> = Vec::new();
    for config in configs.values() {
        for p in config["paths"].as_array().into_iter().flatten() {
            paths.push(p["value"].as_str().unwrap().to_string());
        }
        if let Some(t) = config["topicPath"].as_str() {
            paths.push(t.to_string());
        }
        if let Some(topics) = config["topics"].as_object() {
            paths.extend(topics.keys().cloned());
        }
    }
    assert!(paths.len() >= 10, "{paths:?}");
    for path in paths {
        let (topic, fields) = path.split_once('.').unwrap_or((&path, ""));
        let mut value = firsts
            .get(topic)
            .unwrap_or_else(|| panic!("{path}: the log has no topic {topic}"));
        for field in fields.split('.').filter(|f| !f.is_empty()) {
            let (name, index) = match field.split_once('[') {
                Some((n, i)) => (n, Some(i.trim_end_matches(']').parse::<usize>().unwrap())),
                None => (field, None),
            };
            value = &value[name];
            if let Some(i) = index {
                value = &value[i];
            }
        }
        assert!(
            !value.is_null(),
            "{path}: no such field in {}",
            firsts[topic]
        );
    }
}

/// `message` has exactly the properties `schema` requires (so `{}` is not a
/// valid message), each described, every fixed-length array as long as its
/// schema says, nested objects alike (`$ref`s resolved in `root`).
fn assert_conforms(
    topic: &str,
    message: &serde_json::Value,
    schema: &serde_json::Value,
    root: &serde_json::Value,
) {
    let schema = match schema["$ref"].as_str() {
        Some(r) => &root["$defs"][r.trim_start_matches("#/$defs/")],
        None => schema,
    };
    if let Some(props) = schema["properties"].as_object() {
        let required: Vec<&str> = schema["required"]
            .as_array()
            .unwrap_or_else(|| panic!("{topic}: no required list in {schema}"))
            .iter()
            .map(|r| r.as_str().unwrap())
            .collect();
        let mut keys: Vec<&str> = message
            .as_object()
            .unwrap()
            .keys()
            .map(|k| k.as_str())
            .collect();
        let mut names: Vec<&str> = props.keys().map(|k| k.as_str()).collect();
        keys.sort();
        names.sort();
        assert_eq!(
            keys, names,
            "{topic}: message keys against schema properties"
        );
        let mut req = required.clone();
        req.sort();
        assert_eq!(req, names, "{topic}: every property required");
        for (name, p) in props {
            assert!(
                p["description"].as_str().is_some_and(|d| !d.is_empty()),
                "{topic}.{name}: no description in {p}"
            );
            assert_conforms(&format!("{topic}.{name}"), &message[name], p, root);
        }
    }
    if let (Some(n), Some(a)) = (schema["maxItems"].as_u64(), message.as_array()) {
        assert_eq!(
            schema["minItems"].as_u64(),
            Some(n),
            "{topic}: fixed length"
        );
        assert_eq!(a.len() as u64, n, "{topic}: {message}");
    }
    if let (Some(items), Some(a)) = (schema.get("items"), message.as_array()) {
        for item in a {
            assert_conforms(topic, item, items, root);
        }
    }
}

#[test]
fn schema_documents_every_field_of_an_environment_file() {
    let o = mmt(&["schema"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let schema: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let sections: Vec<&str> = schema["properties"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    for s in [
        "include", "plugins", "world", "system", "rig", "link", "scenario", "run",
    ] {
        assert!(sections.contains(&s), "{s} in {sections:?}");
    }
    let defs = &schema["$defs"];
    // Oriented geometry is in it, with its units; positions are 3-vectors.
    let shape = defs["Shape"].to_string();
    for field in ["normal", "yaw", "top_centre", "pocket"] {
        assert!(shape.contains(&format!("\"{field}\"")), "{field}: {shape}");
    }
    assert!(shape.contains("rad"), "{shape}");
    let rate = &defs["RunSettings"]["properties"]["rate_hz"];
    assert!(
        rate["description"].as_str().unwrap().contains("Hz"),
        "{rate}"
    );
    let start = &defs["Scenario"]["properties"]["start"];
    assert_eq!(start["maxItems"], 3, "{start}");
    // Every field of every struct says what it is; an enum variant's
    // wrapper ({"Surface": {...}}) is described by the variant itself.
    fn undocumented(v: &serde_json::Value, path: &str, out: &mut Vec<String>) {
        if let Some(o) = v.as_object() {
            if let Some(props) = o.get("properties").and_then(|p| p.as_object()) {
                let wrapper = props.len() == 1 && o.contains_key("description");
                for (name, p) in props {
                    if !wrapper && p.get("description").is_none() {
                        out.push(format!("{path}.{name}"));
                    }
                }
            }
            for (k, c) in o {
                undocumented(c, &format!("{path}/{k}"), out);
            }
        } else if let Some(a) = v.as_array() {
            a.iter().for_each(|c| undocumented(c, path, out));
        }
    }
    let mut missing = Vec::new();
    undocumented(&schema, "", &mut missing);
    assert!(missing.is_empty(), "undocumented: {missing:?}");
}

#[test]
fn export_ros2_writes_a_rosbag2_folder_of_cdr_messages() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("export-ros2");
    let _ = std::fs::remove_dir_all(&dir);
    let run = dir.join("run");
    let o = mmt(&[
        "run",
        "tests/environments/short_proactive.ron",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bag = dir.join("bag");
    let o = mmt(&[
        "export",
        run.join("log.mcap").to_str().unwrap(),
        "--ros2",
        bag.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let metadata = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    assert!(metadata.contains("storage_identifier: mcap"), "{metadata}");
    assert!(metadata.contains("- bag_0.mcap"), "{metadata}");
    assert_eq!(metadata.matches("serialization_format: cdr").count(), 11);
    let bytes = std::fs::read(bag.join("bag_0.mcap")).unwrap();
    let mut wrenches = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "cdr");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "ros2msg");
        // Little-endian CDR's encapsulation header.
        assert_eq!(&m.data[..4], &[0, 1, 0, 0]);
        if schema.name == "geometry_msgs/msg/WrenchStamped" {
            // Header (8 + string) then six float64s, 8-aligned.
            wrenches += 1;
            assert!(m.data.len() >= 4 + 8 + 4 + 6 * 8, "{}", m.data.len());
        }
    }
    assert!(wrenches > 0);
    // The header's profile says what the file is (rosbags refused "mmt").
    let profile = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Header(h) => Some(h.profile),
            _ => None,
        });
    assert_eq!(profile.as_deref(), Some("ros2"));
}

/// An earlier run is never replaced without a word: into a folder the user
/// names, a second run is refused (exit 2, the first run's report as it
/// was) until `--overwrite`; into the default folder it goes to the next
/// free one, and says so.
#[test]
fn a_second_run_into_a_folder_that_holds_one_is_refused_or_moved_never_silent() {
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("run-twice");
    let _ = std::fs::remove_dir_all(&root);
    let env = "tests/environments/short_proactive.ron";
    let named = root.join("named");
    let named = named.to_str().unwrap();
    let first = mmt(&["run", env, "--out", named, "--max-seconds", "1"]);
    assert!(first.status.success(), "{}", stderr(&first));
    let report = std::path::Path::new(named).join("report.json");
    let earlier = std::fs::read_to_string(&report).unwrap();
    let again = mmt(&["run", env, "--out", named, "--max-seconds", "0.5"]);
    assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
    assert!(
        stderr(&again).contains("holds an earlier result")
            && stderr(&again).contains("--overwrite"),
        "{}",
        stderr(&again)
    );
    assert_eq!(std::fs::read_to_string(&report).unwrap(), earlier);
    let replaced = mmt(&[
        "run",
        env,
        "--out",
        named,
        "--max-seconds",
        "0.5",
        "--overwrite",
    ]);
    assert!(replaced.status.success(), "{}", stderr(&replaced));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(json["duration"].as_f64().unwrap() < 0.6, "{json}");
    // The default folder, from another working directory.
    let absolute = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(env);
    let default_run = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_mmt"))
            .current_dir(&root)
            .args(["run", absolute.to_str().unwrap(), "--max-seconds", "0.5"])
            .output()
            .unwrap()
    };
    let one = default_run();
    assert!(one.status.success(), "{}", stderr(&one));
    let two = default_run();
    assert!(two.status.success(), "{}", stderr(&two));
    let mut folders: Vec<String> = std::fs::read_dir(root.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    folders.sort();
    assert_eq!(folders.len(), 2, "{folders:?}");
    assert_eq!(folders[1], format!("{}-2", folders[0]));
    for f in &folders {
        assert!(
            root.join("runs").join(f).join("report.json").is_file(),
            "{f}"
        );
    }
    assert!(
        stderr(&two).contains("kept") && stderr(&two).contains(&folders[1]),
        "{}",
        stderr(&two)
    );
}

/// `mmt check` says what `mmt run` would: a file whose robot driver this
/// build does not have (MuJoCo, a real Franka) loads but is refused, with
/// the feature that brings the driver in.
#[test]
fn check_refuses_a_driver_this_build_lacks_as_run_does() {
    for (env, feature, built) in [
        (
            "environments/mujoco/proactive.ron",
            "--features mujoco",
            cfg!(feature = "mujoco"),
        ),
        (
            "environments/hardware/franka-sim-rehearsal.ron",
            "--features franka",
            cfg!(feature = "franka"),
        ),
    ] {
        let check = mmt(&["check", env]);
        if built {
            assert!(check.status.success(), "{env}: {}", stderr(&check));
            continue;
        }
        assert_eq!(check.status.code(), Some(2), "{env}: {}", stderr(&check));
        assert!(
            stderr(&check).contains("rig.robot") && stderr(&check).contains(feature),
            "{env}: {}",
            stderr(&check)
        );
        let run = mmt(&["run", env, "--max-seconds", "0.01", "--out", "/dev/null/x"]);
        assert_eq!(run.status.code(), Some(2), "{env}: {}", stderr(&run));
        assert!(stderr(&run).contains(feature), "{env}: {}", stderr(&run));
    }
}
