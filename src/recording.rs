//! Reading a run's `log.mcap` back: as a stream of messages (for `mmt
//! export`, in memory independent of the log's length), and whole, the
//! tick-by-tick master and robot signals with the ground truth (for `mmt
//! replay`). The topics are those `log.rs` writes.

use mmt_framework::plugin::{GroundTruth, MasterState, RobotState, TrueZone};
use mmt_framework::runtime::RecordedTick;
use mmt_framework::signals::{Vec3, Wrench};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// A recorded run.
pub struct Recording {
    /// Every message, by topic, in log order: (log time ns, JSON).
    pub topics: BTreeMap<String, Vec<(u64, Value)>>,
}

/// The `parameters` metadata (see `log.rs`): per submodel, `{name, unit}`s.
fn parameter_names(json: &str) -> Result<Vec<Vec<(String, String)>>, String> {
    let value: Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
    let field = |p: &Value, k: &str| {
        p.get(k)
            .and_then(Value::as_str)
            .map(str::to_string)
            .ok_or_else(|| format!("a parameter without a `{k}`"))
    };
    value
        .as_array()
        .ok_or("not an array")?
        .iter()
        .map(|s| {
            s.as_array()
                .ok_or("a submodel's entry is not an array")?
                .iter()
                .map(|p| Ok((field(p, "name")?, field(p, "unit")?)))
                .collect()
        })
        .collect()
}

fn vec3(v: &Value, what: &str) -> Result<Vec3, String> {
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| format!("`{what}` is not a 3-vector"))?;
    let f = |i: usize| {
        a[i].as_f64()
            .ok_or_else(|| format!("`{what}` is not numeric"))
    };
    Ok(Vec3::new(f(0)?, f(1)?, f(2)?))
}

fn num(v: &Value, what: &str) -> Result<f64, String> {
    v.as_f64()
        .ok_or_else(|| format!("`{what}` is missing or not a number"))
}

fn zone(v: &Value) -> Result<TrueZone, String> {
    Ok(match v.as_str() {
        Some("Free") => TrueZone::Free,
        Some("Surface") => TrueZone::Surface,
        Some("Cavity") => TrueZone::Cavity,
        Some("Transition") => TrueZone::Transition,
        other => return Err(format!("unknown zone {other:?}")),
    })
}

/// What a log says about the run that wrote it (its channels' metadata).
#[derive(Clone, Debug, Default)]
pub struct LogMeta {
    /// The environment's submodel ids, in order.
    pub submodels: Vec<String>,
    /// Each submodel's parameters as (name, unit), in θ's order; empty for
    /// a log written before they were recorded.
    pub parameters: Vec<Vec<(String, String)>>,
}

/// Reads `path` as a stream, calling `visit(meta, topic, log time ns,
/// message)` for each message in file order: memory bounded by the largest
/// chunk, not the log's length (a 600 s log took 7.3 GB whole).
pub fn stream(
    path: &Path,
    mut visit: impl FnMut(&LogMeta, &str, u64, Value) -> Result<(), String>,
) -> Result<LogMeta, String> {
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let not_mcap =
        |e: mcap::McapError| format!("{} is not a readable mcap log: {e}", path.display());
    let mut meta = LogMeta::default();
    let mut read_meta = false;
    let mut masters = 0u64;
    for m in mcap::io::MessageReader::new(std::io::BufReader::with_capacity(1 << 16, file)) {
        let m = m.map_err(not_mcap)?;
        if !read_meta {
            read_meta = true;
            if let Some(ids) = m.channel.metadata.get("submodels") {
                meta.submodels = ids.split(',').map(str::to_string).collect();
            }
            // Logs before the names were written have none: θ by index.
            if let Some(json) = m.channel.metadata.get("parameters") {
                meta.parameters = parameter_names(json)
                    .map_err(|e| format!("{}: its `parameters` metadata: {e}", path.display()))?;
            }
        }
        let value: Value = serde_json::from_slice(&m.data).map_err(|e| {
            format!(
                "{}: a {} message is not JSON: {e}",
                path.display(),
                m.channel.topic
            )
        })?;
        if m.channel.topic == "/master" {
            masters += 1;
        }
        visit(&meta, &m.channel.topic, m.log_time, value)?;
    }
    if masters == 0 {
        return Err(format!(
            "{} has no /master messages: it is not an mmt run log",
            path.display()
        ));
    }
    Ok(meta)
}

