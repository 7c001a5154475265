//! The run log as MCAP (kept in the CLI so that plugin builds, which
//! compile the framework, do not compile the log's compressor), the container Foxglove and ROS 2 read: one channel
//! per signal group, JSON messages described by JSON Schemas stored in the
//! file, both generated from the types in [`crate::log_messages`] (every
//! field required, vectors of exactly three, units in the descriptions). Each message's `t` is the run's time, s from its start. The
//! records' `log_time` is the same in ns for a run in virtual time, and the
//! wall clock (ns since the UNIX epoch: the run's start plus `t`) for a run
//! paced in real time, split across processes or on hardware, so that the
//! log lines up with a bag or a video of the same session.
//!
//! The log describes itself: a metadata record `mmt` holds the provenance
//! (`mmt_version`, `git_commit`, `environment`, `seed`, `rate_hz`,
//! `started_unix_ns`, and as JSON `files` and `plugins`, each plugin with
//! its source), a metadata record `environment` holds the resolved
//! environment (`resolved`, RON), and every environment file read is an
//! attachment (named by its path, `text/plain`).
//!
//! | topic | fields |
//! |---|---|
//! | `/master` | `t` (s), `position` (m, device frame), `velocity` (m/s), `clutch` |
//! | `/slave` | `t`, `robot_t` (s, the robot's stamp), `position` (m, world), `velocity` (m/s), `virtual_position` (m) |
//! | `/force/measured` | `t`, `force` (N), `torque` (N·m): the F/T interaction wrench |
//! | `/force/rendered` | `t`, `force`, `torque`: the local model's interaction wrench |
//! | `/force/device` | `t`, `force`, `torque`: what the master applied (clamped) |
//! | `/estimates` | `t`, `estimates`: `submodel`, `channel`, `theta`, `error` (N) |
//! | `/detections` | `t`, `site`, `submodel`, `object`, `transition`, `position` |
//! | `/switches` | `t`, `mode`, `submodel`, `theta` |
//! | `/truth` | `t`, `zone`, `object`, `mass` (kg), `mu_k`, `mu_s` |
//! | `/foxglove/tf` | `foxglove.FrameTransforms`: frames `object` (the grasped object's centre) and `proxy` (the virtual position) in `world`, at 50 Hz |
//! | `/foxglove/scene` | `foxglove.SceneUpdate`: the world's objects (once a second), the grasped object, the virtual position, the measured (red) and rendered (blue) forces as arrows, 0.01 m/N |
//! | `/stop` | `t`, `tick`, `plugin`, `cause`, `message`, `detail` (the driver's own words, e.g. the robot's error, or null), `master_zeroed`, `robot_held` (m or null): why a run ended in its safe state |
//!
//! Submodel ids in messages are indices into the environment's
//! `system.submodels`, whose ids the channels' metadata `submodels` lists
//! (comma-separated); `parameters` names each submodel's θ, in order, as
//! JSON: one array per submodel of `{"name", "unit"}` (what
//! `Submodel::parameters` declares), so that `theta` can be read by name.

use mmt_framework::runtime::{SafeStop, StopCause};

use mmt_framework::record::TickRecord;
use serde_json::json;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

/// The topics with a message every tick (thinned on the live view).
const CONTINUOUS: &[&str] = &[
    "/master",
    "/slave",
    "/force/measured",
    "/force/rendered",
    "/force/device",
    "/estimates",
    "/truth",
];

fn vec3(v: &mmt_framework::signals::Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// What a log says about the run it holds, besides its ticks.
pub struct LogHeader<'a> {
    /// What produced the run.
    pub provenance: &'a mmt_framework::report::Provenance,
    /// The resolved environment, RON.
    pub resolved: &'a str,
    /// Every environment file read: its path as read, and its text.
    pub files: &'a [(String, String)],
    /// Whether the run keeps the wall clock (real time, two processes,
    /// hardware): `log_time` is then UNIX time.
    pub wall_clock: bool,
    /// The world the 3D view draws.
    pub world: &'a mmt_framework::world::World,
}

/// An MCAP log being written, one tick record at a time.
pub struct McapLog {
    writer: mcap::Writer<BufWriter<std::fs::File>>,
    channels: BTreeMap<&'static str, u16>,
    sequence: u32,
    /// `log_time` of the run's t = 0, ns.
    time_origin: u64,
    /// The 3D view's messages.
    scene: crate::foxglove::scene::Scene,
    /// The live view every message is also offered to.
    live: Option<crate::foxglove::live::LiveView>,
    /// The log's channels as the live view advertises them.
    advertised: Vec<crate::foxglove::live::Channel>,
}

