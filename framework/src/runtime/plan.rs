//! What both sites' builds share, decided once from the environment and
//! the registry before any site is built ([`Plan`]), and why a build fails.

use super::{Culprit, Labels};
use crate::config::{Environment, Gating};
use crate::plugin::{
    DetectorArgs, LinkArgs, LinkEnds, MapObject, ParameterSpec, Site, Submodel, SubmodelId,
    MAX_LEARNED_OBJECTS,
};
use crate::registry::containment::ContainedEnds;
use crate::registry::{
    Contained, DetectorFamily, EstimatorFamily, LinkFamily, PolicyFamily, Registry, SubmodelFamily,
};
use crate::signals::Vec3;

/// Why a run could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// The environment lacks a section the run needs (`rig`, `link`).
    #[error("the environment has no {0} section")]
    MissingSection(&'static str),
    /// The system names no switching policy.
    #[error("the system has no policy")]
    NoPolicy,
    /// Every submodel is assigned to a map object.
    #[error("every submodel is assigned to a map object: none is left for free space")]
    NoFreeSubmodel,
    /// `gating: Detected` without a remote detector to say what is detected.
    #[error("gating Detected needs a remote detector to know which estimator to run")]
    GatingWithoutRemoteDetector,
    /// A map object no submodel fits ([`Registry::map_fits`]).
    #[error("{0}")]
    Map(String),
    /// A plugin could not be built: which one, and its own reason.
    #[error("{what}: {reason}")]
    Plugin {
        /// The plugin, as the environment names it.
        what: String,
        /// Its factory's reason.
        reason: String,
    },
    /// A link plugin did not open an end it was asked for.
    #[error("link `{kind}`: it was asked for {which} of the link and did not open it")]
    MissingLinkEnd {
        /// The link's kind.
        kind: String,
        /// Which end or ends.
        which: &'static str,
    },
    /// The proxy copies an impedance the robot driver does not declare.
    #[error("system.rendering: the proxy copies the robot driver's impedance (coupling: FromRobot), but {0}; give it as `model: Proxy(coupling: Given((stiffness: 400.0, damping: 40.0)))`, or render directly with `model: Direct`")]
    NoImpedance(String),
}

