//! `mmt export RUN/log.mcap --ros2 OUT`: the run as a ROS 2 bag (rosbag2's
//! directory: `OUT/OUT_0.mcap` with the `ros2` profile and CDR messages,
//! and `OUT/metadata.yaml`), so that `ros2 bag`, rosbags, PlotJuggler and
//! Foxglove read it beside the robot's own bags.
//!
//! | topic | type | frame | from |
//! |---|---|---|---|
//! | `/mmt/force/measured` | `geometry_msgs/msg/WrenchStamped` | `world` | the F/T interaction wrench |
//! | `/mmt/force/rendered` | `geometry_msgs/msg/WrenchStamped` | `world` | the local model's |
//! | `/mmt/force/device` | `geometry_msgs/msg/WrenchStamped` | `master` | what the master applied |
//! | `/mmt/master/pose`, `/mmt/master/twist` | `PoseStamped`, `TwistStamped` | `master` | the handle |
//! | `/mmt/slave/pose`, `/mmt/slave/twist` | `PoseStamped`, `TwistStamped` | `world` | the grasped object's centre |
//! | `/mmt/virtual/pose` | `PoseStamped` | `world` | the local model's virtual object |
//! | `/tf` | `tf2_msgs/msg/TFMessage` | `world` → `grasped_object`, `virtual_object` | the same positions |
//! | `/mmt/switches`, `/mmt/detections` | `std_msgs/msg/String` | - | the mmt message as JSON |
//!
//! Stamps are the mmt log's `log_time`: wall-clock for a real-time or
//! hardware run, the run's time from 0 for a simulated one.

pub mod cdr;
pub mod messages;

use messages::MessageType;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// What an export wrote.
pub struct Exported {
    /// Messages per topic.
    pub counts: BTreeMap<String, u64>,
}

/// The output topics, their types and frames.
fn topics() -> Vec<(&'static str, MessageType)> {
    use messages::*;
    vec![
        ("/mmt/force/measured", wrench_stamped()),
        ("/mmt/force/rendered", wrench_stamped()),
        ("/mmt/force/device", wrench_stamped()),
        ("/mmt/master/pose", pose_stamped()),
        ("/mmt/master/twist", twist_stamped()),
        ("/mmt/slave/pose", pose_stamped()),
        ("/mmt/slave/twist", twist_stamped()),
        ("/mmt/virtual/pose", pose_stamped()),
        ("/tf", tf_message()),
        ("/mmt/switches", string()),
        ("/mmt/detections", string()),
    ]
}

fn xyz(v: &Value) -> Option<[f64; 3]> {
    let a = v.as_array()?;
    Some([
        a.first()?.as_f64()?,
        a.get(1)?.as_f64()?,
        a.get(2)?.as_f64()?,
    ])
}

/// The ROS 2 messages one mmt log message becomes: (topic, CDR bytes).
fn translate(topic: &str, stamp: u64, m: &Value) -> Vec<(&'static str, Vec<u8>)> {
    use messages::*;
    let wrench = |out: &'static str, frame: &str| -> Vec<(&'static str, Vec<u8>)> {
        match (xyz(&m["force"]), xyz(&m["torque"])) {
            (Some(f), Some(t)) => vec![(out, encode_wrench(stamp, frame, f, t))],
            _ => vec![],
        }
    };
    match topic {
        "/force/measured" => wrench("/mmt/force/measured", "world"),
        "/force/rendered" => wrench("/mmt/force/rendered", "world"),
        "/force/device" => wrench("/mmt/force/device", "master"),
        "/master" => match (xyz(&m["position"]), xyz(&m["velocity"])) {
            (Some(p), Some(v)) => vec![
                ("/mmt/master/pose", encode_pose(stamp, "master", p)),
                ("/mmt/master/twist", encode_twist(stamp, "master", v)),
            ],
            _ => vec![],
        },
        "/slave" => match (
            xyz(&m["position"]),
            xyz(&m["velocity"]),
            xyz(&m["virtual_position"]),
        ) {
            (Some(p), Some(v), Some(q)) => vec![
                ("/mmt/slave/pose", encode_pose(stamp, "world", p)),
                ("/mmt/slave/twist", encode_twist(stamp, "world", v)),
                ("/mmt/virtual/pose", encode_pose(stamp, "world", q)),
                (
                    "/tf",
                    encode_tf(
                        stamp,
                        "world",
                        &[("grasped_object", p), ("virtual_object", q)],
                    ),
                ),
            ],
            _ => vec![],
        },
        "/switches" => vec![("/mmt/switches", encode_string(&m.to_string()))],
        "/detections" => vec![("/mmt/detections", encode_string(&m.to_string()))],
        _ => vec![],
    }
}

