//! The franka-rs side: the control thread and the tick's hand-over.

use crate::law::{self, Jacobian};
use crate::{FrankaConfig, Realtime};
use franka::{motion_finished, Frame, RealtimeConfig, Robot, Torques};
use mmt_framework::handoff::LatestWords;
use mmt_framework::plugin::{Fault, RobotCommand, RobotState};
use mmt_framework::signals::{Vec3, Wrench};
use mmt_netft::NetFt;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Words of a published state: O_T_EE (16), EE linear velocity (3),
/// O_F_ext_hat_K (6).
const STATE_WORDS: usize = 25;

#[derive(Default)]
struct Shared {
    target: LatestWords<3>,
    state: LatestWords<STATE_WORDS>,
    stop: AtomicBool,
    failed: AtomicBool,
    /// Why the control loop ended; written once, read on the fault path only.
    error: Mutex<Option<String>>,
}

fn bits(v: &Vec3) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

fn vec_of(w: &[u64]) -> Vec3 {
    Vec3::new(
        f64::from_bits(w[0]),
        f64::from_bits(w[1]),
        f64::from_bits(w[2]),
    )
}

fn publish(shared: &Shared, pose: &[f64; 16], velocity: &Vec3, ext: &[f64; 6]) {
    let mut w = [0u64; STATE_WORDS];
    for (o, x) in w
        .iter_mut()
        .zip(pose.iter().chain(velocity.iter()).chain(ext))
    {
        *o = x.to_bits();
    }
    shared.state.write(&w);
}

/// The control thread's body: connect, then the 1 kHz torque loop.
fn control(
    config: FrankaConfig,
    shared: Arc<Shared>,
    ready: std::sync::mpsc::SyncSender<Result<(), String>>,
) {
    let realtime = match config.realtime {
        Realtime::Enforce => RealtimeConfig::Enforce,
        Realtime::Ignore => RealtimeConfig::Ignore,
    };
    let offset = Vec3::from(config.grasp_offset);
    let (k, d) = law::compliance(
        config.stiffness,
        config.rotational_stiffness,
        config.damping_ratio,
    );
    let setup = (|| -> Result<_, String> {
        let robot = Robot::new(&config.address, realtime)
            .map_err(|e| format!("cannot connect to the Franka at {}: {e}", config.address))?;
        let model = robot
            .load_model()
            .map_err(|e| format!("cannot load the Franka's model: {e}"))?;
        let initial = robot
            .read_once()
            .map_err(|e| format!("cannot read the Franka's state: {e}"))?;
        Ok((robot, model, initial))
    })();
    let (robot, model, initial) = match setup {
        Ok(s) => s,
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    // The orientation is held where it was at start (the thesis's setup).
    let (_, r0) = law::decompose(&initial.O_T_EE);
    let orientation_d = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r0));
    shared
        .target
        .write(&bits(&law::object_centre(&initial.O_T_EE, &offset)));
    publish(
        &shared,
        &initial.O_T_EE,
        &Vec3::zeros(),
        &initial.O_F_ext_hat_K,
    );
    let result = (|| -> Result<(), String> {
        let mut loop_ = robot
            .start_torque_control()
            .map_err(|e| format!("cannot start torque control: {e}"))?;
        let _ = ready.send(Ok(()));
        loop {
            let (state, _) = loop_
                .read_once()
                .map_err(|e| format!("the robot stopped the control loop: {e}"))?;
            let j = Jacobian::from_column_slice(&model.zero_jacobian(Frame::EndEffector, &state));
            let velocity = law::linear_velocity(&j, &state.dq);
            publish(&shared, &state.O_T_EE, &velocity, &state.O_F_ext_hat_K);
            if shared.stop.load(Ordering::Acquire) {
                loop_
                    .write_once(&motion_finished(Torques::new([0.0; 7])))
                    .map_err(|e| e.to_string())?;
                return Ok(());
            }
            let target = shared
                .target
                .read()
                .map_or(Vec3::zeros(), |(_, w)| vec_of(&w));
            let (p, r) = law::decompose(&state.O_T_EE);
            let p_d = law::ee_target(&target, &r0, &offset);
            let tau = law::impedance_torques(
                &j,
                &state.dq,
                &model.coriolis(&state),
                &p,
                &r,
                &p_d,
                &orientation_d,
                &k,
                &d,
            );
            loop_
                .write_once(&Torques::new(tau))
                .map_err(|e| format!("cannot command the robot: {e}"))?;
        }
    })();
    if let Err(e) = result {
        *shared.error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e.clone());
        shared.failed.store(true, Ordering::Release);
        let _ = ready.send(Err(e));
    }
}

