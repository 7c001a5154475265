//! The MuJoCo simulation behind `mujoco_franka`: the scene of [`crate::mjcf`]
//! compiled, the arm put at the start by inverse kinematics, and one tick
//! as the real Franka's control cycle is (read the state, answer with the
//! impedance law's torques), with the physics step between.
//!
//! A tick is `mj_step1` (kinematics and velocities at time t), the law from
//! that state, `mj_step2` (constraint forces, the force sensor, the
//! integration to t + dt). The state returned is the one the torques were
//! computed from, with the force the sensor measured under them: one
//! instant, as libfranka's `RobotState` is.
//!
//! Nothing here allocates after [`Engine::new`]: the Jacobians go into
//! buffers made there, and MuJoCo works in the arena of its `mjData`.

use crate::mjcf::{self, Scene, SceneSettings};
use mmt_framework::plugin::ObjectId;
use mmt_framework::signals::Vec3;
use mmt_framework::world::World;
use mmt_franka::law::{self, Jacobian, WrenchCap};
use mujoco_rs::mujoco_c as ffi;
use mujoco_rs::prelude::*;
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion};
use std::sync::Arc;

/// The FR3's joint torque limits, N·m (the datasheet's, as the model's
/// `actuatorfrcrange`).
const TORQUE_LIMIT: [f64; 7] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];

/// A contact whose normal force is below this carried nothing, N.
const CARRIED_FORCE: f64 = 1e-6;

/// The warnings after which MuJoCo's state is no longer physics: it resets
/// the data itself on a bad acceleration.
const WATCHED: [(ffi::mjtWarning, &str); 6] = [
    (
        ffi::mjtWarning::mjWARN_INERTIA,
        "an inertia matrix is not positive definite",
    ),
    (
        ffi::mjtWarning::mjWARN_CONTACTFULL,
        "the contact buffer is full",
    ),
    (
        ffi::mjtWarning::mjWARN_CNSTRFULL,
        "the constraint buffer is full",
    ),
    (
        ffi::mjtWarning::mjWARN_BADQPOS,
        "a joint position is not finite",
    ),
    (
        ffi::mjtWarning::mjWARN_BADQVEL,
        "a joint velocity is not finite",
    ),
    (
        ffi::mjtWarning::mjWARN_BADQACC,
        "a joint acceleration is not finite (solver instability)",
    ),
];

/// The impedance law's settings (the real driver's, `mmt_franka::law`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Law {
    /// Translational and rotational stiffness, N/m and N·m/rad.
    pub stiffness: (f64, f64),
    /// Damping ratio ζ (D = 2 ζ √K per axis).
    pub damping_ratio: f64,
    /// The largest wrench the law asks for.
    pub cap: WrenchCap,
    /// Fastest change of a joint torque, N·m/s.
    pub max_torque_rate: f64,
}

/// One tick's outcome.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time of the state, s.
    pub t: f64,
    /// Object centre, world frame, m.
    pub position: Vec3,
    /// Object centre's velocity, world frame, m/s.
    pub velocity: Vec3,
    /// Force the flange applies to gripper plus object, world frame, N.
    pub flange_force: Vec3,
}

/// The compiled scene and its state.
pub struct Engine {
    model: Arc<MjModel>,
    data: MjData<Arc<MjModel>>,
    flange: usize,
    grasped: usize,
    grasped_geom: usize,
    /// The world object each geom stands for, by geom id.
    owner: Vec<Option<ObjectId>>,
    force_adr: usize,
    site: usize,
    offset: Vec3,
    orientation: UnitQuaternion<f64>,
    rotation: Matrix3<f64>,
    stiffness: SMatrix<f64, 6, 6>,
    damping: SMatrix<f64, 6, 6>,
    law: Law,
    tau: [f64; 7],
    jacp: Vec<f64>,
    jacr: Vec<f64>,
    jac_com: Vec<f64>,
    warnings: [i32; WATCHED.len()],
}

