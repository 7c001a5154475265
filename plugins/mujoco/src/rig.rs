//! The `mujoco_franka` driver over [`crate::engine`]: the command in, the
//! sensor model and the ground truth out, as `sim_franka` does over rapier.

use crate::engine::{Engine, Law};
use crate::MujocoFrankaConfig;
use mmt_framework::plugin::{
    Fault, GroundTruth, ObjectId, RobotArgs, RobotCommand, RobotDriver, RobotState, SimulatedRobot,
    TrueZone,
};
use mmt_framework::registry::{Configure, RobotFamily};
use mmt_framework::signals::{Vec3, Wrench, GRAVITY};
use mmt_franka::law::WrenchCap;
use mmt_sim::sensor::ForceSensor;
use mmt_sim::truth::{ground_truth, ZoneJudge};

/// The MuJoCo rig's slave with its sensor.
pub struct MujocoFranka {
    engine: Engine,
    sensor: ForceSensor,
    judge: ZoneJudge,
    hold: Option<Vec3>,
    last: Vec3,
    truth: GroundTruth,
    /// Each world object's friction as MuJoCo applies it: one coefficient,
    /// its geoms' (the world's μk), static and kinetic alike.
    friction: Vec<(f64, f64)>,
}

impl Configure<RobotFamily> for MujocoFranka {
    type Config = MujocoFrankaConfig;
    fn configure(config: MujocoFrankaConfig, args: &RobotArgs) -> Result<Self, String> {
        let start = args.start.unwrap_or_else(|| Vec3::from(config.home));
        let law = Law {
            stiffness: (config.stiffness, config.rotational_stiffness),
            damping_ratio: config.damping_ratio,
            cap: WrenchCap {
                force: config.max_force,
                moment: config.max_moment,
            },
            max_torque_rate: config.max_torque_rate,
        };
        let engine = Engine::new(
            &args.rig.world,
            &config.scene_settings(args.rate_hz),
            law,
            &start,
        )?;
        let gripper_weight = -GRAVITY * args.rig.world.grasped.gripper_mass;
        let geometry = args
            .rig
            .world
            .objects
            .iter()
            .map(|o| o.shape.geometry(&args.rig.world.grasped))
            .collect();
        Ok(MujocoFranka {
            engine,
            sensor: ForceSensor::new(config.sensor.clone(), args.seed, gripper_weight),
            judge: ZoneJudge::new(geometry),
            hold: None,
            last: start,
            truth: GroundTruth {
                zone: TrueZone::Free,
                object: None,
                mass: args.rig.world.grasped.mass,
                kinetic_friction: 0.0,
                static_friction: 0.0,
            },
            friction: args
                .rig
                .world
                .objects
                .iter()
                .map(|o| (o.friction.mu_k, o.friction.mu_k))
                .collect(),
        })
    }
}

impl MujocoFranka {
    /// The engine, for tests that reach into it.
    #[doc(hidden)]
    pub fn engine_mut(&mut self) -> &mut Engine {
        &mut self.engine
    }

    fn update_truth(&mut self, position: &Vec3) {
        let mut touching = [0 as ObjectId; 4];
        let n = self.engine.touching(&mut touching);
        let judged = self.judge.judge(position, &touching[..n]);
        self.truth = ground_truth(judged, self.truth.mass, &self.friction);
    }
}

impl RobotDriver for MujocoFranka {
    fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        let target = if command.hold {
            *self.hold.get_or_insert(self.last)
        } else {
            self.hold = None;
            command.target
        };
        if !target.iter().all(|c| c.is_finite()) {
            return Err(Fault::device("non-finite target position"));
        }
        let sample = self
            .engine
            .step(&target)
            .map_err(|what| Fault::device("MuJoCo stopped the simulation").with_detail(what))?;
        self.last = sample.position;
        let measured = self.sensor.measure(&sample.flange_force, sample.t);
        self.update_truth(&sample.position);
        Ok(RobotState {
            t: sample.t,
            position: sample.position,
            velocity: sample.velocity,
            wrench: Wrench {
                force: measured,
                torque: Vec3::zeros(),
            },
        })
    }

    fn simulated(&self) -> Option<&dyn SimulatedRobot> {
        Some(self)
    }
}

/// The simulator knows the regime and parameters it is simulating.
impl SimulatedRobot for MujocoFranka {
    fn ground_truth(&self) -> Option<GroundTruth> {
        Some(self.truth)
    }
}
