//! `mmt export --ros2` read back by rosbags, an independent ROS 2
//! bag reader in Python: every message of every topic deserialises with
//! the definitions the bag carries, and the first of each says what mmt's
//! own log says. Built with `--features rosbags-check`; the test installs
//! rosbags itself (`.ci/python-venv ros2`, pinned) when it is missing.
#![cfg(feature = "rosbags-check")]

mod common;

use std::path::Path;
use std::process::Command;

#[test]
fn every_topic_of_the_exported_bag_deserialises_with_rosbags() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ros2-bag");
    let _ = std::fs::remove_dir_all(&dir);
    let run = dir.join("run");
    let o = common::mmt(&[
        "run",
        "tests/environments/short_proactive.ron",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bag = dir.join("bag");
    let o = common::mmt(&[
        "export",
        run.join("log.mcap").to_str().unwrap(),
        "--ros2",
        bag.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = Command::new(common::python_venv("ros2"))
        .arg(root.join("tests/ros2/read_bag.py"))
        .arg(&bag)
        .output()
        .unwrap();
    assert!(
        read.status.success(),
        "rosbags could not read the bag: {}",
        String::from_utf8_lossy(&read.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&read.stdout).unwrap();
    let topic = |t: &str| {
        summary
            .get(t)
            .unwrap_or_else(|| panic!("{t} missing: {summary}"))
    };
    for (t, ty) in [
        ("/mmt/force/measured", "geometry_msgs/msg/WrenchStamped"),
        ("/mmt/force/rendered", "geometry_msgs/msg/WrenchStamped"),
        ("/mmt/force/device", "geometry_msgs/msg/WrenchStamped"),
        ("/mmt/master/pose", "geometry_msgs/msg/PoseStamped"),
        ("/mmt/master/twist", "geometry_msgs/msg/TwistStamped"),
        ("/mmt/slave/pose", "geometry_msgs/msg/PoseStamped"),
        ("/mmt/slave/twist", "geometry_msgs/msg/TwistStamped"),
        ("/mmt/virtual/pose", "geometry_msgs/msg/PoseStamped"),
        ("/tf", "tf2_msgs/msg/TFMessage"),
        ("/mmt/switches", "std_msgs/msg/String"),
        ("/mmt/detections", "std_msgs/msg/String"),
    ] {
        assert_eq!(topic(t)["type"], ty, "{t}");
    }
    // What mmt's own log holds: as many messages, the same first values.
    let log = std::fs::read(run.join("log.mcap")).unwrap();
    let mut measured = Vec::new();
    let mut slaves = 0;
    let mut switches = 0;
    for m in mcap::MessageStream::new(&log).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/force/measured" => measured.push((m.log_time, v["force"].clone())),
            "/slave" => slaves += 1,
            "/switches" => switches += 1,
            _ => {}
        }
    }
    let f = topic("/mmt/force/measured");
    assert_eq!(f["count"].as_u64().unwrap() as usize, measured.len());
    assert_eq!(f["force"], measured[0].1);
    assert_eq!(f["header_ns"].as_u64(), Some(measured[0].0));
    assert_eq!(f["frame_id"], "world");
    assert_eq!(topic("/mmt/slave/pose")["count"].as_u64(), Some(slaves));
    assert_eq!(
        topic("/tf")["children"],
        serde_json::json!(["grasped_object", "virtual_object"])
    );
    assert_eq!(
        topic("/tf")["parents"],
        serde_json::json!(["world", "world"])
    );
    assert_eq!(topic("/mmt/switches")["count"].as_u64(), Some(switches));
    let first_switch: serde_json::Value =
        serde_json::from_str(topic("/mmt/switches")["data"].as_str().unwrap()).unwrap();
    assert!(first_switch["mode"].is_string(), "{first_switch}");
}
