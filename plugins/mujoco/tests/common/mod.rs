//! What the MuJoCo rig's tests share: the thesis table and a configured rig.

use mmt_framework::plugin::RobotArgs;
use mmt_framework::registry::Configure;
use mmt_framework::signals::Vec3;
use mmt_framework::world::{Friction, Shape, World, WorldObject};
use mmt_mujoco::{MujocoFranka, MujocoFrankaConfig};

/// The thesis table (top at z = 0, 0.8 x 0.6 m) with friction μ.
pub fn table(mu: f64) -> WorldObject {
    WorldObject {
        id: "table".into(),
        submodel: "table".into(),
        shape: Shape::Surface {
            top_centre: [0.5, 0.0, 0.0],
            size: [0.8, 0.6],
            thickness: 0.04,
            normal: [0.0, 0.0, 1.0],
            yaw: 0.0,
        },
        friction: Friction { mu_s: mu, mu_k: mu },
    }
}

/// The rig over `objects` with the object's centre at `start`, at 1 kHz.
pub fn rig(objects: Vec<WorldObject>, start: Vec3, config: MujocoFrankaConfig) -> MujocoFranka {
    let args = RobotArgs {
        rate_hz: 1000.0,
        seed: 1,
        start: Some(start),
        rig: mmt_framework::plugin::RigArgs {
            world: World {
                objects,
                ..World::default()
            },
            scenario: None,
        },
    };
    MujocoFranka::configure(config, &args).unwrap()
}