impl McapLog {
    /// Creates `path` for a run whose submodels (ids and parameters, in the
    /// environment's order) are `names`, with its provenance, environment
    /// and files from `header`.
    pub fn create(
        path: &Path,
        names: &mmt_framework::record::Names,
        header: &LogHeader<'_>,
    ) -> Result<Self, String> {
        let file = std::fs::File::create(path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("mmt");
        let mut writer = options
            .create(BufWriter::new(file))
            .map_err(|e| e.to_string())?;
        let mut metadata = BTreeMap::new();
        let ids: Vec<&str> = names.submodels.iter().map(|s| s.id.as_str()).collect();
        metadata.insert("submodels".to_string(), ids.join(","));
        let parameters: Vec<Vec<serde_json::Value>> = names
            .submodels
            .iter()
            .map(|s| {
                s.parameters
                    .iter()
                    .map(|p| json!({"name": p.name, "unit": p.unit}))
                    .collect()
            })
            .collect();
        metadata.insert("parameters".to_string(), json!(parameters).to_string());
        let mut channels = BTreeMap::new();
        let mut advertised = Vec::new();
        let own = crate::log_messages::topics()
            .into_iter()
            .map(|(topic, schema)| (topic, format!("mmt{}", topic.replace('/', ".")), schema));
        let foxglove = crate::foxglove::topics()
            .into_iter()
            .map(|(topic, name, schema)| (topic, name.to_string(), schema));
        for (topic, name, schema) in own.chain(foxglove) {
            let schema_id = writer
                .add_schema(&name, "jsonschema", schema.as_bytes())
                .map_err(|e| e.to_string())?;
            let id = writer
                .add_channel(schema_id, topic, "json", &metadata)
                .map_err(|e| e.to_string())?;
            channels.insert(topic, id);
            advertised.push(crate::foxglove::live::Channel {
                id,
                topic: topic.to_string(),
                schema_name: name,
                schema,
                continuous: CONTINUOUS.contains(&topic),
            });
        }
        let p = header.provenance;
        let json = |v: serde_json::Value| v.to_string();
        let provenance = BTreeMap::from([
            ("mmt_version".to_string(), p.mmt_version.clone()),
            ("git_commit".to_string(), p.git_commit.clone()),
            ("environment".to_string(), p.environment.clone()),
            ("seed".to_string(), p.seed.to_string()),
            ("rate_hz".to_string(), p.rate_hz.to_string()),
            ("started_unix_ns".to_string(), p.started_unix_ns.to_string()),
            ("files".to_string(), json(json!(p.files))),
            ("plugins".to_string(), json(json!(p.plugins))),
        ]);
        let mut provenance = provenance;
        if let Some(recording) = &p.recording {
            provenance.insert("recording".to_string(), json(json!(recording)));
        }
        let e = |e: mcap::McapError| e.to_string();
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "mmt".into(),
                metadata: provenance,
            })
            .map_err(e)?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "environment".into(),
                metadata: BTreeMap::from([("resolved".to_string(), header.resolved.to_string())]),
            })
            .map_err(e)?;
        let time_origin = if header.wall_clock {
            p.started_unix_ns
        } else {
            0
        };
        for (name, text) in header.files {
            writer
                .attach(&mcap::Attachment {
                    log_time: time_origin,
                    create_time: time_origin,
                    name: name.clone(),
                    media_type: "text/plain".into(),
                    data: std::borrow::Cow::Borrowed(text.as_bytes()),
                })
                .map_err(e)?;
        }
        Ok(McapLog {
            writer,
            channels,
            sequence: 0,
            time_origin,
            scene: crate::foxglove::scene::Scene::new(header.world),
            live: None,
            advertised,
        })
    }

    /// Serves the log's messages live, as they are written, to Foxglove
    /// clients on `address`; returns the address they connect to.
    pub fn serve_live(
        &mut self,
        address: &str,
        name: &str,
    ) -> Result<std::net::SocketAddr, String> {
        let live = crate::foxglove::live::LiveView::start(address, name, &self.advertised)?;
        let at = live.address();
        self.live = Some(live);
        Ok(at)
    }

    fn put(&mut self, topic: &str, t: f64, value: &impl serde::Serialize) -> Result<(), String> {
        let bytes = serde_json::to_vec(value).map_err(|e| e.to_string())?;
        self.sequence = self.sequence.wrapping_add(1);
        let time = self.time_origin + (t.max(0.0) * 1e9).round() as u64;
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[topic],
            sequence: self.sequence,
            log_time: time,
            publish_time: time,
        };
        if let Some(live) = self.live.as_mut() {
            live.publish(header.channel_id, t, time, &bytes);
        }
        self.writer
            .write_to_known_channel(&header, &bytes)
            .map_err(|e| e.to_string())
    }

    /// Writes one tick.
    pub fn write(&mut self, r: &TickRecord) -> Result<(), String> {
        use crate::log_messages as m;
        let t = r.t;
        let master = m::Master {
            t,
            position: vec3(&r.master),
            velocity: vec3(&r.master_velocity),
            clutch: r.clutch,
        };
        self.put("/master", t, &master)?;
        let slave = m::Slave {
            t,
            robot_t: r.remote.state.t,
            position: vec3(&r.remote.state.position),
            velocity: vec3(&r.remote.state.velocity),
            virtual_position: vec3(&r.virtual_position),
        };
        self.put("/slave", t, &slave)?;
        for (topic, wr) in [
            ("/force/measured", &r.remote.state.wrench),
            ("/force/rendered", &r.rendered),
            ("/force/device", &r.device),
        ] {
            let force = m::Force {
                t,
                force: vec3(&wr.force),
                torque: vec3(&wr.torque),
            };
            self.put(topic, t, &force)?;
        }
        let estimates: Vec<m::Estimate<'_>> = r
            .remote
            .estimates
            .iter()
            .flatten()
            .map(|e| m::Estimate {
                submodel: e.submodel,
                channel: e.channel as u16,
                theta: &e.theta[..e.parameters as usize],
                error: e.error,
            })
            .collect();
        if !estimates.is_empty() {
            self.put("/estimates", t, &m::Estimates { t, estimates })?;
        }
        for d in [r.local_detection, r.remote.detection].iter().flatten() {
            let detection = m::Detection {
                t,
                site: format!("{:?}", d.site),
                submodel: d.submodel,
                object: d.object,
                transition: format!("{:?}", d.transition),
                position: vec3(&d.position),
            };
            self.put("/detections", t, &detection)?;
        }
        if let (true, Some(s)) = (r.switched, r.selection) {
            let switch = m::Switch {
                t,
                mode: format!("{:?}", s.mode),
                submodel: s.submodel,
                theta: s.theta,
            };
            self.put("/switches", t, &switch)?;
        }
        if let Some(g) = r.remote.truth {
            let truth = m::Truth {
                t,
                zone: format!("{:?}", g.zone),
                object: g.object,
                mass: g.mass,
                mu_k: g.kinetic_friction,
                mu_s: g.static_friction,
            };
            self.put("/truth", t, &truth)?;
        }
        let stamp = self.time_origin + (t.max(0.0) * 1e9).round() as u64;
        if let Some((transforms, scene)) = self.scene.due(r, stamp) {
            self.put(crate::foxglove::scene::TRANSFORMS, t, &transforms)?;
            self.put(crate::foxglove::scene::SCENE, t, &scene)?;
        }
        Ok(())
    }

    /// Writes why the run ended in its safe state.
    pub fn write_stop(&mut self, stop: &SafeStop) -> Result<(), String> {
        let (cause, message) = match &stop.cause {
            StopCause::Panicked(m) => ("panicked", m.as_str()),
            StopCause::Fault(fault) => ("fault", fault.what),
            StopCause::Interrupted => ("interrupted", "Ctrl-C or SIGTERM"),
        };
        let record = crate::log_messages::Stop {
            t: stop.t,
            tick: stop.tick,
            plugin: &stop.plugin,
            cause,
            message,
            detail: stop.detail.as_deref(),
            master_zeroed: stop.master_zeroed,
            robot_held: stop.robot_held.map(|p| vec3(&p)),
        };
        self.put("/stop", stop.t, &record)
    }

    /// Writes the summary and closes the file (and the live view, once
    /// its clients have what was written). Returns the messages the live
    /// view dropped for clients that fell behind.
    pub fn finish(mut self) -> Result<u64, String> {
        let dropped = self.live.take().map_or(0, |live| {
            let n = live.dropped();
            live.finish();
            n
        });
        self.writer.finish().map_err(|e| e.to_string())?;
        Ok(dropped)
    }
}
