//! The franka-rs side: the control thread and the tick's hand-over.
//!
//! The control thread owns the robot. Before the run it makes the approach
//! ([`crate::approach`]) from wherever the arm stands to the scenario's
//! start; during the run it tracks the newest target the tick handed over;
//! when the connection is dropped it holds where the arm is, ramps its
//! torques down and finishes the motion, so the robot's own idle hold takes
//! over without a step. Every cycle's torques are rate-limited
//! (libfranka's `limitRate`, against the torques the robot last received)
//! and the Cartesian wrench behind them is capped, so no command can trip
//! the control box's `controller_torque_discontinuity`.

use crate::approach::{step_towards, MinimumJerk};
use crate::cycle_work::{self, CycleWork, WorkSummary};
use crate::law::{self, Jacobian, WrenchCap};
use crate::{
    FrankaConfig, Realtime, APPROACH_ACCELERATION, APPROACH_MIN_DURATION, APPROACH_SETTLE_S,
};
use franka::{
    limit_rate_torques, motion_finished, Frame, FrankaError, RealtimeConfig, Robot, Torques,
};
use mmt_framework::plugin::{Fault, RobotCommand, RobotState};
use mmt_framework::seqlock::LatestWords;
use mmt_framework::signals::{Vec3, Wrench};
use mmt_netft::NetFt;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender};
use std::sync::{Arc, Mutex, OnceLock};
use std::thread::{JoinHandle, Thread};
use std::time::{Duration, Instant};

/// Words of a published state: O_T_EE (16), EE linear velocity (3),
/// O_F_ext_hat_K (6), robot time (1).
const STATE_WORDS: usize = 26;

/// The robot's control period, s.
const CYCLE_S: f64 = cycle_work::FCI_CYCLE_S;

/// Cycles the arm holds still at the end before its torques ramp down.
const HOLD_CYCLES: u32 = 300;

/// Cycles the torque ramp-down may take at most.
const RAMP_CYCLES: u32 = 500;

#[derive(Default)]
struct Shared {
    target: LatestWords<3>,
    state: LatestWords<STATE_WORDS>,
    stop: AtomicBool,
    failed: AtomicBool,
    /// Why the control loop ended; written once, read on the fault path only.
    error: Mutex<Option<String>>,
    /// The tick's thread, woken by each new state (set at the first exchange).
    waiter: OnceLock<Thread>,
    /// The fastest commanded torque change so far, N·m/s (f64 bits).
    peak_torque_rate: std::sync::atomic::AtomicU64,
    /// The control loop's work per cycle, from a state read to its torques.
    work: CycleWork,
    /// The approach made before the run.
    approach: OnceLock<Approach>,
}

/// The approach the driver made before the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    /// Where the object centre stood when the driver connected, world, m.
    pub from: Vec3,
    /// The scenario's start, world, m.
    pub to: Vec3,
    /// The planned minimum-jerk duration, s.
    pub planned_s: f64,
    /// From the first torque cycle until the arm settled at the start, s.
    pub took_s: f64,
    /// How far from the start the object centre settled, m.
    pub settled_error: f64,
}

impl Shared {
    fn wake(&self) {
        if let Some(t) = self.waiter.get() {
            t.unpark();
        }
    }

    fn fail(&self, why: String) {
        *self.error.lock().unwrap_or_else(|p| p.into_inner()) = Some(why);
        self.failed.store(true, Ordering::Release);
        self.wake();
    }
}

