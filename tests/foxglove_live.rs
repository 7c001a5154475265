//! The live Foxglove view watched by an independent client: a
//! Python implementation of the Foxglove WebSocket protocol on the
//! `websockets` package (tests/foxglove/client.py, pinned, installed by
//! `.ci/python-venv foxglove`) connects to `mmt run --realtime --foxglove`,
//! subscribes to every channel and decodes every frame it is sent. Built
//! with `--features foxglove-check`.
#![cfg(feature = "foxglove-check")]

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

#[test]
fn a_foxglove_client_sees_the_run_live_on_every_channel() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = common::python_venv("foxglove");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("foxglove-live");
    let _ = std::fs::remove_dir_all(&out);
    let started = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    let mut run = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(root)
        .args([
            "run",
            "tests/environments/short_proactive.ron",
            "--realtime",
            "--max-seconds",
            "4",
            "--foxglove",
            "127.0.0.1:0",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mmt runs");
    // The server says where it listens before the run starts.
    let mut stderr = BufReader::new(run.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(
            stderr.read_line(&mut line).unwrap() > 0,
            "mmt ended without a live view address"
        );
        if let Some(at) = line.find("ws://") {
            break line[at..].split_whitespace().next().unwrap().to_string();
        }
    };
    let client = Command::new(python)
        .arg(root.join("tests/foxglove/client.py"))
        .arg(&url)
        .output()
        .unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stderr, &mut rest).unwrap();
    let status = run.wait().unwrap();
    assert!(status.success(), "{rest}");
    assert!(
        client.status.success(),
        "the client failed: {}",
        String::from_utf8_lossy(&client.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&client.stdout).unwrap();
    assert_eq!(summary["subprotocol"], "foxglove.websocket.v1");
    assert_eq!(summary["server"], "short_proactive");
    let topic = |t: &str| &summary["topics"][t];
    for (t, schema) in [
        ("/master", "mmt.master"),
        ("/slave", "mmt.slave"),
        ("/force/measured", "mmt.force.measured"),
        ("/force/rendered", "mmt.force.rendered"),
        ("/force/device", "mmt.force.device"),
        ("/estimates", "mmt.estimates"),
        ("/truth", "mmt.truth"),
        ("/foxglove/tf", "foxglove.FrameTransforms"),
        ("/foxglove/scene", "foxglove.SceneUpdate"),
    ] {
        assert_eq!(topic(t)["schemaName"], schema, "{t}");
        assert_eq!(topic(t)["encoding"], "json", "{t}");
        // Streamed while the run went: at 100 Hz (the 3D view at 50 Hz)
        // over most of its 4 s, in order, on the wall clock.
        let n = topic(t)["count"].as_u64().unwrap();
        assert!(n >= 50, "{t}: {n} messages");
        assert_eq!(topic(t)["stamps_increase"], true, "{t}");
        let first = topic(t)["first_stamp"].as_u64().unwrap();
        assert!(
            first >= started && first < started + 30_000_000_000,
            "{t}: stamp {first} is not the wall clock of the run ({started})"
        );
    }
    // Thinned to 100 Hz of run time: at most one message per 10 ms.
    let masters = topic("/master")["count"].as_u64().unwrap();
    assert!(masters <= 401, "{masters}");
    let force = &topic("/force/measured")["first"];
    assert_eq!(force["force"].as_array().unwrap().len(), 3, "{force}");
    // The 3D view draws the lab: the table as one box, the cavity block as
    // its floor and four walls, labelled, besides the moving parts.
    let world = &topic("/foxglove/scene")["world"];
    let entities = world["entities"]
        .as_array()
        .expect("a scene with the world");
    let cubes = |id: &str| {
        entities
            .iter()
            .find(|e| e["id"] == id)
            .unwrap_or_else(|| panic!("{id} not drawn: {world}"))["cubes"]
            .as_array()
            .unwrap()
            .len()
    };
    assert_eq!(cubes("world/table"), 1);
    assert_eq!(cubes("world/cavity_block"), 5);
    assert_eq!(cubes("grasped"), 1);
    let tf = &topic("/foxglove/tf")["first"]["transforms"];
    let frames: Vec<&str> = tf
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["child_frame_id"].as_str().unwrap())
        .collect();
    assert_eq!(frames, ["object", "proxy"]);
    assert!(out.join("log.mcap").is_file());
}