pub(super) fn err<E: std::fmt::Display>(what: &str) -> impl FnOnce(E) -> BuildError + '_ {
    move |e| BuildError::Plugin {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

/// "family `id` (kind `k`, <source>)": a plugin named in an error.
pub(super) fn label<F: crate::registry::Family>(
    registry: &Registry,
    id: Option<&str>,
    kind: &str,
) -> String {
    let source = registry
        .get::<F>(kind)
        .map_or_else(|| "unregistered".to_string(), |r| r.source.to_string());
    match id {
        Some(id) => format!("{} `{id}` (kind `{kind}`, {source})", F::NAME),
        None => format!("{} `{kind}` ({source})", F::NAME),
    }
}

/// What a submodel declares of itself, read once when a run is built.
#[derive(Clone, Debug, Default)]
pub(crate) struct Declared {
    /// Its parameters, in θ's order.
    pub parameters: Vec<ParameterSpec>,
    /// θ₀.
    pub initial: Vec<f64>,
    /// Its channels' names.
    pub channels: Vec<&'static str>,
}

/// Each submodel of `env` built and read once for what it declares.
pub(super) fn declared(
    env: &Environment,
    registry: &Registry,
) -> Result<Vec<Declared>, BuildError> {
    Ok(submodels(env, registry)?
        .iter()
        .map(|m| {
            m.read(Declared::default(), |m| Declared {
                parameters: m.parameters().to_vec(),
                initial: m.initial_parameters().to_vec(),
                channels: m.channels().to_vec(),
            })
        })
        .collect())
}

/// Each submodel of `env`, built.
pub(super) fn submodels(
    env: &Environment,
    registry: &Registry,
) -> Result<Vec<Contained<dyn Submodel>>, BuildError> {
    let args = env.submodel_args();
    (env.system.submodels.iter())
        .map(|s| (registry.build::<SubmodelFamily>(&s.kind, &s.params, &args)).map_err(err(&s.id)))
        .collect()
}

/// What both sites' builds share: the map, the free submodel, the start,
/// which site each detector watches and what each submodel declares.
pub(crate) struct Plan {
    pub map: Vec<MapObject>,
    /// Every object id the map can hold is below this.
    pub map_capacity: usize,
    /// The remote site's map learner, if the map is learned.
    pub learner: Option<crate::mapping::LearnerArgs>,
    pub free_submodel: SubmodelId,
    /// Where the robot starts, world frame, m.
    pub start: Vec3,
    detector_sites: Vec<Site>,
    pub declared: Vec<Declared>,
}

impl Plan {
    pub(super) fn of(env: &Environment, registry: &Registry) -> Result<Plan, BuildError> {
        if env.link.is_none() {
            return Err(BuildError::MissingSection("link"));
        }
        let map: Vec<MapObject> =
            (env.system.map).prior(&env.world, env.run.seed, |id| env.submodel_index(id));
        let index = |id: &str| {
            env.submodel_index(id)
                .ok_or_else(|| BuildError::Map(format!("system.map.learn: no submodel `{id}`")))
        };
        let learner = (env.system.map.learn.as_ref()).map(|l| {
            Ok(crate::mapping::LearnerArgs {
                prior: map.clone(),
                surface: index(&l.surface)?,
                cavity: l.cavity.as_deref().map(index).transpose()?,
                contact_force: l.contact_force,
                debounce: l.debounce,
                margin: l.margin,
                correction: l.correction,
                gripper_mass: env.world.grasped.gripper_mass,
            })
        });
        let learner = learner.transpose()?;
        let learned_room = learner.as_ref().map_or(0, |_| MAX_LEARNED_OBJECTS);
        let mut plan = Plan {
            map_capacity: map.len() + learned_room,
            map,
            learner,
            free_submodel: env.free_submodel().ok_or(BuildError::NoFreeSubmodel)?,
            start: (env.scenario.as_ref())
                .map_or(Vec3::new(0.35, -0.15, 0.44), |s| Vec3::from(s.start.value)),
            detector_sites: Vec::new(),
            declared: declared(env, registry)?,
        };
        for d in &env.system.detectors {
            let det = registry
                .build::<DetectorFamily>(&d.kind, &d.params, &plan.detector_args(env))
                .map_err(err(&d.kind))?;
            plan.detector_sites
                .push(det.read(Site::Local, |d| d.site()));
        }
        if env.system.gating == Gating::Detected && !plan.detector_sites.contains(&Site::Remote) {
            return Err(BuildError::GatingWithoutRemoteDetector);
        }
        Ok(plan)
    }

    pub(super) fn detector_args(&self, env: &Environment) -> DetectorArgs {
        DetectorArgs {
            rate_hz: env.run.rate_hz,
            free_submodel: self.free_submodel,
        }
    }

    /// The detectors of `env` that watch `site`, as given to `each`.
    pub(super) fn on<'a, T>(
        &'a self,
        env: &'a Environment,
        site: Site,
        each: impl FnMut(&'a crate::config::PluginEntry) -> T + 'a,
    ) -> impl Iterator<Item = T> + 'a {
        (env.system.detectors.iter().zip(&self.detector_sites))
            .filter(move |(_, s)| **s == site)
            .map(|(d, _)| d)
            .map(each)
    }

    /// The detectors that watch `site`, built.
    pub(super) fn detectors(
        &self,
        env: &Environment,
        registry: &Registry,
        site: Site,
    ) -> Result<Vec<Contained<dyn crate::plugin::Detector>>, BuildError> {
        let args = self.detector_args(env);
        self.on(env, site, |d| {
            (registry.build::<DetectorFamily>(&d.kind, &d.params, &args)).map_err(err(&d.kind))
        })
        .collect()
    }

    /// The link's ends this process runs, and whether it runs on the wall
    /// clock.
    pub(super) fn link(
        &self,
        env: &Environment,
        registry: &Registry,
        ends: LinkEnds,
    ) -> Result<ContainedEnds, BuildError> {
        let link = (env.link.as_ref()).ok_or(BuildError::MissingSection("link"))?;
        let args = LinkArgs {
            rate_hz: env.run.rate_hz,
            seed: env.run.seed,
            ends,
        };
        (registry.build::<LinkFamily>(&link.kind, &link.params, &args))
            .and_then(Contained::into_ends)
            .map_err(err(&link.kind))
    }

    /// The run's plugins named for its errors; `names` are the drivers'.
    pub(super) fn labels(
        &self,
        env: &Environment,
        registry: &Registry,
        names: (String, String),
    ) -> Labels {
        let link_kind = env.link.as_ref().map_or("", |l| l.kind.as_str());
        let policy_kind = env.system.policy.as_ref().map_or("", |p| p.kind.as_str());
        let link = label::<LinkFamily>(registry, None, link_kind);
        let policy = label::<PolicyFamily>(registry, None, policy_kind);
        let mut labels = vec![
            (Culprit::Haptic, names.0),
            (Culprit::Robot, names.1),
            (Culprit::Link, link),
            (Culprit::Policy, policy),
        ];
        let estimator = label::<EstimatorFamily>(registry, None, &env.system.estimator.kind);
        for (i, (s, d)) in env.system.submodels.iter().zip(&self.declared).enumerate() {
            let submodel = label::<SubmodelFamily>(registry, Some(&s.id), &s.kind);
            labels.push((
                Culprit::LocalSubmodel(i),
                format!("{submodel} on the local site"),
            ));
            labels.push((
                Culprit::RemoteSubmodel(i),
                format!("{submodel} on the remote site"),
            ));
            for (c, channel) in d.channels.iter().enumerate() {
                let name = format!("{estimator} of submodel `{}`, channel `{channel}`", s.id);
                labels.push((Culprit::Estimator(i, c), name));
            }
        }
        for (site, culprit) in [
            (Site::Local, Culprit::LocalDetector as fn(usize) -> Culprit),
            (Site::Remote, Culprit::RemoteDetector),
        ] {
            let detectors = self.on(env, site, |d| {
                label::<DetectorFamily>(registry, None, &d.kind)
            });
            labels.extend(detectors.enumerate().map(|(i, l)| (culprit(i), l)));
        }
        Labels(labels)
    }
}
