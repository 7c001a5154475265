//! Provenance: what produced a run and from which inputs, so that a log or
//! a report found on its own says how to make it again (the same in
//! `report.json` and in `log.mcap`'s metadata).

use crate::config::Environment;
use crate::registry::{
    DetectorFamily, EstimatorFamily, Family, HapticFamily, LinkFamily, PolicyFamily, Registry,
    RobotFamily, SubmodelFamily,
};
use serde::{Deserialize, Serialize};

/// One plugin a run used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PluginUse {
    /// Family, e.g. `"submodel"`.
    pub family: String,
    /// The id it has in the environment (submodels), else the kind.
    pub id: String,
    /// Registered kind.
    pub kind: String,
    /// Where the kind came from: `builtin (crate)` or the shared object's
    /// path and crate.
    pub source: String,
}

/// Every plugin `env` uses, in the order of its sections (submodels,
/// estimator, detectors, policy, rig, link), with where each kind came
/// from in `registry`.
pub fn plugins_used(env: &Environment, registry: &Registry) -> Vec<PluginUse> {
    fn one<F: Family>(registry: &Registry, id: &str, kind: &str) -> PluginUse {
        PluginUse {
            family: F::NAME.to_string(),
            id: id.to_string(),
            kind: kind.to_string(),
            source: registry
                .get::<F>(kind)
                .map_or_else(|| "unregistered".into(), |r| r.source.to_string()),
        }
    }
    let mut v = Vec::new();
    for s in &env.system.submodels {
        v.push(one::<SubmodelFamily>(registry, &s.id, &s.kind));
    }
    let e = &env.system.estimator.kind;
    v.push(one::<EstimatorFamily>(registry, e, e));
    for d in &env.system.detectors {
        v.push(one::<DetectorFamily>(registry, &d.kind, &d.kind));
    }
    if let Some(p) = &env.system.policy {
        v.push(one::<PolicyFamily>(registry, &p.kind, &p.kind));
    }
    if let Some(rig) = &env.rig {
        let (h, r) = (&rig.haptic.kind, &rig.robot.kind);
        v.push(one::<HapticFamily>(registry, h, h));
        v.push(one::<RobotFamily>(registry, r, r));
    }
    if let Some(l) = &env.link {
        v.push(one::<LinkFamily>(registry, &l.kind, &l.kind));
    }
    v
}

/// What produced a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The `mmt` version (Cargo's).
    pub mmt_version: String,
    /// The git commit `mmt` was built from (`unknown` outside a checkout;
    /// `-dirty` appended when the work tree had changes).
    pub git_commit: String,
    /// The environment file run, as given.
    pub environment: String,
    /// Every environment file loaded, the run's first, then its includes
    /// in the order they were read.
    pub files: Vec<String>,
    /// `run.seed` (after `--seed`).
    pub seed: u64,
    /// `run.rate_hz`, Hz.
    pub rate_hz: f64,
    /// Wall-clock start of the run, ns since the UNIX epoch.
    pub started_unix_ns: u64,
    /// Every plugin the run used and its source.
    pub plugins: Vec<PluginUse>,
    /// A replay's recording: what its drivers played back (none for a
    /// run of a rig).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recording: Option<RecordingUse>,
}

/// The recording a replay played back through the environment's system.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordingUse {
    /// The log replayed, as given.
    pub path: String,
    /// Its SHA-256, hexadecimal: the same file, not only the same name.
    pub sha256: String,
    /// Its tick records.
    pub ticks: usize,
}
