//! The messages of the run log (`log.mcap`), one type per topic: what is
//! written is serialised from these types, and the JSON Schema each channel
//! carries is generated from the same types (schemars), so the schema
//! cannot drift from the data. Every field is required (an absent value is
//! an explicit `null`), vectors have exactly three components, and each
//! field's description gives its unit and frame.

use schemars::JsonSchema;
use serde::Serialize;

/// A 3-vector, x, y, z.
pub type Xyz = [f64; 3];

/// `/master`: the haptic master's handle.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Master {
    /// Run time, s from the start (also the record's `log_time` in virtual time).
    pub t: f64,
    /// Handle position, m, device frame.
    pub position: Xyz,
    /// Handle velocity, m/s, device frame.
    pub velocity: Xyz,
    /// Whether the clutch is held (the master is decoupled from the slave).
    pub clutch: bool,
}

/// `/slave`: the remote robot's grasped object and the local model's virtual object.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Slave {
    /// Run time, s.
    pub t: f64,
    /// The robot's own time stamp of the state, s.
    pub robot_t: f64,
    /// Position of the grasped object's centre, m, world frame.
    pub position: Xyz,
    /// Its velocity, m/s, world frame.
    pub velocity: Xyz,
    /// The local model's virtual (proxy) position, m, world frame.
    pub virtual_position: Xyz,
}

/// `/force/measured`, `/force/rendered`, `/force/device`: a wrench.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Force {
    /// Run time, s.
    pub t: f64,
    /// Force, N, world frame: the interaction force on the object (measured
    /// by the F/T sensor, or rendered by the local model), or the force the
    /// master applied to the hand (`/force/device`, its reaction, clamped).
    pub force: Xyz,
    /// Torque, N·m, world frame, with the same meaning.
    pub torque: Xyz,
}

/// One estimator's estimate, in `/estimates`.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Estimate<'a> {
    /// Index of the submodel in `system.submodels` (the channel's metadata `submodels`).
    pub submodel: u16,
    /// The submodel's regression channel (axis), from 0.
    pub channel: u16,
    /// θ, in the order and units the channel's metadata `parameters` names.
    pub theta: &'a [f64],
    /// The regression's prediction error, N.
    pub error: f64,
}

/// `/estimates`: every estimator that produced an estimate this tick.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Estimates<'a> {
    /// Run time, s.
    pub t: f64,
    /// The estimates.
    pub estimates: Vec<Estimate<'a>>,
}

/// `/detections`: a transition detector's detection.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Detection {
    /// Run time, s.
    pub t: f64,
    /// The site that detected it: `Local` or `Remote`.
    pub site: String,
    /// Index of the detected submodel in `system.submodels`.
    pub submodel: u16,
    /// Index of the map object in `world.objects`, or null (free space).
    pub object: Option<u16>,
    /// The transition (`FreeToSurface`, `SurfaceToFree`, `FreeToCavity`, `CavityToFree`).
    pub transition: String,
    /// Where it was detected, m, world frame.
    pub position: Xyz,
}

/// `/switches`: the local model switched submodel or parameters.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Switch {
    /// Run time, s.
    pub t: f64,
    /// Why: `Detection`, `Update`, `Recall`, … (the switching policy's mode).
    pub mode: String,
    /// Index of the selected submodel in `system.submodels`.
    pub submodel: u16,
    /// θ sent, in the submodel's parameter order (unused entries 0).
    pub theta: [f64; 4],
}

/// `/truth`: the simulator's ground truth.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Truth {
    /// Run time, s.
    pub t: f64,
    /// The zone the object is physically in: `Free`, `Surface`, `Cavity` or `Transition`.
    pub zone: String,
    /// Index of the object touched in `world.objects`, or null.
    pub object: Option<u16>,
    /// The grasped object's true mass, kg.
    pub mass: f64,
    /// True kinetic friction coefficient of the contact (0 in free space).
    pub mu_k: f64,
    /// True static friction coefficient of the contact.
    pub mu_s: f64,
}

/// `/stop`: why a run ended in its safe state.
#[derive(Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Stop<'a> {
    /// Run time, s.
    pub t: f64,
    /// The tick it happened on, from 1.
    pub tick: u64,
    /// The plugin that failed, panicked or was interrupted.
    pub plugin: &'a str,
    /// `panicked`, `fault` or `interrupted`.
    pub cause: &'a str,
    /// What happened, as the terminal says it.
    pub message: &'a str,
    /// The driver's own words (e.g. the robot's error), or null.
    pub detail: Option<&'a str>,
    /// Whether the master's force was set to zero.
    pub master_zeroed: bool,
    /// Where the robot was told to hold, m, world frame, or null.
    pub robot_held: Option<Xyz>,
}

/// The JSON Schema of `T`, as stored in the log: schemars' generated schema
/// with every property required (an `Option` is `null`, never absent).
pub(crate) fn schema<T: JsonSchema>() -> String {
    let mut v = schemars::schema_for!(T).to_value();
    require_all(&mut v);
    v.to_string()
}

/// Marks every property of every object schema in `v` required.
fn require_all(v: &mut serde_json::Value) {
    if let Some(o) = v.as_object_mut() {
        if let Some(props) = o.get("properties").and_then(|p| p.as_object()) {
            let names = props
                .keys()
                .cloned()
                .map(serde_json::Value::String)
                .collect();
            o.insert("required".into(), serde_json::Value::Array(names));
        }
        o.values_mut().for_each(require_all);
    } else if let Some(a) = v.as_array_mut() {
        a.iter_mut().for_each(require_all);
    }
}

/// Every topic of the log and its schema.
pub fn topics() -> [(&'static str, String); 10] {
    [
        ("/master", schema::<Master>()),
        ("/slave", schema::<Slave>()),
        ("/force/measured", schema::<Force>()),
        ("/force/rendered", schema::<Force>()),
        ("/force/device", schema::<Force>()),
        ("/estimates", schema::<Estimates<'_>>()),
        ("/detections", schema::<Detection>()),
        ("/switches", schema::<Switch>()),
        ("/truth", schema::<Truth>()),
        ("/stop", schema::<Stop<'_>>()),
    ]
}
