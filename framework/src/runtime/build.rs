//! Building both sites from a resolved environment through the registry.

use super::one_site::Elsewhere;
use super::{Labels, LocalRendering, LocalSite, Lockstep, RemoteSite};
use crate::config::{Environment, Gating};
use crate::plugin::{
    DetectorArgs, EstimatorArgs, HapticDriver, LinkArgs, LinkEnds, MapObject, PolicyArgs,
    RobotDriver, Site, SubmodelId,
};
use crate::registry::{
    DetectorFamily, EstimatorFamily, HapticFamily, LinkFamily, PolicyFamily, Registry, RobotFamily,
    SubmodelFamily,
};
use crate::signals::Vec3;

/// Why a run could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildError(pub String);

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BuildError {}

fn err<E: std::fmt::Display>(what: &str) -> impl FnOnce(E) -> BuildError + '_ {
    move |e| BuildError(format!("{what}: {e}"))
}

/// The free-space submodel: the first one no map object is assigned.
pub fn free_submodel(env: &Environment) -> Option<SubmodelId> {
    let assigned: Vec<SubmodelId> = env
        .world
        .map(|id| env.submodel_index(id))
        .iter()
        .map(|m| m.submodel)
        .collect();
    (0..env.system.submodels.len() as SubmodelId).find(|s| !assigned.contains(s))
}

/// The submodel that is right for a ground-truth zone on an object.
pub fn true_submodel(
    env: &Environment,
    zone: crate::plugin::TrueZone,
    object: Option<u16>,
) -> Option<SubmodelId> {
    use crate::plugin::TrueZone;
    match zone {
        TrueZone::Free => free_submodel(env),
        TrueZone::Surface | TrueZone::Cavity => {
            let o = env.world.objects.get(object? as usize)?;
            env.submodel_index(&o.submodel)
        }
        TrueZone::Transition => None,
    }
}

/// What a run's report names ([`crate::report::Names`]): each submodel's id
/// and declared parameters (the submodels are built to read them) and each
/// map object's id.
pub fn report_names(
    env: &Environment,
    registry: &Registry,
) -> Result<crate::report::Names, BuildError> {
    let args = env.submodel_args();
    let submodels = env
        .system
        .submodels
        .iter()
        .map(|s| {
            let model = registry
                .build::<SubmodelFamily>(&s.kind, &s.params, &args)
                .map_err(err(&s.id))?;
            Ok(crate::report::SubmodelNames {
                id: s.id.clone(),
                parameters: model.parameters().to_vec(),
            })
        })
        .collect::<Result<_, BuildError>>()?;
    Ok(crate::report::Names {
        submodels,
        objects: env.world.objects.iter().map(|o| o.id.clone()).collect(),
    })
}

/// "family `id` (kind `k`, <source>)": a plugin named in an error.
fn label<F: crate::registry::Family>(registry: &Registry, id: Option<&str>, kind: &str) -> String {
    let source = registry
        .get::<F>(kind)
        .map_or_else(|| "unregistered".to_string(), |r| r.source.to_string());
    match id {
        Some(id) => format!("{} `{id}` (kind `{kind}`, {source})", F::NAME),
        None => format!("{} `{kind}` ({source})", F::NAME),
    }
}

/// Builds a lockstep run of `env`.
pub fn build(env: &Environment, registry: &Registry) -> Result<Lockstep, BuildError> {
    build_with(env, registry, &mut |haptic| haptic, &mut |robot| robot)
}

/// Like [`build`], with the haptic and robot drivers passed through
/// `wrap_haptic` and `wrap_robot` (to instrument or fault-inject the driver
/// boundary).
pub fn build_with(
    env: &Environment,
    registry: &Registry,
    wrap_haptic: &mut dyn FnMut(Box<dyn HapticDriver>) -> Box<dyn HapticDriver>,
    wrap_robot: &mut dyn FnMut(Box<dyn RobotDriver>) -> Box<dyn RobotDriver>,
) -> Result<Lockstep, BuildError> {
    // Before any driver is configured (a robot's moves to its start).
    registry.map_fits(env).map_err(BuildError)?;
    let rig = env
        .rig
        .as_ref()
        .ok_or_else(|| BuildError("the environment has no rig section".into()))?;
    let haptic = wrap_haptic(
        registry
            .build::<HapticFamily>(&rig.haptic.kind, &rig.haptic.params, &env.haptic_args())
            .map_err(err(&rig.haptic.kind))?,
    );
    let robot = wrap_robot(
        registry
            .build::<RobotFamily>(&rig.robot.kind, &rig.robot.params, &env.robot_args())
            .map_err(err(&rig.robot.kind))?,
    );
    let names = (
        label::<HapticFamily>(registry, None, &rig.haptic.kind),
        label::<RobotFamily>(registry, None, &rig.robot.kind),
    );
    build_given(env, registry, haptic, robot, names)
}

