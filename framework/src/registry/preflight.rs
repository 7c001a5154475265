//! What `mmt check` verifies of a loaded environment beyond its values:
//! the sections a run needs, and each plugin's own
//! [`crate::config::PluginConfig::preflight`] (a link key file that must
//! exist, say), so that a run does not find them first.

use super::{
    DetectorFamily, EstimatorFamily, Family, HapticFamily, LinkFamily, PolicyFamily, Registry,
    RobotFamily, SubmodelFamily,
};
use crate::config::world::Shape;
use crate::config::Environment;
use crate::geometry::Geometry;

/// A factory's preflight.
type Check = fn(&str) -> Result<(), String>;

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
        let mut check = |check: Option<Check>, field: String, params: &str| {
            if let Some(Err(e)) = check.map(|c| c(params)) {
                problems.push(format!("{field}.params: {e}"));
            }
        };
        for (i, s) in env.system.submodels.iter().enumerate() {
            let field = format!("system.submodels[{i}]");
            check(self.check_of::<SubmodelFamily>(&s.kind), field, &s.params);
        }
        let e = &env.system.estimator;
        check(
            self.check_of::<EstimatorFamily>(&e.kind),
            "system.estimator".into(),
            &e.params,
        );
        for (i, d) in env.system.detectors.iter().enumerate() {
            let field = format!("system.detectors[{i}]");
            check(self.check_of::<DetectorFamily>(&d.kind), field, &d.params);
        }
        if let Some(p) = &env.system.policy {
            check(
                self.check_of::<PolicyFamily>(&p.kind),
                "system.policy".into(),
                &p.params,
            );
        }
        if let Some(rig) = &env.rig {
            let (h, r) = (&rig.haptic, &rig.robot);
            check(
                self.check_of::<HapticFamily>(&h.kind),
                "rig.haptic".into(),
                &h.params,
            );
            check(
                self.check_of::<RobotFamily>(&r.kind),
                "rig.robot".into(),
                &r.params,
            );
        }
        if let Some(link) = &env.link {
            check(
                self.check_of::<LinkFamily>(&link.kind),
                "link".into(),
                &link.params,
            );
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
        let args = env.submodel_args();
        for (i, o) in env.world.objects.iter().enumerate() {
            let Some(s) = env.system.submodels.iter().find(|s| s.id == o.submodel) else {
                continue; // the loader refuses an unknown id
            };
            let Ok(model) = self.build::<SubmodelFamily>(&s.kind, &s.params, &args) else {
                continue; // the build says why
            };
            let geometry = o.shape.geometry(&env.world.grasped);
            if !model.read(true, |m| m.fits(&geometry)) {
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
        let learned = [
            (
                "surface",
                Some(&learn.surface),
                plane,
                "planar surfaces",
                "planar_friction",
            ),
            (
                "cavity",
                learn.cavity.as_ref(),
                cavity,
                "cavities",
                "cavity_friction",
            ),
        ];
        for (field, id, shape, what, example) in learned {
            let Some(s) = id.and_then(|id| env.system.submodels.iter().find(|s| &s.id == id))
            else {
                continue; // the loader refuses an unknown id
            };
            let Ok(model) = self.build::<SubmodelFamily>(&s.kind, &s.params, &args) else {
                continue;
            };
            if !model.read(true, |m| m.fits(&shape)) {
                return Err(format!(
                    "system.map.learn.{field}: the learned map assigns its {what} submodel `{}` (kind `{}`), which does not model them; assign one that does (the thesis: {example})",
                    s.id, s.kind
                ));
            }
        }
        Ok(())
    }

    fn check_of<F: Family>(&self, kind: &str) -> Option<Check> {
        self.get::<F>(kind).map(|r| r.factory.preflight)
    }
}
