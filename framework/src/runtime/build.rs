//! Building both sites from a resolved environment through the registry.

use super::plan::{declared, err, label, submodels, BuildError, Declared, Plan};
use super::{BothSites, LocalEnd, LocalRendering, LocalSite, RemoteEnd, RemoteSite};
use crate::config::Environment;
use crate::plugin::{
    EstimatorArgs, HapticDriver, LinkEnds, ParameterSpec, PolicyArgs, RobotDriver, Site,
};
use crate::registry::containment;
use crate::registry::{
    Contained, EstimatorFamily, HapticFamily, PolicyFamily, Registry, RobotFamily,
};

/// What a run's report names ([`crate::record::Names`]): each submodel's id
/// and declared parameters (the submodels are built to read them) and each
/// map object's id.
pub fn report_names(
    env: &Environment,
    registry: &Registry,
) -> Result<crate::record::Names, BuildError> {
    let submodels = env.system.submodels.iter().zip(declared(env, registry)?);
    Ok(crate::record::Names {
        submodels: submodels
            .map(|(s, d)| crate::record::SubmodelNames {
                id: s.id.clone(),
                parameters: d.parameters,
            })
            .collect(),
        objects: env.world.objects.iter().map(|o| o.id.clone()).collect(),
    })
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
    let (labels, watchdog) = (plan.labels(env, registry, names), watchdog(env));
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
    let watchdog = watchdog(env);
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
    Ok(RemoteEnd::new(site, link, labels, Some(watchdog(env))))
}

/// The local end's watchdog, as the run's settings give it.
fn watchdog(env: &Environment) -> super::Watchdog {
    super::Watchdog {
        silence_s: env.run.watchdog_s,
        startup_s: env.run.startup_timeout_s,
    }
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

/// The two sites, each built from the plan.
impl Plan {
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
}