/// Builds a run of `env`'s system (and link) around drivers made elsewhere
/// (a replay of a recording, for instance), named `names` (haptic, robot)
/// in errors; the environment's rig section is not used.
pub fn build_given(
    env: &Environment,
    registry: &Registry,
    haptic: Box<dyn HapticDriver>,
    robot: Box<dyn RobotDriver>,
    names: (String, String),
) -> Result<Lockstep, BuildError> {
    build_parts(env, registry, haptic, robot, names, LinkEnds::Both)
}

/// Builds the one site of `env` this process runs (`mmt run --site`):
/// only that site's driver is built, the other site's is [`Elsewhere`], and
/// the link opens only this site's end. Run it with
/// [`super::run_local_site`] or [`super::run_remote_site`].
pub fn build_site(
    env: &Environment,
    registry: &Registry,
    site: Site,
) -> Result<Lockstep, BuildError> {
    registry.map_fits(env).map_err(BuildError)?;
    let rig = env
        .rig
        .as_ref()
        .ok_or_else(|| BuildError("the environment has no rig section".into()))?;
    let elsewhere = "runs in the other process".to_string();
    match site {
        Site::Local => {
            let haptic = registry
                .build::<HapticFamily>(&rig.haptic.kind, &rig.haptic.params, &env.haptic_args())
                .map_err(err(&rig.haptic.kind))?;
            let names = (
                label::<HapticFamily>(registry, None, &rig.haptic.kind),
                elsewhere,
            );
            build_parts(
                env,
                registry,
                haptic,
                Box::new(Elsewhere),
                names,
                LinkEnds::Local,
            )
        }
        Site::Remote => {
            let robot = registry
                .build::<RobotFamily>(&rig.robot.kind, &rig.robot.params, &env.robot_args())
                .map_err(err(&rig.robot.kind))?;
            let names = (
                elsewhere,
                label::<RobotFamily>(registry, None, &rig.robot.kind),
            );
            build_parts(
                env,
                registry,
                Box::new(Elsewhere),
                robot,
                names,
                LinkEnds::Remote,
            )
        }
    }
}

/// The local site's rendering for `env`: the proxy's coupling resolved from
/// the robot driver's config (never built here, so a local-only process can
/// resolve it too) or as given.
pub fn local_rendering(
    env: &Environment,
    registry: &Registry,
) -> Result<LocalRendering, BuildError> {
    use crate::rendering::{CouplingSource, RenderModel};
    let r = &env.system.rendering;
    let proxy = match r.model {
        RenderModel::Direct => None,
        RenderModel::Proxy {
            coupling: CouplingSource::Given(c),
        } => Some(c),
        RenderModel::Proxy {
            coupling: CouplingSource::FromRobot,
        } => {
            let robot = env.rig.as_ref().map(|rig| &rig.robot);
            let found = robot.and_then(|r| registry.impedance::<RobotFamily>(&r.kind, &r.params));
            Some(found.ok_or_else(|| {
                let which = robot.map_or_else(
                    || "the environment has no rig section".to_string(),
                    |r| {
                        format!(
                            "{} declares no impedance",
                            label::<RobotFamily>(registry, None, &r.kind)
                        )
                    },
                );
                BuildError(format!(
                    "system.rendering: the proxy copies the robot driver's impedance (coupling: FromRobot), but {which}; give it as `model: Proxy(coupling: Given((stiffness: 400.0, damping: 40.0)))`, or render directly with `model: Direct`"
                ))
            })?)
        }
    };
    Ok(LocalRendering {
        proxy,
        gripper_mass: env.world.grasped.gripper_mass,
        max_force_rate: r.max_force_rate,
    })
}

