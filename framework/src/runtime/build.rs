//! Building both sites from a resolved environment through the registry.

use super::{
    BothSites, Culprit, Labels, LocalEnd, LocalRendering, LocalSite, RemoteEnd, RemoteSite,
};
use crate::config::{Environment, Gating};
use crate::plugin::{
    DetectorArgs, EstimatorArgs, HapticDriver, LinkArgs, LinkEnds, MapObject, ParameterSpec,
    PolicyArgs, RobotDriver, Site, Submodel, SubmodelId, MAX_LEARNED_OBJECTS,
};
use crate::registry::containment::{self, ContainedEnds};
use crate::registry::{
    Contained, DetectorFamily, EstimatorFamily, HapticFamily, LinkFamily, PolicyFamily, Registry,
    RobotFamily, SubmodelFamily,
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

fn err<E: std::fmt::Display>(what: &str) -> impl FnOnce(E) -> BuildError + '_ {
    move |e| BuildError::Plugin {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

/// What a run's report names ([`crate::report::Names`]): each submodel's id
/// and declared parameters (the submodels are built to read them) and each
/// map object's id.
pub fn report_names(
    env: &Environment,
    registry: &Registry,
) -> Result<crate::report::Names, BuildError> {
    let submodels = env.system.submodels.iter().zip(declared(env, registry)?);
    Ok(crate::report::Names {
        submodels: submodels
            .map(|(s, d)| crate::report::SubmodelNames {
                id: s.id.clone(),
                parameters: d.parameters,
            })
            .collect(),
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
pub fn build(env: &Environment, registry: &Registry) -> Result<BothSites, BuildError> {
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
) -> Result<BothSites, BuildError> {
    let rig = rig_of(env, registry)?;
    let (haptic, haptic_name) = driver::<HapticFamily>(registry, &rig.haptic, &env.haptic_args())?;
    let (robot, robot_name) = driver::<RobotFamily>(registry, &rig.robot, &env.robot_args())?;
    let (haptic, robot) = (haptic.wrap(wrap_haptic), robot.wrap(wrap_robot));
    build_both(env, registry, haptic, robot, (haptic_name, robot_name))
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
) -> Result<BothSites, BuildError> {
    // Made by the host: caught by the host's own std.
    fn host<T: ?Sized>(driver: Box<T>) -> Contained<T> {
        Contained::new(driver, containment::catch)
            .native()
            .releasing()
    }
    build_both(env, registry, host(haptic), host(robot), names)
}

fn build_both(
    env: &Environment,
    registry: &Registry,
    haptic: Contained<dyn HapticDriver>,
    robot: Contained<dyn RobotDriver>,
    names: (String, String),
) -> Result<BothSites, BuildError> {
    let plan = Plan::of(env, registry)?;
    let remote = plan.remote(env, registry, robot)?;
    let local = plan.local(env, registry, haptic)?;
    let ends = plan.link(env, registry, LinkEnds::Both)?;
    let (Some(local_link), Some(remote_link)) = (ends.local, ends.remote) else {
        return Err(missing_end(env, "both ends"));
    };
    let (labels, watchdog) = (plan.labels(env, registry, names), plan.watchdog(env));
    let remote = RemoteEnd::new(remote, remote_link, labels.clone(), None);
    let local = LocalEnd::new(local, local_link, ends.wall_clock, labels, watchdog);
    Ok(BothSites::new(local, remote, env.run.rate_hz))
}

/// What names the driver of the site another process runs.
const ELSEWHERE: &str = "runs in the other process";

/// Builds the local site of `env` for a process of its own (`mmt run
/// --site local`): the haptic driver, the local model and policy, and the
/// link's local end; the robot's site is another process's. Run it with
/// [`super::run_local_site`].
pub fn build_local_site(env: &Environment, registry: &Registry) -> Result<LocalEnd, BuildError> {
    let rig = rig_of(env, registry)?;
    let (haptic, name) = driver::<HapticFamily>(registry, &rig.haptic, &env.haptic_args())?;
    let plan = Plan::of(env, registry)?;
    let site = plan.local(env, registry, haptic)?;
    let ends = plan.link(env, registry, LinkEnds::Local)?;
    let link = (ends.local).ok_or_else(|| missing_end(env, "the local end"))?;
    let labels = plan.labels(env, registry, (name, ELSEWHERE.to_string()));
    let watchdog = plan.watchdog(env);
    Ok(LocalEnd::new(site, link, ends.wall_clock, labels, watchdog))
}

/// Builds the remote site of `env` for a process of its own (`mmt run
/// --site remote`): the robot driver, the estimators and remote detectors,
/// and the link's remote end. Run it with [`super::run_remote_site`].
pub fn build_remote_site(env: &Environment, registry: &Registry) -> Result<RemoteEnd, BuildError> {
    let rig = rig_of(env, registry)?;
    let (robot, name) = driver::<RobotFamily>(registry, &rig.robot, &env.robot_args())?;
    let plan = Plan::of(env, registry)?;
    let site = plan.remote(env, registry, robot)?;
    let ends = plan.link(env, registry, LinkEnds::Remote)?;
    let link = (ends.remote).ok_or_else(|| missing_end(env, "the remote end"))?;
    let labels = plan.labels(env, registry, (ELSEWHERE.to_string(), name));
    Ok(RemoteEnd::new(site, link, labels, Some(plan.watchdog(env))))
}

/// A link plugin that did not open an end it was asked for.
fn missing_end(env: &Environment, which: &'static str) -> BuildError {
    let kind = env.link.as_ref().map_or("", |l| l.kind.as_str());
    BuildError::MissingLinkEnd {
        kind: kind.to_string(),
        which,
    }
}

/// The rig section, once the map is known to fit the submodels (checked
/// before any driver is configured: a robot moves to its start then).
fn rig_of<'a>(
    env: &'a Environment,
    registry: &Registry,
) -> Result<&'a crate::config::Rig, BuildError> {
    registry.map_fits(env).map_err(BuildError::Map)?;
    env.rig.as_ref().ok_or(BuildError::MissingSection("rig"))
}

/// A rig driver of family `F`, built, and its name for errors.
fn driver<F: crate::registry::Family>(
    registry: &Registry,
    entry: &crate::config::PluginEntry,
    args: &F::Args,
) -> Result<(Contained<F::Object>, String), BuildError> {
    let driver = registry
        .build::<F>(&entry.kind, &entry.params, args)
        .map_err(err(&entry.kind))?;
    Ok((driver, label::<F>(registry, None, &entry.kind)))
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
                BuildError::NoImpedance(robot.map_or_else(
                    || "the environment has no rig section".to_string(),
                    |r| {
                        let robot = label::<RobotFamily>(registry, None, &r.kind);
                        format!("{robot} declares no impedance")
                    },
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
fn declared(env: &Environment, registry: &Registry) -> Result<Vec<Declared>, BuildError> {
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
fn submodels(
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
    fn of(env: &Environment, registry: &Registry) -> Result<Plan, BuildError> {
        if env.link.is_none() {
            return Err(BuildError::MissingSection("link"));
        }
        let map: Vec<MapObject> = (env.system.map).prior(&env.world, |id| env.submodel_index(id));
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

    fn detector_args(&self, env: &Environment) -> DetectorArgs {
        DetectorArgs {
            rate_hz: env.run.rate_hz,
            free_submodel: self.free_submodel,
        }
    }

    /// The detectors of `env` that watch `site`, as given to `each`.
    fn on<'a, T>(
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
    fn detectors(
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

    /// The remote site: robot, submodels with their estimators per channel,
    /// remote detectors.
    fn remote(
        &self,
        env: &Environment,
        registry: &Registry,
        robot: Contained<dyn RobotDriver>,
    ) -> Result<RemoteSite, BuildError> {
        let (rate, estimator) = (env.run.rate_hz, &env.system.estimator);
        let mut estimators = Vec::new();
        for (s, d) in env.system.submodels.iter().zip(&self.declared) {
            let args = EstimatorArgs {
                parameters: d.parameters.len(),
                rate_hz: rate,
            };
            let per_channel = d.channels.iter().map(|_| {
                let mut e = registry
                    .build::<EstimatorFamily>(&estimator.kind, &estimator.params, &args)
                    .map_err(err(&format!("estimator of {}", s.id)))?;
                e.call((), |e| e.reset(&d.initial));
                Ok(e)
            });
            estimators.push(per_channel.collect::<Result<_, BuildError>>()?);
        }
        let models = submodels(env, registry)?;
        let detectors = self.detectors(env, registry, Site::Remote)?;
        Ok(RemoteSite::new(
            robot, models, estimators, detectors, self, env,
        ))
    }

    /// The local site: haptic device, the local model's submodels, local
    /// detectors, the policy and the rendering.
    fn local(
        &self,
        env: &Environment,
        registry: &Registry,
        haptic: Contained<dyn HapticDriver>,
    ) -> Result<LocalSite, BuildError> {
        let rate = env.run.rate_hz;
        let policy_entry = env.system.policy.as_ref().ok_or(BuildError::NoPolicy)?;
        fn each<T>(declared: &[Declared], f: fn(&ParameterSpec) -> T) -> Vec<Vec<T>> {
            (declared.iter())
                .map(|d| d.parameters.iter().map(f).collect())
                .collect()
        }
        let policy_args = PolicyArgs {
            rate_hz: rate,
            map: self.map.clone(),
            map_capacity: self.map_capacity,
            initial: self.declared.iter().map(|d| d.initial.clone()).collect(),
            channels: self.declared.iter().map(|d| d.channels.len()).collect(),
            channel_names: self.declared.iter().map(|d| d.channels.clone()).collect(),
            parameters: each(&self.declared, |p| p.name),
            ranges: each(&self.declared, |p| (p.min, p.max)),
            free_submodel: self.free_submodel,
            ree_window: env.run.ree_window,
            ree_threshold: env.run.ree_threshold,
            detectors: (
                self.on(env, Site::Local, |_| ()).count(),
                self.on(env, Site::Remote, |_| ()).count(),
            ),
        };
        let policy = registry
            .build::<PolicyFamily>(&policy_entry.kind, &policy_entry.params, &policy_args)
            .map_err(err(&format!("policy {}", policy_entry.kind)))?;
        let (models, rendering) = (submodels(env, registry)?, local_rendering(env, registry)?);
        let detectors = self.detectors(env, registry, Site::Local)?;
        Ok(LocalSite::new(
            haptic, models, detectors, policy, self, env, rendering,
        ))
    }

    /// The link's ends this process runs, and whether it runs on the wall
    /// clock.
    fn link(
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

    fn watchdog(&self, env: &Environment) -> super::Watchdog {
        super::Watchdog {
            silence_s: env.run.watchdog_s,
            startup_s: env.run.startup_timeout_s,
        }
    }

    /// The run's plugins named for its errors; `names` are the drivers'.
    fn labels(&self, env: &Environment, registry: &Registry, names: (String, String)) -> Labels {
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
