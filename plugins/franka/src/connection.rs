//! The tick's end of the connection: it starts the control thread
//! ([`crate::control`]), waits for the arm to stand at the start, then each
//! tick hands the target over and waits for the robot's next state, and at
//! the end asks the thread to stop and reads how the robot ended.

use crate::control::{bits, control, vec_of, Approach, Progress, Shared};
use crate::cycle_work::{self, WorkSummary};
use crate::law;
use crate::{FrankaConfig, APPROACH_SETTLE_S};
use mmt_framework::plugin::{Fault, RobotCommand, RobotState};
use mmt_framework::signals::{Vec3, Wrench};
use mmt_netft::NetFt;
use nalgebra::Matrix3;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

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
}

/// The robot's own reason in the control thread's error: the fault's own
/// words say the loop ended and that it is franka's, and its detail has
/// room for the reason (the reflex), not for saying either twice.
fn robot_reason(why: &str) -> &str {
    let reason = why
        .strip_prefix("the robot stopped the control loop: ")
        .unwrap_or(why);
    reason.strip_prefix("libfranka: ").unwrap_or(reason)
}

/// How many times its planned duration the approach to the start may take
/// on the wall clock before it counts as stalled.
const APPROACH_WALL_SLACK: f64 = 3.0;

/// Waits for the control thread to get the arm to the start, naming the
/// step that stalled if it does not within its bound.
fn await_ready(progress: &Receiver<Progress>, config: &FrankaConfig) -> Result<(), String> {
    let mut step = "starting the control thread";
    let mut deadline = Instant::now() + Duration::from_secs_f64(config.handshake_timeout_s);
    let mut approaching = false;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match progress.recv_timeout(left) {
            Ok(Progress::Step(s)) => step = s,
            Ok(Progress::Approaching(seconds)) => {
                approaching = true;
                step = "approaching the start";
                // The approach runs on the robot's clock; a simulated arm on
                // a loaded machine runs slower than the wall (CI saw
                // franka-sim miss a 1 s margin), so the wall bound is wide.
                let wall = APPROACH_WALL_SLACK * (seconds + APPROACH_SETTLE_S) + 1.0;
                deadline = Instant::now() + Duration::from_secs_f64(wall);
            }
            Ok(Progress::Ready) => return Ok(()),
            Ok(Progress::Failed(e)) => return Err(e),
            Err(RecvTimeoutError::Disconnected) => {
                return Err(format!("the Franka control thread ended while {step}"))
            }
            Err(RecvTimeoutError::Timeout) => {
                return Err(if approaching {
                    "the approach to the start did not finish in time".to_string()
                } else {
                    format!(
                        "{step} stalled: no progress within handshake_timeout_s = {:.1} s",
                        config.handshake_timeout_s
                    )
                })
            }
        }
    }
}

impl Connection {
    /// Connects (robot first, then the F/T sensor), makes the approach to
    /// `start` and returns once the arm stands there.
    pub fn open(config: &FrankaConfig, start: Option<Vec3>) -> Result<Connection, String> {
        let shared = Arc::new(Shared::default());
        let (tell, progress) = std::sync::mpsc::sync_channel(16);
        let thread = {
            let (config, shared) = (config.clone(), shared.clone());
            std::thread::Builder::new()
                .name("franka-control".into())
                .spawn(move || control(config, start, shared, tell))
                .map_err(|e| format!("cannot start the Franka control thread: {e}"))?
        };
        if let Err(e) = await_ready(&progress, config) {
            shared.stop.store(true, Ordering::Release);
            // A thread stuck in a stalled handshake is left to its own
            // timeouts; one that failed has ended and is joined.
            if thread.is_finished() {
                let _ = thread.join();
            }
            return Err(robot_reason(&e).to_string());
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
        };
        if let Some(ft) = &config.ft_sensor {
            connection.netft = Some(NetFt::connect(ft)?);
        }
        Ok(connection)
    }

    fn fault(&self, what: &'static str, detail: &str) -> Fault {
        Fault::device(what).with_detail(detail)
    }

    /// The robot's own error, when its control loop has ended.
    fn robot_error(&mut self) -> Option<Fault> {
        if !self.shared.failed.load(Ordering::Acquire) {
            return None;
        }
        let why = self
            .shared
            .error
            .lock()
            .ok()
            .and_then(|e| e.clone())
            .unwrap_or_default();
        let reason = cycle_work::explain(robot_reason(&why), &self.cycle_work());
        Some(self.fault("franka: the robot ended the control loop", &reason))
    }

    pub fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        if let Some(f) = self.robot_error() {
            return Err(f);
        }
        if self.shared.waiter.get().is_none() {
            let _ = self.shared.waiter.set(std::thread::current());
        }
        let target = if command.hold {
            *self.hold.get_or_insert(self.last_position)
        } else {
            self.hold = None;
            command.target
        };
        self.shared.target.write(&bits(&target));
        // The robot's clock paces the run: sleep until the control thread
        // publishes the next state (it unparks this thread), or the robot
        // says why it stopped.
        let deadline = Instant::now() + self.timeout;
        let words = loop {
            if let Some((n, w)) = self.shared.state.read() {
                if n > self.seen {
                    self.seen = n;
                    break w;
                }
            }
            if let Some(f) = self.robot_error() {
                return Err(f);
            }
            let now = Instant::now();
            if now > deadline {
                // The robot's own error, if it arrived meanwhile, comes first.
                std::thread::sleep(Duration::from_millis(5));
                if let Some(f) = self.robot_error() {
                    return Err(f);
                }
                return Err(self.fault(
                    "franka: no robot state within state_timeout_s",
                    "the control box sent no state in time, and the robot reported no error: it stopped, or the network to it dropped",
                ));
            }
            std::thread::park_timeout(deadline - now);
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
        let time = f64::from_bits(words[25]);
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
            t: time,
            position,
            velocity,
            wrench,
        })
    }

    pub fn approach(&self) -> Option<Approach> {
        self.shared.approach.get().copied()
    }

    pub fn peak_torque_rate(&self) -> f64 {
        f64::from_bits(self.shared.peak_torque_rate.load(Ordering::Relaxed))
    }

    pub fn cycle_work(&self) -> WorkSummary {
        self.shared.work.summary()
    }

    /// Holds, ramps the torques down and finishes the motion; the robot's
    /// error if the loop ended in one.
    pub fn finish(&mut self) -> Result<(), String> {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        match self.shared.error.lock().ok().and_then(|e| e.clone()) {
            Some(e) => Err(robot_reason(&e).to_string()),
            None => Ok(()),
        }
    }
}

impl Drop for Connection {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
