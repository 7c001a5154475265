//! What `mmt check` verifies of a loaded environment beyond its values:
//! the sections a run needs, and each plugin's own
//! [`crate::params::PluginConfig::preflight`] (a link key file that must
//! exist, say), so that a run does not find them first.

use super::{Environment, PluginEntry, SubmodelEntry};
use crate::geometry::Geometry;
use crate::registry::{
    DetectorFamily, EstimatorFamily, Family, HapticFamily, LinkFamily, PolicyFamily, Registry,
    RobotFamily, SubmodelFamily,
};
use crate::world::Shape;

impl Registry {
    /// Every problem a run of `env` would meet before its first tick that
    /// can be found without the network or a device, each naming its field.
    pub fn preflight(&self, env: &Environment) -> Vec<String> {
        let mut problems = Vec::new();
        if env.rig.is_none() {
            problems.push("rig: the environment has no rig section, and a run needs one (include environments/rigs/sim.ron for the simulated rig)".into());
        }
        if env.link.is_none() {
            problems.push("link: the environment has no link section, and a run needs one (`link: (kind: \"delay\")` for both sites in one process)".into());
        }
        let system = &env.system;
        for (i, m) in system.submodels.iter().enumerate() {
            let field = format!("system.submodels[{i}]");
            problems.extend(self.problem::<SubmodelFamily>(&m.kind, &m.params, &field));
        }
        problems.extend(self.entry::<EstimatorFamily>(Some(&system.estimator), "system.estimator"));
        for (i, d) in system.detectors.iter().enumerate() {
            let field = format!("system.detectors[{i}]");
            problems.extend(self.entry::<DetectorFamily>(Some(d), &field));
        }
        problems.extend(self.entry::<PolicyFamily>(system.policy.as_ref(), "system.policy"));
        let rig = env.rig.as_ref();
        problems.extend(self.entry::<HapticFamily>(rig.map(|r| &r.haptic), "rig.haptic"));
        problems.extend(self.entry::<RobotFamily>(rig.map(|r| &r.robot), "rig.robot"));
        problems.extend(self.entry::<LinkFamily>(env.link.as_ref(), "link"));
        if let Some(haptic) = rig.map(|r| &r.haptic) {
            let scripted = self.get::<HapticFamily>(&haptic.kind);
            if scripted.is_some_and(|f| f.factory.plays_scenario) && env.scenario.is_none() {
                problems.push(format!(
                    "scenario: the haptic driver `{}` is a scripted operator that plays the environment's scenario, and this environment has none, so a run would hold still until --max-seconds; include one (environments/scenarios/) or write a `scenario` section, or use a real master",
                    haptic.kind
                ));
            }
        }
        if let Err(e) = self.map_fits(env) {
            problems.push(e);
        }
        problems
    }

    /// Each map object's submodel models the object's shape
    /// ([`crate::plugin::Submodel::fits`]), or the first that does not,
    /// named with its field.
    pub fn map_fits(&self, env: &Environment) -> Result<(), String> {
        for (i, o) in env.world.objects.iter().enumerate() {
            let geometry = o.shape.geometry(&env.world.grasped);
            if let Some(s) = self.misfit(env, &o.submodel, &geometry) {
                let shape = match o.shape {
                    Shape::Surface { .. } => "a Surface",
                    Shape::CavityBlock { .. } => "a CavityBlock",
                };
                return Err(format!(
                    "world.objects[{i}].submodel: object `{}` is {shape}, but its submodel `{}` (kind `{}`) does not model that shape; assign it a submodel that does (the thesis: a Surface to planar_friction, a CavityBlock to cavity_friction)",
                    o.id, s.id, s.kind
                ));
            }
        }
        let Some(learn) = &env.system.map.learn else {
            return Ok(());
        };
        use crate::geometry::{Cavity, Plane};
        use crate::signals::{Vec2, Vec3};
        let plane = Geometry::Plane(Plane::horizontal(Vec3::zeros(), Vec2::repeat(0.1)));
        let cavity = Geometry::Cavity(Cavity {
            centre: Vec2::zeros(),
            clearance: Vec2::repeat(0.001),
            top: 0.1,
            floor: 0.07,
            yaw: 0.0,
        });
        let learned = |field, id: Option<&String>, shape, what, example| {
            let Some(s) = id.and_then(|id| self.misfit(env, id, &shape)) else {
                return Ok(());
            };
            Err(format!(
                "system.map.learn.{field}: the learned map assigns its {what} submodel `{}` (kind `{}`), which does not model them; assign one that does (the thesis: {example})",
                s.id, s.kind
            ))
        };
        learned(
            "surface",
            Some(&learn.surface),
            plane,
            "planar surfaces",
            "planar_friction",
        )?;
        learned(
            "cavity",
            learn.cavity.as_ref(),
            cavity,
            "cavities",
            "cavity_friction",
        )
    }

    /// Submodel `id` of `env`, if it does not model `geometry`. An unknown
    /// id is the loader's to refuse, a submodel that does not build the
    /// build's to explain.
    fn misfit<'a>(
        &self,
        env: &'a Environment,
        id: &str,
        geometry: &Geometry,
    ) -> Option<&'a SubmodelEntry> {
        let s = env.system.submodels.iter().find(|s| s.id == id)?;
        let built = self.build::<SubmodelFamily>(&s.kind, &s.params, &env.submodel_args());
        (!built.ok()?.read(true, |m| m.fits(geometry))).then_some(s)
    }

    /// What the preflight of kind `kind` of family `F` finds wrong with
    /// `params`, named with `field` (an unknown kind is the loader's to name).
    fn problem<F: Family>(&self, kind: &str, params: &str, field: &str) -> Option<String> {
        let check = self.get::<F>(kind)?.factory.preflight;
        check(params).err().map(|e| format!("{field}.params: {e}"))
    }

    /// [`Self::problem`] of an entry, if the environment has it.
    fn entry<F: Family>(&self, entry: Option<&PluginEntry>, field: &str) -> Option<String> {
        entry.and_then(|e| self.problem::<F>(&e.kind, &e.params, field))
    }
}