/// The tick's end of the connection.
pub struct Connection {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    netft: Option<NetFt>,
    offset: Vec3,
    sign: f64,
    timeout: Duration,
    ft_silence: Duration,
    seen: u64,
    hold: Option<Vec3>,
    last_position: Vec3,
    started: Instant,
    detail: String,
}

impl Connection {
    /// Connects (robot first, then the F/T sensor) and starts the loop.
    pub fn open(config: &FrankaConfig) -> Result<Connection, String> {
        let shared = Arc::new(Shared::default());
        let (ready, wait) = std::sync::mpsc::sync_channel(1);
        let thread = {
            let (config, shared) = (config.clone(), shared.clone());
            std::thread::Builder::new()
                .name("franka-control".into())
                .spawn(move || control(config, shared, ready))
                .map_err(|e| format!("cannot start the Franka control thread: {e}"))?
        };
        let started_by =
            Duration::from_secs_f64(config.connect_timeout_s) + Duration::from_secs(30);
        match wait.recv_timeout(started_by) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                let _ = thread.join();
                return Err(e);
            }
            Err(_) => {
                shared.stop.store(true, Ordering::Release);
                return Err(format!(
                    "the Franka at {} did not start its control loop within {:.0} s",
                    config.address,
                    started_by.as_secs_f64()
                ));
            }
        }
        let mut connection = Connection {
            shared,
            thread: Some(thread),
            netft: None,
            offset: Vec3::from(config.grasp_offset),
            sign: config.sensor_sign,
            timeout: Duration::from_secs_f64(config.state_timeout_s),
            ft_silence: Duration::from_secs_f64(config.ft_silence_s),
            seen: 0,
            hold: None,
            last_position: Vec3::zeros(),
            started: Instant::now(),
            detail: String::with_capacity(256),
        };
        if let Some(ft) = &config.ft_sensor {
            connection.netft = Some(NetFt::connect(ft)?);
        }
        Ok(connection)
    }

    fn fault(&mut self, what: &'static str, detail: &str) -> Fault {
        self.detail.clear();
        let room = self.detail.capacity();
        self.detail.push_str(&detail[..detail.len().min(room)]);
        Fault { what }
    }

    pub fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        if self.shared.failed.load(Ordering::Acquire) {
            let why = self
                .shared
                .error
                .lock()
                .ok()
                .and_then(|e| e.clone())
                .unwrap_or_default();
            return Err(self.fault("franka: the control loop stopped", &why));
        }
        let target = if command.hold {
            *self.hold.get_or_insert(self.last_position)
        } else {
            self.hold = None;
            command.target
        };
        self.shared.target.write(&bits(&target));
        // The robot's clock paces the run: wait for the next state.
        let deadline = Instant::now() + self.timeout;
        let words = loop {
            if let Some((n, w)) = self.shared.state.read() {
                if n > self.seen {
                    self.seen = n;
                    break w;
                }
            }
            if Instant::now() > deadline {
                return Err(self.fault(
                    "franka: no robot state within state_timeout_s",
                    "the control thread delivered no new state in time",
                ));
            }
            std::hint::spin_loop();
        };
        let mut pose = [0.0; 16];
        for (p, w) in pose.iter_mut().zip(&words[..16]) {
            *p = f64::from_bits(*w);
        }
        let velocity = vec_of(&words[16..19]);
        let mut ext = [0.0; 6];
        for (e, w) in ext.iter_mut().zip(&words[19..25]) {
            *e = f64::from_bits(*w);
        }
        let position = law::object_centre(&pose, &self.offset);
        self.last_position = position;
        let wrench = match &self.netft {
            None => law::interaction_from_external(&ext),
            Some(ft) => {
                if ft.age() > self.ft_silence {
                    return Err(self.fault(
                        "franka: the F/T sensor went silent",
                        "no Net F/T record within ft_silence_s",
                    ));
                }
                if let Some(status) = ft.status_error() {
                    let text = format!("Net F/T status word {status:#010x}");
                    return Err(self.fault("franka: the F/T sensor reports an error", &text));
                }
                let reading = ft.latest().map_or(Wrench::ZERO, |s| s.wrench);
                let (_, r) = law::decompose(&pose);
                law::interaction_from_sensor(&reading, &r, &Matrix3::identity(), self.sign)
            }
        };
        Ok(RobotState {
            t: self.started.elapsed().as_secs_f64(),
            position,
            velocity,
            wrench,
        })
    }

    pub fn fault_detail(&self) -> Option<&str> {
        (!self.detail.is_empty()).then_some(self.detail.as_str())
    }
}

impl Drop for Connection {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
