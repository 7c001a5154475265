//! The `world` section's objects: at most [`MAX_OBJECTS`], ids unique,
//! each assigned a declared submodel, physical friction, pockets the
//! grasped object fits in, no two sharing volume, all within the robot's
//! reach.

use super::MAX_OBJECTS;
use super::{suggestion, Loader};
use crate::config::diagnostic::ConfigError;
use crate::config::environment::{SubmodelEntry, WorldDoc};
use crate::world::{Shape, World, WorldObject};

impl Loader {
    /// The world, its objects checked against each other and `submodels`.
    pub(super) fn resolve_world(
        &self,
        world_doc: &WorldDoc,
        submodels: &[SubmodelEntry],
    ) -> Result<World, ConfigError> {
        if let Some(o) = world_doc.objects.get(MAX_OBJECTS) {
            return Err(self
                .error_at(
                    &o.id.location,
                    format!(
                        "the world has {} objects; at most {MAX_OBJECTS} are supported",
                        world_doc.objects.len()
                    ),
                )
                .field(format!("world.objects[{MAX_OBJECTS}]"))
                .help("every object is a collider of the simulated rig and an entry of the map; split a large world into the part the run visits"));
        }
        let mut objects: Vec<WorldObject> = Vec::new();
        for (i, o) in world_doc.objects.iter().enumerate() {
            let field = format!("world.objects[{i}]");
            self.check_id(&o.id, &format!("{field}.id"))?;
            if o.friction.mu_k > o.friction.mu_s {
                return Err(self
                    .error_at(
                        &o.id.location,
                        format!(
                            "object `{}` has a kinetic friction coefficient above its static one (mu_k {} > mu_s {})",
                            o.id.value, o.friction.mu_k, o.friction.mu_s
                        ),
                    )
                    .field(format!("{field}.friction"))
                    .help("Coulomb friction has a static peak: mu_s >= mu_k (set them equal for no stiction)"));
            }
            if objects.iter().any(|x| x.id == o.id.value) {
                return Err(self
                    .error_at(
                        &o.id.location,
                        format!("duplicate object id `{}`", o.id.value),
                    )
                    .field(format!("{field}.id"))
                    .help("object ids must be unique"));
            }
            if !submodels.iter().any(|s| s.id == o.submodel.value) {
                let ids: Vec<&str> = submodels.iter().map(|s| s.id.as_str()).collect();
                return Err(self
                    .error_at(&o.submodel.location, format!("object `{}` is assigned submodel `{}`, which the system does not declare", o.id.value, o.submodel.value))
                    .field(format!("{field}.submodel"))
                    .help(format!("declared submodel ids: {}{}", ids.join(", "), suggestion(&o.submodel.value, &ids))));
            }
            if let Shape::CavityBlock { size, pocket, .. } = o.shape {
                let cube = o
                    .shape
                    .object_width_in_pocket(world_doc.grasped.size)
                    .unwrap_or(world_doc.grasped.size);
                if pocket[0] < cube || pocket[1] < cube {
                    let turned = if cube > world_doc.grasped.size + 1e-12 {
                        format!(", as wide as {cube:.4} m across the turned pocket")
                    } else {
                        String::new()
                    };
                    return Err(self
                        .error_at(&o.id.location, format!(
                            "the pocket of `{}` ({} x {} m) is narrower than the grasped object ({} m{turned}): the object cannot enter it",
                            o.id.value, pocket[0], pocket[1], world_doc.grasped.size
                        ))
                        .field(format!("{field}.shape.CavityBlock.pocket"))
                        .help("a pocket must be at least as wide as the grasped object across it: world.grasped.size, or more in a block turned by a yaw, as the object keeps the world's orientation"));
                }
                if pocket[0] >= size[0] || pocket[1] >= size[1] || pocket[2] >= size[2] {
                    return Err(self
                        .error_at(&o.id.location, format!(
                            "the pocket of `{}` ({} x {} x {} m) does not fit in its block ({} x {} x {} m)",
                            o.id.value, pocket[0], pocket[1], pocket[2], size[0], size[1], size[2]
                        ))
                        .field(format!("{field}.shape.CavityBlock.pocket"))
                        .help("a pocket must be smaller than its block along x and y, and shallower than its height"));
                }
            }
            if let Some((j, other)) = world_doc.objects[..i]
                .iter()
                .enumerate()
                .find(|(_, p)| p.shape.overlaps(&o.shape))
            {
                return Err(self
                    .error_at(
                        &o.id.location,
                        format!(
                            "object `{}` overlaps object `{}`",
                            o.id.value, other.id.value
                        ),
                    )
                    .field(format!("{field}.shape"))
                    .help(format!(
                        "fixed objects may touch but not share volume; see world.objects[{j}]"
                    )));
            }
            let near = o.shape.nearest_contact(&world_doc.grasped);
            if near > world_doc.robot_reach {
                return Err(self
                    .error_at(
                        &o.id.location,
                        format!(
                            "object `{}` lies beyond the robot's reach: the nearest place the grasped object can touch it is {near:.3} m from the robot base, past its reach of {} m",
                            o.id.value, world_doc.robot_reach
                        ),
                    )
                    .field(format!("{field}.shape"))
                    .label("out of reach")
                    .help("positions are in the world frame, whose origin is the robot base; move the object closer or see world.robot_reach"));
            }
            objects.push(WorldObject {
                id: o.id.value.clone(),
                submodel: o.submodel.value.clone(),
                shape: o.shape,
                friction: o.friction,
            });
        }

        Ok(World {
            objects,
            grasped: world_doc.grasped,
            robot_reach: world_doc.robot_reach,
        })
    }
}
