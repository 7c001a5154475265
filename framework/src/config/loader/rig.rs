//! The `rig` section: a haptic and a robot driver, each resolved against
//! the registry.

use super::{Loader, Merged};
use crate::config::diagnostic::ConfigError;
use crate::config::environment::Rig;
use crate::params::span::Location;
use crate::registry::{HapticFamily, Registry, RobotFamily};

impl Loader {
    /// The rig, if the environment has one; `top` is the file's start.
    pub(super) fn resolve_rig(
        &self,
        merged: &Merged,
        registry: &mut Registry,
        top: &Option<Location>,
    ) -> Result<Option<Rig>, ConfigError> {
        let rig = match &merged.rig {
            Some(r) => {
                let rig_at = self
                    .section_at(merged.written_in.get("rig"), "rig")
                    .or(top.clone());
                let missing = |part: &str, example: &str| {
                    self.error_at(&rig_at, format!("the rig has no {part} driver"))
                        .field(format!("rig.{part}"))
                        .help(format!(
                            "add `{part}: (kind: \"{example}\")` to the rig section"
                        ))
                };
                let haptic = r
                    .haptic
                    .as_ref()
                    .ok_or_else(|| missing("haptic", "sim_omega6"))?;
                let robot = r
                    .robot
                    .as_ref()
                    .ok_or_else(|| missing("robot", "sim_franka"))?;
                Some(Rig {
                    haptic: self.entry::<HapticFamily>(registry, haptic, "rig.haptic")?,
                    robot: self.entry::<RobotFamily>(registry, robot, "rig.robot")?,
                })
            }
            None => None,
        };
        Ok(rig)
    }
}
