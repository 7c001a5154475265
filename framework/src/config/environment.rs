//! The resolved environment: every section present, every plugin's params
//! with defaults filled in. It prints back as RON that loads to the same value.

use crate::check;
use crate::params::span::{RawParams, Spanned};
use crate::plugin::{SubmodelId, TrueZone};
use crate::world::scenario::Scenario;
use crate::world::{Friction, Grasped, Shape, World};
use serde::{Deserialize, Serialize, Serializer};
use std::path::PathBuf;

/// A whole run, as declared by an environment file and its includes.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename = "Environment")]
pub struct Environment {
    /// Shared-object plugins loaded for this run (absolute paths).
    pub plugins: Vec<PathBuf>,
    /// The remote world.
    pub world: World,
    /// The MMT system: submodels, estimator, gating, detectors, policy.
    pub system: System,
    /// The drivers; `None` until the rig section is given.
    pub rig: Option<Rig>,
    /// The link between the sites; `None` until given.
    pub link: Option<PluginEntry>,
    /// What a scripted operator does; `None` for a human at the master.
    pub scenario: Option<Scenario>,
    /// Run settings.
    pub run: RunSettings,
}

/// The MMT system section (§5): the reactive and proactive systems differ here only.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct System {
    /// Submodels, each with a unique id.
    pub submodels: Vec<SubmodelEntry>,
    /// The estimator used for every submodel channel.
    pub estimator: PluginEntry,
    /// Which estimators run (design §3).
    pub gating: Gating,
    /// Transition detectors.
    pub detectors: Vec<PluginEntry>,
    /// The switching policy.
    pub policy: Option<PluginEntry>,
    /// How the local model renders the selection (design §10).
    pub rendering: crate::rendering::Rendering,
    /// Where the map comes from, and whether the remote site learns it
    /// ([`crate::mapping`]).
    pub map: crate::mapping::MapConfig,
}

/// A submodel of the system.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SubmodelEntry {
    /// Unique id, referenced by world objects.
    pub id: String,
    /// Registered kind.
    pub kind: String,
    /// Resolved params as RON.
    #[serde(serialize_with = "raw_ron")]
    pub params: String,
}

/// Any other plugin entry.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PluginEntry {
    /// Registered kind.
    pub kind: String,
    /// Resolved params as RON.
    #[serde(serialize_with = "raw_ron")]
    pub params: String,
}

/// The two drivers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Rig {
    /// Haptic master driver.
    pub haptic: PluginEntry,
    /// Robot driver.
    pub robot: PluginEntry,
}

/// Estimator gating, a remote-site setting (design §3).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub enum Gating {
    /// Every estimator always runs (the reactive system, §5.2.3).
    #[default]
    All,
    /// Only the estimator of the remotely detected submodel runs, and shared
    /// parameters are handed over (the proactive system, §5.3.6).
    Detected,
}

/// Run settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RunSettings {
    /// Tick rate of both sites, Hz.
    #[serde(deserialize_with = "check::tick_rate")]
    pub rate_hz: f64,
    /// Seed of every random process (noise, jitter, loss).
    pub seed: u64,
    /// Teleoperation scaling from master to slave position, slave metres
    /// per master metre (the clutch covers larger travel, §6.1).
    #[serde(deserialize_with = "check::scaling")]
    pub scaling: f64,
    /// Cut-off of the velocity low-pass filter before differentiation, Hz
    /// (Appendix A.1 used 1 Hz, which lags the acceleration by about
    /// 0.16 s; the default is 20 Hz).
    #[serde(deserialize_with = "check::positive")]
    pub acceleration_cutoff_hz: f64,
    /// Window N of the REE criterion used to score convergence, samples
    /// (§6.4.1: N = 100 at 1 kHz).
    #[serde(deserialize_with = "check::at_least_one")]
    pub ree_window: usize,
    /// REE threshold of the convergence score, as a fraction (§6.4.1: 1 %).
    #[serde(deserialize_with = "check::fraction_open")]
    pub ree_threshold: f64,
    /// Watchdog: once reports flow, a gap longer than this with no report
    /// from the remote site puts the rig in its safe state, s.
    #[serde(deserialize_with = "check::positive")]
    pub watchdog_s: f64,
    /// Watchdog at start: the first report must arrive within this, s.
    #[serde(deserialize_with = "check::positive")]
    pub startup_timeout_s: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings {
            rate_hz: 1000.0,
            seed: 1,
            scaling: 1.0,
            acceleration_cutoff_hz: 20.0,
            ree_window: 100,
            ree_threshold: 0.01,
            watchdog_s: 0.5,
            startup_timeout_s: 5.0,
        }
    }
}