/// Swallows MuJoCo's printed warnings: each is counted in `mjData` and read
/// back after the step, and the default handler writes to standard output
/// and to a `MUJOCO_LOG.TXT` in the working directory, on the tick path.
unsafe extern "C" fn quiet(_: *const std::os::raw::c_char) {}

/// The flange orientation the arm holds: its axis pointing down, its x
/// along world x, so the welded cube's faces are the world's.
fn held_orientation() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
}

fn id(model: &MjModel, kind: MjtObjBase, name: &str) -> Result<usize, String> {
    model
        .name_to_id(kind, name)
        .ok_or_else(|| format!("the MuJoCo scene has no {kind:?} `{name}`"))
}

impl Engine {
    /// Compiles the scene of `world` and puts the object's centre at
    /// `start`, the arm at rest.
    pub fn new(
        world: &World,
        settings: &SceneSettings,
        law: Law,
        start: &Vec3,
    ) -> Result<Self, String> {
        let Scene { xml, object_geoms } = mjcf::scene(world, settings)?;
        // SAFETY: a plain store of a function pointer MuJoCo reads when it
        // warns; the function does nothing.
        unsafe {
            ffi::mju_user_warning = Some(quiet);
        }
        let model = Arc::new(
            MjModel::from_xml_string(&xml).map_err(|e| format!("MuJoCo refused the scene: {e}"))?,
        );
        let data = MjData::new(model.clone());
        let flange = id(&model, MjtObjBase::mjOBJ_BODY, mjcf::FLANGE_BODY)?;
        let grasped = id(&model, MjtObjBase::mjOBJ_BODY, mjcf::GRASPED)?;
        let grasped_geom = id(&model, MjtObjBase::mjOBJ_GEOM, mjcf::GRASPED)?;
        let sensor = id(&model, MjtObjBase::mjOBJ_SENSOR, mjcf::FT_FORCE)?;
        let site = id(&model, MjtObjBase::mjOBJ_SITE, mjcf::FT_SITE)?;
        let m = model.ffi();
        if m.nv != 7 {
            return Err(format!("the arm has {} degrees of freedom, not 7", m.nv));
        }
        let mut owner = vec![None; m.ngeom as usize];
        for (name, object) in &object_geoms {
            owner[id(&model, MjtObjBase::mjOBJ_GEOM, name)?] = Some(*object);
        }
        let force_adr = model.sensor_adr()[sensor] as usize;
        let (stiffness, damping) =
            law::compliance(law.stiffness.0, law.stiffness.1, law.damping_ratio);
        let rotation = held_orientation();
        let nv = m.nv as usize;
        let mut engine = Engine {
            model,
            data,
            flange,
            grasped,
            grasped_geom,
            owner,
            force_adr,
            site,
            offset: Vec3::from(settings.grasp_offset),
            orientation: UnitQuaternion::from_matrix(&rotation),
            rotation,
            stiffness,
            damping,
            law,
            tau: [0.0; 7],
            jacp: vec![0.0; 3 * nv],
            jacr: vec![0.0; 3 * nv],
            jac_com: vec![0.0; 3 * nv],
            warnings: [0; WATCHED.len()],
        };
        engine.place(start)?;
        // What the placement's own forward passes counted is not the run's.
        let warning = &engine.data.ffi().warning;
        for (k, (which, _)) in WATCHED.iter().enumerate() {
            engine.warnings[k] = warning[*which as usize].number;
        }
        Ok(engine)
    }

    /// The flange's position and rotation (world frame), after kinematics.
    fn flange_pose(&self) -> (Vec3, Matrix3<f64>) {
        let xpos = self.data.xpos();
        let xmat = self.data.xmat();
        let p = Vec3::new(
            xpos[self.flange][0],
            xpos[self.flange][1],
            xpos[self.flange][2],
        );
        (p, Matrix3::from_row_slice(&xmat[self.flange]))
    }