/// Writes the ROS 2 bag of `recording` to the folder `out`.
pub fn export(recording: &Path, out: &Path) -> Result<Exported, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mmt".into());
    let file_name = format!("{name}_0.mcap");
    let path = out.join(&file_name);
    let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("ros2")
        .create(std::io::BufWriter::new(file))
        .map_err(|e| e.to_string())?;
    let mut channels = BTreeMap::new();
    let mut types = BTreeMap::new();
    for (topic, t) in topics() {
        let schema = writer
            .add_schema(t.name, "ros2msg", t.definition.as_bytes())
            .map_err(|e| e.to_string())?;
        let channel = writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())
            .map_err(|e| e.to_string())?;
        channels.insert(topic, channel);
        types.insert(topic, t.name);
    }
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let (mut first, mut last) = (u64::MAX, 0u64);
    let mut sequence = 0u32;
    // Streamed, as the CSV export: memory does not grow with the log.
    crate::recording::stream(recording, |_, topic, stamp, value| {
        for (out, data) in translate(topic, stamp, &value) {
            sequence = sequence.wrapping_add(1);
            let header = mcap::records::MessageHeader {
                channel_id: channels[out],
                sequence,
                log_time: stamp,
                publish_time: stamp,
            };
            writer
                .write_to_known_channel(&header, &data)
                .map_err(|e| e.to_string())?;
            *counts.entry(out.to_string()).or_default() += 1;
            first = first.min(stamp);
            last = last.max(stamp);
        }
        Ok(())
    })?;
    writer.finish().map_err(|e| e.to_string())?;
    if counts.is_empty() {
        first = 0;
    }
    std::fs::write(
        out.join("metadata.yaml"),
        metadata(&file_name, &types, &counts, first, last),
    )
    .map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(Exported { counts })
}

/// rosbag2's `metadata.yaml` for one MCAP file.
fn metadata(
    file: &str,
    types: &BTreeMap<&str, &str>,
    counts: &BTreeMap<String, u64>,
    first: u64,
    last: u64,
) -> String {
    let total: u64 = counts.values().sum();
    let mut topics = String::new();
    for (topic, ty) in types {
        let n = counts.get(*topic).copied().unwrap_or(0);
        topics += &format!(
            "    - topic_metadata:\n        name: {topic}\n        type: {ty}\n        serialization_format: cdr\n        offered_qos_profiles: \"\"\n        type_description_hash: \"\"\n      message_count: {n}\n"
        );
    }
    format!(
        "rosbag2_bagfile_information:\n  version: 8\n  storage_identifier: mcap\n  duration:\n    nanoseconds: {}\n  starting_time:\n    nanoseconds_since_epoch: {first}\n  message_count: {total}\n  topics_with_message_count:\n{topics}  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - {file}\n  files:\n    - path: {file}\n      starting_time:\n        nanoseconds_since_epoch: {first}\n      duration:\n        nanoseconds: {}\n      message_count: {total}\n  custom_data: ~\n  ros_distro: humble\n",
        last - first,
        last - first
    )
}