fn raw_ron<S: Serializer>(text: &str, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::Error as _;
    ron::value::RawValue::from_ron(text)
        .map_err(|e| S::Error::custom(e.to_string()))?
        .serialize(s)
}

impl Environment {
    /// The environment as RON that loads back to the same value.
    pub fn to_ron(&self) -> String {
        // Struct names are left out: the document types that read it back are
        // named differently, and RON checks names that are present.
        let pretty =
            ron::ser::PrettyConfig::new().extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        ron::ser::to_string_pretty(self, pretty).expect("an environment always serializes")
    }

    /// What the haptic driver is built with.
    pub fn haptic_args(&self) -> crate::plugin::HapticArgs {
        crate::plugin::HapticArgs {
            rate_hz: self.run.rate_hz,
            seed: self.run.seed,
            scaling: self.run.scaling,
            rig: self.rig_args(),
        }
    }

    /// What the robot driver is built with (the sensor noise gets its own stream).
    pub fn robot_args(&self) -> crate::plugin::RobotArgs {
        crate::plugin::RobotArgs {
            rate_hz: self.run.rate_hz,
            seed: self
                .run
                .seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(1),
            start: self
                .scenario
                .as_ref()
                .map(|s| crate::signals::Vec3::from(s.start.value)),
            rig: self.rig_args(),
        }
    }

    /// What a simulated driver plays in: the world and the scenario.
    fn rig_args(&self) -> crate::plugin::RigArgs {
        crate::plugin::RigArgs {
            world: self.world.clone(),
            scenario: self.scenario.clone(),
        }
    }

    /// Index of a submodel id in `system.submodels`.
    pub fn submodel_index(&self, id: &str) -> Option<u16> {
        self.system
            .submodels
            .iter()
            .position(|s| s.id == id)
            .map(|i| i as u16)
    }

    /// The free-space submodel: the first one no map object is assigned.
    pub fn free_submodel(&self) -> Option<SubmodelId> {
        let map = self.world.map(|id| self.submodel_index(id));
        let assigned: Vec<SubmodelId> = map.iter().map(|m| m.submodel).collect();
        (0..self.system.submodels.len() as SubmodelId).find(|s| !assigned.contains(s))
    }

    /// The submodel that is right for a ground-truth zone on an object.
    pub fn true_submodel(&self, zone: TrueZone, object: Option<u16>) -> Option<SubmodelId> {
        match zone {
            TrueZone::Free => self.free_submodel(),
            TrueZone::Surface | TrueZone::Cavity => {
                let o = self.world.objects.get(object? as usize)?;
                self.submodel_index(&o.submodel)
            }
            TrueZone::Transition => None,
        }
    }

    /// What every submodel of this environment is built with: the run's
    /// rate and the world's gripper mass.
    pub fn submodel_args(&self) -> crate::plugin::SubmodelArgs {
        crate::plugin::SubmodelArgs {
            rate_hz: self.run.rate_hz,
            gripper_mass: self.world.grasped.gripper_mass,
        }
    }
}

// ---- The document types: one file as written, with locations. ----

/// An environment file: its sections, each optional in one file and merged
/// over the files it includes, field by field (lists whole).
#[derive(Deserialize, schemars::JsonSchema)]
#[serde(rename = "Environment", deny_unknown_fields)]
pub(crate) struct EnvironmentDoc {
    /// Files applied first, in order, paths relative to this file.
    #[serde(default)]
    pub include: Vec<Spanned<String>>,
    /// Plugin shared objects (or cargo library crates) to load, paths
    /// relative to this file.
    #[serde(default)]
    pub plugins: Vec<Spanned<String>>,
    /// The remote environment: fixed objects, the grasped object.
    pub world: Option<WorldDoc>,
    /// Submodels, estimator, detectors, switching policy and rendering.
    pub system: Option<SystemDoc>,
    /// The haptic and robot drivers.
    pub rig: Option<RigDoc>,
    /// The link between the sites (a plugin entry, e.g. `delay`, `zenoh`).
    pub link: Option<EntryDoc>,
    /// The scripted operator's task (the simulated rig).
    pub scenario: Option<ScenarioDoc>,
    /// Rate, seed and the run's other settings.
    pub run: Option<RunSettings>,
}