fn build_parts(
    env: &Environment,
    registry: &Registry,
    haptic: Box<dyn HapticDriver>,
    robot: Box<dyn RobotDriver>,
    names: (String, String),
    ends: LinkEnds,
) -> Result<Lockstep, BuildError> {
    let rate = env.run.rate_hz;
    let link = env
        .link
        .as_ref()
        .ok_or_else(|| BuildError("the environment has no link section".into()))?;
    let index = |id: &str| env.submodel_index(id);
    let map: Vec<MapObject> = env.world.map(index);
    let free_submodel = free_submodel(env).ok_or_else(|| {
        BuildError("every submodel is assigned to a map object: none is left for free space".into())
    })?;

    let sub_args = env.submodel_args();
    let build_submodels = || -> Result<Vec<_>, BuildError> {
        env.system
            .submodels
            .iter()
            .map(|s| {
                registry
                    .build::<SubmodelFamily>(&s.kind, &s.params, &sub_args)
                    .map_err(err(&s.id))
            })
            .collect()
    };
    let remote_models = build_submodels()?;
    let local_models = build_submodels()?;
    let mut estimators = Vec::new();
    for (s, model) in env.system.submodels.iter().zip(&remote_models) {
        let args = EstimatorArgs {
            parameters: model.parameters().len(),
            rate_hz: rate,
        };
        let mut per_channel = Vec::new();
        for _ in model.channels() {
            let mut e = registry
                .build::<EstimatorFamily>(
                    &env.system.estimator.kind,
                    &env.system.estimator.params,
                    &args,
                )
                .map_err(err(&format!("estimator of {}", s.id)))?;
            e.reset(model.initial_parameters());
            per_channel.push(e);
        }
        estimators.push(per_channel);
    }
    let det_args = DetectorArgs {
        rate_hz: rate,
        free_submodel,
    };
    let (mut local_detectors, mut remote_detectors) = (Vec::new(), Vec::new());
    let mut detector_sites = Vec::new();
    for d in &env.system.detectors {
        let det = registry
            .build::<DetectorFamily>(&d.kind, &d.params, &det_args)
            .map_err(err(&d.kind))?;
        detector_sites.push((det.site(), label::<DetectorFamily>(registry, None, &d.kind)));
        match det.site() {
            Site::Local => local_detectors.push(det),
            Site::Remote => remote_detectors.push(det),
        }
    }
    let detector_labels = |site: Site| -> Vec<String> {
        detector_sites
            .iter()
            .filter(|(s, _)| *s == site)
            .map(|(_, l)| l.clone())
            .collect()
    };
    let channel_names: Vec<Vec<&'static str>> = remote_models
        .iter()
        .map(|m| m.channels().to_vec())
        .collect();
    if env.system.gating == Gating::Detected && remote_detectors.is_empty() {
        return Err(BuildError(
            "gating Detected needs a remote detector to know which estimator to run".into(),
        ));
    }
    let policy_entry = env
        .system
        .policy
        .as_ref()
        .ok_or_else(|| BuildError("the system has no policy".into()))?;
    let policy_args = PolicyArgs {
        rate_hz: rate,
        map: map.clone(),
        initial: remote_models
            .iter()
            .map(|m| m.initial_parameters().to_vec())
            .collect(),
        channels: remote_models.iter().map(|m| m.channels().len()).collect(),
        parameters: remote_models
            .iter()
            .map(|m| m.parameters().iter().map(|p| p.name).collect())
            .collect(),
        ranges: remote_models
            .iter()
            .map(|m| m.parameters().iter().map(|p| (p.min, p.max)).collect())
            .collect(),
        free_submodel,
        ree_window: env.run.ree_window,
        ree_threshold: env.run.ree_threshold,
        detectors: (local_detectors.len(), remote_detectors.len()),
    };
    let policy = registry
        .build::<PolicyFamily>(&policy_entry.kind, &policy_entry.params, &policy_args)
        .map_err(err(&format!("policy {}", policy_entry.kind)))?;
    let link_kind = link.kind.clone();
    let link = registry
        .build::<LinkFamily>(
            &link.kind,
            &link.params,
            &LinkArgs {
                rate_hz: rate,
                seed: env.run.seed,
                ends,
            },
        )
        .map_err(err(&link.kind))?;
    let start = env
        .scenario
        .as_ref()
        .map_or(Vec3::new(0.35, -0.15, 0.44), |s| Vec3::from(s.start.value));
    let local = LocalSite::new(
        haptic,
        local_models,
        local_detectors,
        policy,
        map.clone(),
        env.run.scaling,
        rate,
        env.run.acceleration_cutoff_hz,
        start,
        local_rendering(env, registry)?,
    );
    let remote = RemoteSite::new(
        robot,
        remote_models,
        estimators,
        remote_detectors,
        map,
        env.system.gating,
        free_submodel,
        rate,
        env.run.acceleration_cutoff_hz,
        start,
        env.run.ree_window,
    );
    let labels = Labels {
        haptic: names.0,
        robot: names.1,
        link: label::<LinkFamily>(registry, None, &link_kind),
        policy: label::<PolicyFamily>(registry, None, &policy_entry.kind),
        submodels: env
            .system
            .submodels
            .iter()
            .map(|s| label::<SubmodelFamily>(registry, Some(&s.id), &s.kind))
            .collect(),
        estimators: env
            .system
            .submodels
            .iter()
            .zip(&channel_names)
            .map(|(s, channels)| {
                let est = label::<EstimatorFamily>(registry, None, &env.system.estimator.kind);
                channels
                    .iter()
                    .map(|c| format!("{est} of submodel `{}`, channel `{c}`", s.id))
                    .collect()
            })
            .collect(),
        local_detectors: detector_labels(Site::Local),
        remote_detectors: detector_labels(Site::Remote),
    };
    Ok(Lockstep::new(local, remote, link, rate)
        .with_labels(labels)
        .with_watchdog(super::Watchdog {
            silence_s: env.run.watchdog_s,
            startup_s: env.run.startup_timeout_s,
        }))
}