    /// The 6x7 Jacobian of `point` (the flange origin) moving with the
    /// flange, through `self.jacp`/`jacr`, as the law takes it.
    fn jacobian(&mut self, point: &Vec3) -> Jacobian {
        let m = self.model.ffi();
        let d = self.data.ffi();
        let point = [point.x, point.y, point.z];
        // SAFETY: both buffers hold 3 x nv numbers, as mj_jac writes.
        unsafe {
            ffi::mj_jac(
                m,
                d,
                self.jacp.as_mut_ptr(),
                self.jacr.as_mut_ptr(),
                &point,
                self.flange as i32,
            );
        }
        let mut j = Jacobian::zeros();
        for c in 0..7 {
            for r in 0..3 {
                j[(r, c)] = self.jacp[r * 7 + c];
                j[(r + 3, c)] = self.jacr[r * 7 + c];
            }
        }
        j
    }

    /// Puts the arm where the object's centre is `start` with the held
    /// orientation, at rest, by damped least squares from the model's
    /// `home` pose.
    fn place(&mut self, start: &Vec3) -> Result<(), String> {
        let goal = law::ee_target(start, &self.rotation, &self.offset);
        if self.data.reset_keyframe(0).is_err() {
            self.data.reset();
        }
        // The arm's seven joints are the model's first seven.
        let ranges: Vec<[f64; 2]> = self.model.jnt_range()[..7].to_vec();
        let mut error = f64::INFINITY;
        for _ in 0..2000 {
            self.data.forward();
            let (p, r) = self.flange_pose();
            let mut e = SVector::<f64, 6>::zeros();
            e.fixed_view_mut::<3, 1>(0, 0).copy_from(&(goal - p));
            // The law's orientation error is −(what is still to turn).
            e.fixed_view_mut::<3, 1>(3, 0)
                .copy_from(&-law::orientation_error(&r, &self.orientation));
            error = e.norm();
            if error < 1e-9 {
                break;
            }
            let j = self.jacobian(&p);
            let damping = 1e-4 * SMatrix::<f64, 6, 6>::identity();
            let Some(inverse) = (j * j.transpose() + damping).try_inverse() else {
                break;
            };
            let dq = j.transpose() * inverse * e;
            let qpos = self.data.qpos_mut();
            for i in 0..7 {
                qpos[i] = (qpos[i] + dq[i]).clamp(ranges[i][0], ranges[i][1]);
            }
        }
        if error.is_nan() || error >= 1e-6 {
            return Err(format!(
                "the arm cannot put the object's centre at ({:.3}, {:.3}, {:.3}) with the flange pointing down: {:.1} mm and degrees from it at best",
                start.x,
                start.y,
                start.z,
                error * 1e3
            ));
        }
        self.data.qvel_mut().fill(0.0);
        self.data.forward();
        Ok(())
    }

    /// The Coriolis and centrifugal torques alone: MuJoCo's bias forces
    /// less gravity, which the arm compensates for itself but for the
    /// grasped object's, whose weight the law must not hold up.
    fn coriolis(&mut self) -> [f64; 7] {
        let m = self.model.ffi();
        let d = self.data.ffi();
        let com = self.data.xipos()[self.grasped];
        // SAFETY: the buffer holds 3 x nv numbers; a null jacr is allowed.
        unsafe {
            ffi::mj_jac(
                m,
                d,
                self.jac_com.as_mut_ptr(),
                std::ptr::null_mut(),
                &com,
                self.grasped as i32,
            );
        }
        let mass = self.model.body_mass()[self.grasped];
        let weight = -mass * m.opt.gravity[2];
        let bias = self.data.qfrc_bias();
        let compensated = self.data.qfrc_gravcomp();
        let mut c = [0.0; 7];
        for (i, c) in c.iter_mut().enumerate() {
            *c = bias[i] - compensated[i] - self.jac_com[2 * 7 + i] * weight;
        }
        c
    }