/// A scenario as one file writes it: any of its fields, merged over the
/// included file's (`start`, the `operator` field by field, `steps` whole).
#[derive(Deserialize, schemars::JsonSchema)]
#[serde(rename = "Scenario", deny_unknown_fields)]
pub(crate) struct ScenarioDoc {
    /// The grasped object's centre at the start, m, world frame.
    pub start: Option<Spanned<[f64; 3]>>,
    /// How the operator's hand behaves.
    #[serde(default)]
    pub operator: crate::world::scenario::Operator,
    /// The actions, in order.
    pub steps: Option<Vec<Spanned<crate::world::scenario::Action>>>,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(rename = "World", deny_unknown_fields)]
/// The remote world (design §6-§7).
pub(crate) struct WorldDoc {
    /// Fixed objects: surfaces (tables, walls, slopes) and blocks with a pocket.
    #[serde(default)]
    pub objects: Vec<ObjectDoc>,
    /// The object held by the gripper.
    #[serde(default)]
    pub grasped: Grasped,
    /// Radius around the robot base the object's centre can reach, m.
    #[serde(default = "default_reach", deserialize_with = "check::positive")]
    pub robot_reach: f64,
}

fn default_reach() -> f64 {
    crate::world::FRANKA_REACH
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(rename = "Object", deny_unknown_fields)]
/// A fixed object of the world.
pub(crate) struct ObjectDoc {
    /// Unique name.
    pub id: Spanned<String>,
    /// Id of the submodel (in `system.submodels`) assigned to it.
    pub submodel: Spanned<String>,
    /// Geometry, world frame, m.
    pub shape: Shape,
    /// True contact friction (for the simulator and for scoring).
    #[serde(default)]
    pub friction: Friction,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(rename = "System", deny_unknown_fields)]
/// The MMT system: what the runtime identifies and renders with.
pub(crate) struct SystemDoc {
    // Optional in one file, so that a later file can override part of a
    // system; the merged system must have both (the loader says so).
    /// The submodels, the first free space (`mmt plugins` lists the kinds).
    #[serde(default)]
    pub submodels: Option<Vec<SubmodelDoc>>,
    /// The estimator run per submodel channel (e.g. `rls`).
    #[serde(default)]
    pub estimator: Option<EntryDoc>,
    /// Which estimators run on the remote site.
    #[serde(default)]
    pub gating: Gating,
    /// Transition detectors (local and remote).
    #[serde(default)]
    pub detectors: Vec<EntryDoc>,
    /// The switching policy (e.g. `model_manager`, `ree_selector`).
    pub policy: Option<EntryDoc>,
    /// How the selection is rendered on the master.
    #[serde(default)]
    pub rendering: crate::rendering::Rendering,
    /// The map: given (the world's), with errors, or learned from touch.
    #[serde(default)]
    pub map: crate::mapping::MapConfig,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(rename = "Submodel", deny_unknown_fields)]
/// A submodel of the system.
pub(crate) struct SubmodelDoc {
    /// Its id, which world objects name.
    pub id: Spanned<String>,
    /// The submodel kind (a registered plugin, `mmt plugins`).
    pub kind: Spanned<String>,
    /// The kind's parameters (`mmt plugins` lists them with units and defaults).
    pub params: Option<RawParams>,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(rename = "Plugin", deny_unknown_fields)]
/// A plugin of a family: its kind and parameters.
pub(crate) struct EntryDoc {
    /// The plugin kind (`mmt plugins` lists them).
    pub kind: Spanned<String>,
    /// The kind's parameters (`mmt plugins` lists them with units and defaults).
    pub params: Option<RawParams>,
    /// The `params` of the same kind in earlier files, which `params`
    /// overrides field by field (earliest first).
    #[serde(skip)]
    pub earlier: Vec<RawParams>,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(rename = "Rig", deny_unknown_fields)]
/// The rig's drivers.
pub(crate) struct RigDoc {
    /// The haptic master's driver (e.g. `sim_omega6`, `omega6`).
    #[serde(default)]
    pub haptic: Option<EntryDoc>,
    /// The robot's driver (e.g. `sim_franka`, `franka`).
    #[serde(default)]
    pub robot: Option<EntryDoc>,
}

// ---- How a later file's sections are laid over earlier ones
// (super::overlay). ----

use super::overlay::{overlay_entry, overlay_option, take, Entry, Origins, Overlay, Written};

impl Entry for EntryDoc {
    fn kind(&self) -> &Spanned<String> {
        &self.kind
    }
    fn params_mut(&mut self) -> (&mut Option<RawParams>, &mut Vec<RawParams>) {
        (&mut self.params, &mut self.earlier)
    }
}

impl Overlay for EntryDoc {
    fn overlay(&mut self, later: Self, w: Written<'_>, o: &mut Origins, path: &str) {
        overlay_entry(self, later, w, o, path);
    }
}

