//! The remote world in rapier3d-f64: fixed objects built from the `world`
//! section, and the grasped body (object plus gripper, rotations locked as the
//! thesis holds the orientation fixed, §6.1) pushed by the robot's flange.

use crate::convert::{from_rapier, to_rapier};
use crate::friction::StribeckHooks;
use crate::truth::ZoneJudge;
use mmt_framework::plugin::{ObjectId, TrueZone};
use mmt_framework::signals::{Vec3, GRAVITY};
use mmt_framework::world::solid::Solid;
use mmt_framework::world::World;
use rapier3d_f64::prelude::*;

/// Impulse above which a contact pair carried force in a step, N·s: far
/// below the sensor's resolution (0.04 N over 1 ms is 4e-5 N·s).
const CARRIED_IMPULSE: f64 = 1e-9;

/// The simulated remote world.
pub struct Scene {
    world: PhysicsWorld,
    hooks: StribeckHooks,
    tool: RigidBodyHandle,
    tool_collider: ColliderHandle,
    /// The world object each fixed collider belongs to.
    owners: Vec<(ColliderHandle, ObjectId)>,
    /// The ground truth's rule, over each world object's constraint geometry.
    judge: ZoneJudge,
    dt: f64,
}

/// Builds a cuboid collider from an oriented box.
fn cuboid(solid: &Solid) -> ColliderBuilder {
    let [a, b, c] = solid.axes.map(|v| to_rapier(&v));
    // From the rotation matrix to a quaternion directly: through a rotation
    // vector, a wall turned by 180° about a diagonal lay flat as a shelf.
    let rotation = Rotation::from_mat3(&Mat3::from_cols(a, b, c));
    ColliderBuilder::cuboid(solid.half.x, solid.half.y, solid.half.z)
        .position(Pose::from_parts(to_rapier(&solid.centre), rotation))
}

impl Scene {
    /// The scene of `world` with the grasped object's centre at `start`,
    /// stepped at `rate_hz`.
    pub fn new(world: &World, start: Vec3, rate_hz: f64, stribeck_velocity: f64) -> Self {
        let mut pw = PhysicsWorld::new();
        pw.gravity = to_rapier(&GRAVITY);
        pw.integration_parameters.dt = 1.0 / rate_hz;
        let g = &world.grasped;
        let h = g.size / 2.0;
        let (tool, tool_collider) = pw.insert(
            RigidBodyBuilder::dynamic()
                .translation(to_rapier(&start))
                .lock_rotations()
                .additional_mass(g.gripper_mass)
                .can_sleep(false),
            ColliderBuilder::cuboid(h, h, h).mass(g.mass).friction(0.0),
        );
        let mut owners = Vec::new();
        let mut laws = Vec::new();
        let mut geometry = Vec::new();
        for (i, object) in world.objects.iter().enumerate() {
            let parts = object.shape.parts().iter().map(cuboid).collect::<Vec<_>>();
            for part in parts {
                let handle = pw.insert_collider(
                    part.friction(object.friction.mu_k)
                        .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS),
                    None,
                );
                owners.push((handle, i as ObjectId));
                laws.push((handle, object.friction));
            }
            geometry.push(object.shape.geometry(g));
        }
        Scene {
            world: pw,
            hooks: StribeckHooks {
                laws,
                tool,
                stribeck_velocity,
            },
            tool,
            tool_collider,
            owners,
            judge: ZoneJudge::new(geometry),
            dt: 1.0 / rate_hz,
        }
    }

    /// One physics step with `force` (world frame, N) applied by the flange
    /// to the grasped body; gravity acts on its own.
    pub fn step(&mut self, force: &Vec3) {
        if let Some(body) = self.world.bodies.get_mut(self.tool) {
            body.reset_forces(true);
            body.add_force(to_rapier(force), true);
        }
        self.world.step_with_events(&self.hooks, &());
    }

    /// Position of the grasped object's centre, m.
    pub fn position(&self) -> Vec3 {
        from_rapier(self.world.bodies[self.tool].translation())
    }

    /// Velocity of the grasped object, m/s.
    pub fn velocity(&self) -> Vec3 {
        from_rapier(self.world.bodies[self.tool].linvel())
    }

    /// Step length, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    fn owner(&self, c: ColliderHandle) -> Option<ObjectId> {
        self.owners.iter().find(|(h, _)| *h == c).map(|(_, o)| *o)
    }

    /// The objects touching the grasped body in the last step, each with the
    /// contact force of that step (world frame, N; its magnitude is rapier's
    /// normal impulse over the step, its sign unchecked). Returns how many.
    ///
    /// A pair counts only when it carried force: rapier keeps speculative
    /// solver contacts up to its prediction distance (2 cm by default), and
    /// counting those put the zone's entry a second before the object
    /// touched the table while it hovered 2 cm above it with its weight
    /// carried.
    pub fn contacts(&self, out: &mut [(ObjectId, Vec3)]) -> usize {
        let mut n = 0;
        for pair in self
            .world
            .narrow_phase
            .contact_pairs_with(self.tool_collider)
        {
            if !pair.has_any_active_contact()
                || pair.total_impulse().length() <= CARRIED_IMPULSE
                || n == out.len()
            {
                continue;
            }
            let (other, sign) = if pair.collider1 == self.tool_collider {
                (pair.collider2, -1.0)
            } else {
                (pair.collider1, 1.0)
            };
            if let Some(object) = self.owner(other) {
                // The sign is flipped when the tool is collider 1; the direction
                // is not checked against rapier by a test, and the zone only
                // uses which objects touch.
                let f = from_rapier(pair.total_impulse()) * (sign / self.dt);
                match out[..n].iter_mut().find(|(o, _)| *o == object) {
                    Some((_, acc)) => *acc += f,
                    None => {
                        out[n] = (object, f);
                        n += 1;
                    }
                }
            }
        }
        n
    }

    /// The regime the grasped object is physically in, after the last step.
    pub fn zone(&mut self) -> (TrueZone, Option<ObjectId>) {
        let mut touching = [(0 as ObjectId, Vec3::zeros()); 4];
        let n = self.contacts(&mut touching);
        let mut objects = [0 as ObjectId; 4];
        for (o, (t, _)) in objects.iter_mut().zip(&touching[..n]) {
            *o = *t;
        }
        let p = self.position();
        self.judge.judge(&p, &objects[..n])
    }
}