    /// One tick toward `target` (the object centre's, world frame, m).
    pub fn step(&mut self, target: &Vec3) -> Result<Sample, &'static str> {
        self.data.step1();
        let t = self.data.ffi().time;
        let (p, r) = self.flange_pose();
        let j = self.jacobian(&p);
        let mut dq = [0.0; 7];
        dq.copy_from_slice(&self.data.qvel()[..7]);
        let p_d = law::ee_target(target, &self.rotation, &self.offset);
        let c = self.coriolis();
        let tau = law::impedance_torques(
            &j,
            &dq,
            &c,
            &p,
            &r,
            &p_d,
            &self.orientation,
            &self.stiffness,
            &self.damping,
            &self.law.cap,
        );
        let step = self.law.max_torque_rate * self.model.ffi().opt.timestep;
        for i in 0..7 {
            let limited = tau[i].clamp(self.tau[i] - step, self.tau[i] + step);
            self.tau[i] = limited.clamp(-TORQUE_LIMIT[i], TORQUE_LIMIT[i]);
        }
        self.data.qfrc_applied_mut()[..7].copy_from_slice(&self.tau);
        // The object's centre and velocity in this same state.
        let v = law::linear_velocity(&j, &dq);
        let jw = j.fixed_view::<3, 7>(3, 0) * SVector::<f64, 7>::from_column_slice(&dq);
        let centre = p + r * self.offset;
        let velocity = v + jw.cross(&(centre - p));
        self.data.step2();
        self.check()?;
        let reading = &self.data.sensordata()[self.force_adr..self.force_adr + 3];
        let site = Matrix3::from_row_slice(&self.data.site_xmat()[self.site]);
        // MuJoCo's force sensor gives the force between the site's body
        // (the gripper, and the object below it) and its parent, the
        // flange, in the site frame: the flange's force on them (hanging
        // still it reads their weight, up).
        let flange_force = site * Vec3::new(reading[0], reading[1], reading[2]);
        if !flange_force.iter().all(|f| f.is_finite()) {
            return Err("MuJoCo's force sensor read a non-finite force");
        }
        Ok(Sample {
            t,
            position: centre,
            velocity,
            flange_force,
        })
    }

    /// A fault if MuJoCo warned during the last step.
    fn check(&mut self) -> Result<(), &'static str> {
        let warning = &self.data.ffi().warning;
        for (k, (which, what)) in WATCHED.iter().enumerate() {
            let n = warning[*which as usize].number;
            if n != self.warnings[k] {
                self.warnings[k] = n;
                return Err(what);
            }
        }
        Ok(())
    }

    /// The world objects the grasped object touched in the last step, each
    /// once, into `out`; returns how many.
    pub fn touching(&self, out: &mut [ObjectId]) -> usize {
        let mut n = 0;
        let contacts = self.data.contact();
        for (i, contact) in contacts.iter().enumerate() {
            let other = if contact.geom1 as usize == self.grasped_geom {
                contact.geom2
            } else if contact.geom2 as usize == self.grasped_geom {
                contact.geom1
            } else {
                continue;
            };
            let Some(Some(object)) = self.owner.get(other as usize) else {
                continue;
            };
            if self.data.contact_force(i)[0] <= CARRIED_FORCE || n == out.len() {
                continue;
            }
            if !out[..n].contains(object) {
                out[n] = *object;
                n += 1;
            }
        }
        n
    }

    /// Counts one bad acceleration as MuJoCo's `mj_checkAcc` does when the
    /// solver diverges, which no scene of the shipped worlds makes it do:
    /// for the test that such a warning ends the run.
    #[doc(hidden)]
    pub fn warn_as_mujoco_does_for_a_bad_acceleration(&mut self) {
        // SAFETY: a counter in the data's own warning table.
        unsafe {
            self.data.ffi_mut().warning[ffi::mjtWarning::mjWARN_BADQACC as usize].number += 1;
        }
    }
}