impl Overlay for WorldDoc {
    fn overlay(&mut self, later: Self, w: Written<'_>, _: &mut Origins, _: &str) {
        take(&mut self.objects, later.objects, w, "objects");
        // Destructured, so that a field added to `Grasped` must be merged.
        let crate::world::Grasped {
            size,
            mass,
            gripper_mass,
        } = later.grasped;
        let g = w.get("grasped");
        take(&mut self.grasped.size, size, g, "size");
        take(&mut self.grasped.mass, mass, g, "mass");
        take(
            &mut self.grasped.gripper_mass,
            gripper_mass,
            g,
            "gripper_mass",
        );
        take(&mut self.robot_reach, later.robot_reach, w, "robot_reach");
    }
}

impl Overlay for SystemDoc {
    fn overlay(&mut self, later: Self, w: Written<'_>, o: &mut Origins, path: &str) {
        take(&mut self.submodels, later.submodels, w, "submodels");
        let estimator = w.get("estimator");
        let at = format!("{path}.estimator");
        overlay_option(&mut self.estimator, later.estimator, estimator, o, &at);
        take(&mut self.gating, later.gating, w, "gating");
        take(&mut self.detectors, later.detectors, w, "detectors");
        let at = format!("{path}.policy");
        overlay_option(&mut self.policy, later.policy, w.get("policy"), o, &at);
        if w.has("rendering") {
            o.clear(&format!("{path}.rendering"));
            self.rendering = later.rendering;
        }
        if w.has("map") {
            o.clear(&format!("{path}.map"));
            self.map = later.map;
        }
    }
}

impl Overlay for RigDoc {
    fn overlay(&mut self, later: Self, w: Written<'_>, o: &mut Origins, path: &str) {
        let at = format!("{path}.haptic");
        overlay_option(&mut self.haptic, later.haptic, w.get("haptic"), o, &at);
        let at = format!("{path}.robot");
        overlay_option(&mut self.robot, later.robot, w.get("robot"), o, &at);
    }
}

impl Overlay for ScenarioDoc {
    fn overlay(&mut self, later: Self, w: Written<'_>, _: &mut Origins, _: &str) {
        take(&mut self.start, later.start, w, "start");
        // Destructured, so that a field added to `Operator` must be merged.
        let crate::world::scenario::Operator {
            speed,
            hand_stiffness,
            hand_damping,
            press_stiffness,
            clutch_at,
            clutch_time,
        } = later.operator;
        let (op, w_op) = (&mut self.operator, w.get("operator"));
        take(&mut op.speed, speed, w_op, "speed");
        take(
            &mut op.hand_stiffness,
            hand_stiffness,
            w_op,
            "hand_stiffness",
        );
        take(&mut op.hand_damping, hand_damping, w_op, "hand_damping");
        take(
            &mut op.press_stiffness,
            press_stiffness,
            w_op,
            "press_stiffness",
        );
        take(&mut op.clutch_at, clutch_at, w_op, "clutch_at");
        take(&mut op.clutch_time, clutch_time, w_op, "clutch_time");
        take(&mut self.steps, later.steps, w, "steps");
    }
}

impl Overlay for RunSettings {
    fn overlay(&mut self, later: Self, w: Written<'_>, _: &mut Origins, _: &str) {
        // Destructured, so that a field added to `RunSettings` must be merged.
        let RunSettings {
            rate_hz,
            seed,
            scaling,
            acceleration_cutoff_hz,
            ree_window,
            ree_threshold,
            watchdog_s,
            startup_timeout_s,
        } = later;
        take(&mut self.rate_hz, rate_hz, w, "rate_hz");
        take(&mut self.seed, seed, w, "seed");
        take(&mut self.scaling, scaling, w, "scaling");
        let cutoff = &mut self.acceleration_cutoff_hz;
        take(cutoff, acceleration_cutoff_hz, w, "acceleration_cutoff_hz");
        take(&mut self.ree_window, ree_window, w, "ree_window");
        take(&mut self.ree_threshold, ree_threshold, w, "ree_threshold");
        take(&mut self.watchdog_s, watchdog_s, w, "watchdog_s");
        let startup = &mut self.startup_timeout_s;
        take(startup, startup_timeout_s, w, "startup_timeout_s");
    }
}

/// The JSON Schema of an environment file (`mmt schema`): every section and
/// field with its documentation and units, generated from the types the
/// loader reads. An environment file is RON, whose structs, tuples and
/// enum variants (`Surface(…)`) have no JSON form of their own; the schema
/// documents the fields and is what an editor's RON support or a
/// generator of environment files can check names and types against.
pub fn environment_schema() -> schemars::Schema {
    schemars::schema_for!(EnvironmentDoc)
}
