//! The run log as MCAP (kept in the CLI so that plugin builds, which
//! compile the framework, do not compile the log's compressor), the container Foxglove and ROS 2 read: one channel
//! per signal group, JSON messages described by JSON Schemas stored in the
//! file. Times are the run's virtual time in nanoseconds from its start.
//!
//! | topic | fields |
//! |---|---|
//! | `/master` | `t` (s), `position` (m, device frame), `clutch` |
//! | `/slave` | `t`, `position` (m, world), `velocity` (m/s), `virtual_position` (m) |
//! | `/force/measured` | `t`, `force` (N), `torque` (N·m): the F/T interaction wrench |
//! | `/force/rendered` | `t`, `force`, `torque`: the local model's interaction wrench |
//! | `/force/device` | `t`, `force`, `torque`: what the master applied (clamped) |
//! | `/estimates` | `t`, `estimates`: `submodel`, `channel`, `theta`, `error` (N) |
//! | `/detections` | `t`, `site`, `submodel`, `object`, `transition`, `position` |
//! | `/switches` | `t`, `mode`, `submodel`, `theta` |
//! | `/truth` | `t`, `zone`, `object`, `mass` (kg), `mu_k`, `mu_s` |
//!
//! Submodel ids in messages are indices into the environment's
//! `system.submodels`, whose ids the file's metadata `submodels` lists.

use mmt_framework::runtime::TickRecord;
use serde_json::json;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

fn vec3(v: &mmt_framework::signals::Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

const TOPICS: [(&str, &str); 9] = [
    (
        "/master",
        r#"{"type":"object","properties":{"t":{"type":"number"},"position":{"type":"array"},"clutch":{"type":"boolean"}}}"#,
    ),
    (
        "/slave",
        r#"{"type":"object","properties":{"t":{"type":"number"},"position":{"type":"array"},"velocity":{"type":"array"},"virtual_position":{"type":"array"}}}"#,
    ),
    (
        "/force/measured",
        r#"{"type":"object","properties":{"t":{"type":"number"},"force":{"type":"array"},"torque":{"type":"array"}}}"#,
    ),
    (
        "/force/rendered",
        r#"{"type":"object","properties":{"t":{"type":"number"},"force":{"type":"array"},"torque":{"type":"array"}}}"#,
    ),
    (
        "/force/device",
        r#"{"type":"object","properties":{"t":{"type":"number"},"force":{"type":"array"},"torque":{"type":"array"}}}"#,
    ),
    (
        "/estimates",
        r#"{"type":"object","properties":{"t":{"type":"number"},"estimates":{"type":"array","items":{"type":"object","properties":{"submodel":{"type":"integer"},"channel":{"type":"integer"},"theta":{"type":"array"},"error":{"type":"number"}}}}}}"#,
    ),
    (
        "/detections",
        r#"{"type":"object","properties":{"t":{"type":"number"},"site":{"type":"string"},"submodel":{"type":"integer"},"object":{"type":["integer","null"]},"transition":{"type":"string"},"position":{"type":"array"}}}"#,
    ),
    (
        "/switches",
        r#"{"type":"object","properties":{"t":{"type":"number"},"mode":{"type":"string"},"submodel":{"type":"integer"},"theta":{"type":"array"}}}"#,
    ),
    (
        "/truth",
        r#"{"type":"object","properties":{"t":{"type":"number"},"zone":{"type":"string"},"object":{"type":["integer","null"]},"mass":{"type":"number"},"mu_k":{"type":"number"},"mu_s":{"type":"number"}}}"#,
    ),
];

/// Writes the records of a run to `path` as MCAP; `submodels` are the ids of
/// the environment's submodels, in order.
pub fn write_mcap(path: &Path, submodels: &[String], records: &[TickRecord]) -> Result<(), String> {
    let file = std::fs::File::create(path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("mmt");
    let mut w = options
        .create(BufWriter::new(file))
        .map_err(|e| e.to_string())?;
    let mut metadata = BTreeMap::new();
    metadata.insert("submodels".to_string(), submodels.join(","));
    let mut channels = BTreeMap::new();
    for (topic, schema) in TOPICS {
        let schema_id = w
            .add_schema(
                &format!("mmt{}", topic.replace('/', ".")),
                "jsonschema",
                schema.as_bytes(),
            )
            .map_err(|e| e.to_string())?;
        let id = w
            .add_channel(schema_id, topic, "json", &metadata)
            .map_err(|e| e.to_string())?;
        channels.insert(topic, id);
    }
    let mut sequence = 0u32;
    let mut put = |w: &mut mcap::Writer<_>,
                   topic: &str,
                   t: f64,
                   value: serde_json::Value|
     -> Result<(), String> {
        sequence = sequence.wrapping_add(1);
        let time = (t * 1e9).round() as u64;
        let header = mcap::records::MessageHeader {
            channel_id: channels[topic],
            sequence,
            log_time: time,
            publish_time: time,
        };
        w.write_to_known_channel(&header, value.to_string().as_bytes())
            .map_err(|e| e.to_string())
    };
    for r in records {
        let t = r.t;
        put(
            &mut w,
            "/master",
            t,
            json!({"t": t, "position": vec3(&r.master), "clutch": r.clutch}),
        )?;
        put(
            &mut w,
            "/slave",
            t,
            json!({"t": t, "position": vec3(&r.slave_position), "velocity": vec3(&r.slave_velocity), "virtual_position": vec3(&r.virtual_position)}),
        )?;
        for (topic, wr) in [
            ("/force/measured", &r.measured),
            ("/force/rendered", &r.rendered),
            ("/force/device", &r.device),
        ] {
            put(
                &mut w,
                topic,
                t,
                json!({"t": t, "force": vec3(&wr.force), "torque": vec3(&wr.torque)}),
            )?;
        }
        let estimates: Vec<serde_json::Value> = r
            .estimates
            .iter()
            .flatten()
            .map(|e| json!({"submodel": e.submodel, "channel": e.channel, "theta": &e.theta[..e.parameters as usize], "error": e.error}))
            .collect();
        if !estimates.is_empty() {
            put(
                &mut w,
                "/estimates",
                t,
                json!({"t": t, "estimates": estimates}),
            )?;
        }
        for d in [r.local_detection, r.remote_detection].iter().flatten() {
            put(
                &mut w,
                "/detections",
                t,
                json!({"t": t, "site": format!("{:?}", d.site), "submodel": d.submodel, "object": d.object, "transition": format!("{:?}", d.transition), "position": vec3(&d.position)}),
            )?;
        }
        if let (true, Some(s)) = (r.switched, r.selection) {
            put(
                &mut w,
                "/switches",
                t,
                json!({"t": t, "mode": format!("{:?}", s.mode), "submodel": s.submodel, "theta": s.theta}),
            )?;
        }
        if let Some(g) = r.truth {
            put(
                &mut w,
                "/truth",
                t,
                json!({"t": t, "zone": format!("{:?}", g.zone), "object": g.object, "mass": g.mass, "mu_k": g.kinetic_friction, "mu_s": g.static_friction}),
            )?;
        }
    }
    w.finish().map_err(|e| e.to_string())?;
    Ok(())
}