impl Recording {
    /// Reads `path` whole.
    pub fn read(path: &Path) -> Result<Recording, String> {
        let mut topics: BTreeMap<String, Vec<(u64, Value)>> = BTreeMap::new();
        stream(path, |_, topic, t, value| {
            match topics.get_mut(topic) {
                Some(v) => v.push((t, value)),
                None => {
                    topics.insert(topic.to_string(), vec![(t, value)]);
                }
            }
            Ok(())
        })?;
        Ok(Recording { topics })
    }

    fn topic(&self, name: &str) -> &[(u64, Value)] {
        self.topics.get(name).map_or(&[], Vec::as_slice)
    }

    /// The tick-by-tick signals a replay feeds the sites.
    pub fn ticks(&self) -> Result<Vec<RecordedTick>, String> {
        let by_time = |name: &str| -> BTreeMap<u64, &Value> {
            self.topic(name).iter().map(|(t, v)| (*t, v)).collect()
        };
        let (slave, measured, truth) = (
            by_time("/slave"),
            by_time("/force/measured"),
            by_time("/truth"),
        );
        let mut ticks = Vec::with_capacity(self.topic("/master").len());
        for (time, m) in self.topic("/master") {
            // The run's time (a wall-clock log's log_time is UNIX time).
            let run_t = m["t"].as_f64().unwrap_or(*time as f64 * 1e-9);
            let at = |what: &str, e: String| format!("tick at {run_t:.3} s: {what}: {e}");
            let s = slave
                .get(time)
                .ok_or_else(|| at("/slave", "missing".into()))?;
            let f = measured
                .get(time)
                .ok_or_else(|| at("/force/measured", "missing".into()))?;
            let master = MasterState {
                t: num(&m["t"], "t").map_err(|e| at("/master", e))?,
                position: vec3(&m["position"], "position").map_err(|e| at("/master", e))?,
                velocity: vec3(&m["velocity"], "velocity").map_err(|e| {
                    at(
                        "/master",
                        format!("{e} (logs written before mmt recorded the master's velocity cannot be replayed; record the run again)"),
                    )
                })?,
                orientation: Vec3::zeros(),
                clutch: m["clutch"].as_bool().unwrap_or(false),
            };
            let robot = RobotState {
                t: num(&s["robot_t"], "robot_t").map_err(|e| at("/slave", e))?,
                position: vec3(&s["position"], "position").map_err(|e| at("/slave", e))?,
                velocity: vec3(&s["velocity"], "velocity").map_err(|e| at("/slave", e))?,
                wrench: Wrench {
                    force: vec3(&f["force"], "force").map_err(|e| at("/force/measured", e))?,
                    torque: vec3(&f["torque"], "torque").map_err(|e| at("/force/measured", e))?,
                },
            };
            let truth = match truth.get(time) {
                None => None,
                Some(g) => Some(GroundTruth {
                    zone: zone(&g["zone"]).map_err(|e| at("/truth", e))?,
                    object: g["object"].as_u64().map(|o| o as u16),
                    mass: num(&g["mass"], "mass").map_err(|e| at("/truth", e))?,
                    kinetic_friction: num(&g["mu_k"], "mu_k").map_err(|e| at("/truth", e))?,
                    static_friction: num(&g["mu_s"], "mu_s").map_err(|e| at("/truth", e))?,
                }),
            };
            ticks.push(RecordedTick {
                master,
                robot,
                truth,
            });
        }
        Ok(ticks)
    }
}