/// What the control thread tells [`Connection::open`] while it sets up.
enum Progress {
    /// It entered a step of the handshake.
    Step(&'static str),
    /// The torque loop runs; the approach takes this long, s.
    Approaching(f64),
    /// The arm stands at the start: the run may begin.
    Ready,
    /// It gave up, saying why.
    Failed(String),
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

fn publish(shared: &Shared, pose: &[f64; 16], velocity: &Vec3, ext: &[f64; 6], time: f64) {
    let mut w = [0u64; STATE_WORDS];
    for (o, x) in w.iter_mut().zip(
        pose.iter()
            .chain(velocity.iter())
            .chain(ext)
            .chain(std::iter::once(&time)),
    ) {
        *o = x.to_bits();
    }
    shared.state.write(&w);
    shared.wake();
}

/// Connects, retrying a connect that timed out until `deadline`: a control
/// box (or franka-sim) with a short listen queue drops the SYN that arrives
/// just behind [`crate::probe`]'s connection.
fn connect(address: &str, realtime: RealtimeConfig, deadline: Instant) -> Result<Robot, String> {
    loop {
        match Robot::new(address, realtime) {
            Ok(r) => return Ok(r),
            Err(FrankaError::Network(m)) if m.contains("timeout") && Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) => return Err(format!("cannot connect to the Franka at {address}: {e}")),
        }
    }
}

/// Where the control loop is in its life.
enum Phase {
    /// Moving to the start along the path; `settled` cycles within tolerance.
    Approach { path: MinimumJerk, t: f64 },
    /// Tracking the tick's targets.
    Track,
    /// Holding where it was when asked to stop, then ramping down.
    Stop { hold: Vec3, cycles: u32 },
}

/// The control thread's body: connect, approach, then the 1 kHz torque loop.
fn control(
    config: FrankaConfig,
    start: Option<Vec3>,
    shared: Arc<Shared>,
    progress: SyncSender<Progress>,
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
    let cap = WrenchCap {
        force: config.max_force,
        moment: config.max_moment,
    };
    let rate = [config.max_torque_rate; 7];
    let max_step = config.max_target_speed * CYCLE_S;
    let say = |p| {
        let _ = progress.send(p);
    };
    say(Progress::Step("connecting (the FCI handshake)"));
    let deadline = Instant::now() + Duration::from_secs_f64(config.connect_timeout_s);
    let robot = match connect(&config.address, realtime, deadline) {
        Ok(r) => r,
        Err(e) => return say(Progress::Failed(e)),
    };
    say(Progress::Step("loading the robot's model"));
    let model = match robot.load_model() {
        Ok(m) => m,
        Err(e) => {
            return say(Progress::Failed(format!(
                "cannot load the Franka's model: {e}"
            )))
        }
    };
    say(Progress::Step("reading the first robot state"));
    let initial = match robot.read_once() {
        Ok(s) => s,
        Err(e) => {
            return say(Progress::Failed(format!(
                "cannot read the Franka's state: {e}"
            )))
        }
    };
    // The orientation is held where it was at start (the thesis's setup).
    let (_, r0) = law::decompose(&initial.O_T_EE);
    let orientation_d = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r0));
    let here = law::object_centre(&initial.O_T_EE, &offset);
    let goal = start.unwrap_or(here);
    shared.target.write(&bits(&goal));
    publish(
        &shared,
        &initial.O_T_EE,
        &Vec3::zeros(),
        &initial.O_F_ext_hat_K,
        initial.time.as_secs_f64(),
    );
    say(Progress::Step("starting torque control"));
    let path = MinimumJerk::new(
        here,
        goal,
        config.approach_speed,
        APPROACH_ACCELERATION,
        APPROACH_MIN_DURATION,
    );
    let mut phase = Phase::Approach { path, t: 0.0 };
    let mut tracked = here;
    let result = (|| -> Result<(), String> {
        let mut loop_ = robot
            .start_torque_control()
            .map_err(|e| format!("cannot start torque control: {e}"))?;
        say(Progress::Approaching(path.duration()));
        loop {
            let (state, _) = loop_
                .read_once()
                .map_err(|e| format!("the robot stopped the control loop: {e}"))?;
            let read = Instant::now();
            let j = Jacobian::from_column_slice(&model.zero_jacobian(Frame::EndEffector, &state));
            let velocity = law::linear_velocity(&j, &state.dq);
            publish(
                &shared,
                &state.O_T_EE,
                &velocity,
                &state.O_F_ext_hat_K,
                state.time.as_secs_f64(),
            );
            let (p, r) = law::decompose(&state.O_T_EE);
            let centre = p + r * offset;
            if shared.stop.load(Ordering::Acquire) && !matches!(phase, Phase::Stop { .. }) {
                phase = Phase::Stop {
                    hold: centre,
                    cycles: 0,
                };
            }
            let desired = match &mut phase {
                Phase::Approach { path, t } => {
                    *t += CYCLE_S;
                    let settled = (centre - goal).norm() <= config.approach_tolerance
                        && velocity.norm() < 0.01;
                    if *t >= path.duration() && settled {
                        let _ = shared.approach.set(Approach {
                            from: here,
                            to: goal,
                            planned_s: path.duration(),
                            took_s: *t,
                            settled_error: (centre - goal).norm(),
                        });
                        say(Progress::Ready);
                        phase = Phase::Track;
                        goal
                    } else if *t >= path.duration() + APPROACH_SETTLE_S {
                        return Err(format!(
                            "approach unsettled: {:.1} mm off the start after {:.1} s (approach_tolerance {:.1} mm)",
                            (centre - goal).norm() * 1e3,
                            *t,
                            config.approach_tolerance * 1e3
                        ));
                    } else {
                        path.at(*t)
                    }
                }
                Phase::Track => shared.target.read().map_or(tracked, |(_, w)| vec_of(&w)),
                Phase::Stop { hold, cycles } => {
                    *cycles += 1;
                    *hold
                }
            };
            tracked = step_towards(&tracked, &desired, max_step);
            let p_d = law::ee_target(&tracked, &r0, &offset);
            let mut tau = law::impedance_torques(
                &j,
                &state.dq,
                &model.coriolis(&state),
                &p,
                &r,
                &p_d,
                &orientation_d,
                &k,
                &d,
                &cap,
            );
            if let Phase::Stop { cycles, .. } = phase {
                if cycles > HOLD_CYCLES {
                    tau = [0.0; 7];
                }
            }
            let tau = limit_rate_torques(&rate, &tau, &state.tau_J_d)
                .map_err(|e| format!("the impedance law gave no torque: {e}"))?;
            let fastest = tau
                .iter()
                .zip(&state.tau_J_d)
                .map(|(a, b)| (a - b).abs() / CYCLE_S)
                .fold(0.0, f64::max);
            let peak = &shared.peak_torque_rate;
            if fastest > f64::from_bits(peak.load(Ordering::Relaxed)) {
                peak.store(fastest.to_bits(), Ordering::Relaxed);
            }
            if let Phase::Stop { cycles, .. } = phase {
                let ramped = tau.iter().all(|t| t.abs() < 1e-3);
                if cycles > HOLD_CYCLES && (ramped || cycles > HOLD_CYCLES + RAMP_CYCLES) {
                    loop_
                        .write_once(&motion_finished(Torques::new(tau)))
                        .map_err(|e| format!("cannot finish the motion: {e}"))?;
                    return Ok(());
                }
            }
            shared.work.record(read.elapsed());
            loop_
                .write_once(&Torques::new(tau))
                .map_err(|e| format!("cannot command the robot: {e}"))?;
        }
    })();
    if let Err(e) = result {
        shared.fail(e.clone());
        say(Progress::Failed(e));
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
