//! The control thread: it owns the robot. Before the run it makes the
//! approach ([`crate::approach`]) from wherever the arm stands to the
//! scenario's start; during the run it tracks the newest target the tick
//! handed over ([`crate::connection`]); when asked to stop it holds where the
//! arm is, ramps its torques down and finishes the motion, so the robot's
//! own idle hold takes over without a step. Every cycle's torques are
//! rate-limited (libfranka's `limitRate`, against the torques the robot
//! last received) and the Cartesian wrench behind them is capped, so no
//! command can trip the control box's `controller_torque_discontinuity`.

use crate::approach::{step_towards, MinimumJerk};
use crate::cycle_work::{self, CycleWork};
use crate::law::{self, Jacobian, WrenchCap};
use crate::{
    FrankaConfig, Realtime, APPROACH_ACCELERATION, APPROACH_MIN_DURATION, APPROACH_SETTLE_S,
};
use franka::{
    limit_rate_torques, motion_finished, Frame, FrankaError, Model, RealtimeConfig, Robot,
    RobotState, Torques,
};
use mmt_framework::seqlock::LatestWords;
use mmt_framework::signals::Vec3;
use nalgebra::{Rotation3, UnitQuaternion};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::SyncSender;
use std::sync::{Arc, Mutex, OnceLock};
use std::thread::Thread;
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
pub(crate) struct Shared {
    pub(crate) target: LatestWords<3>,
    pub(crate) state: LatestWords<STATE_WORDS>,
    pub(crate) stop: AtomicBool,
    pub(crate) failed: AtomicBool,
    /// Why the control loop ended; written once, read on the fault path only.
    pub(crate) error: Mutex<Option<String>>,
    /// The tick's thread, woken by each new state (set at the first exchange).
    pub(crate) waiter: OnceLock<Thread>,
    /// The fastest commanded torque change so far, N·m/s (f64 bits).
    pub(crate) peak_torque_rate: std::sync::atomic::AtomicU64,
    /// The control loop's work per cycle, from a state read to its torques.
    pub(crate) work: CycleWork,
    /// The approach made before the run.
    pub(crate) approach: OnceLock<Approach>,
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
    pub(crate) fn wake(&self) {
        if let Some(t) = self.waiter.get() {
            t.unpark();
        }
    }

    pub(crate) fn fail(&self, why: String) {
        *self.error.lock().unwrap_or_else(|p| p.into_inner()) = Some(why);
        self.failed.store(true, Ordering::Release);
        self.wake();
    }
}

/// What the control thread tells [`Connection::open`] while it sets up.
pub(crate) enum Progress {
    /// It entered a step of the handshake.
    Step(&'static str),
    /// The torque loop runs; the approach takes this long, s.
    Approaching(f64),
    /// The arm stands at the start: the run may begin.
    Ready,
    /// It gave up, saying why.
    Failed(String),
}

pub(crate) fn bits(v: &Vec3) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

pub(crate) fn vec_of(w: &[u64]) -> Vec3 {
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
    /// Moving to the start along the path, `t` s into it.
    Approach { path: MinimumJerk, t: f64 },
    /// Tracking the tick's targets.
    Track,
    /// Holding where it was when asked to stop, then ramping down.
    Stop { hold: Vec3, cycles: u32 },
}

/// Where the approach goes: from where the arm stood to the start, and how
/// close it must settle.
struct Course {
    here: Vec3,
    goal: Vec3,
    tolerance: f64,
}

impl Phase {
    /// This cycle's desired object centre, the object at `centre` moving
    /// at `velocity`; the phase moves on (to tracking once the approach has
    /// settled, telling `say`) or gives up (an approach that never settles).
    fn desired(
        &mut self,
        centre: Vec3,
        velocity: Vec3,
        tracked: Vec3,
        course: &Course,
        shared: &Shared,
        say: &impl Fn(Progress),
    ) -> Result<Vec3, String> {
        let goal = course.goal;
        match self {
            Phase::Approach { path, t } => {
                *t += CYCLE_S;
                let settled = (centre - goal).norm() <= course.tolerance && velocity.norm() < 0.01;
                if *t >= path.duration() && settled {
                    let _ = shared.approach.set(Approach {
                        from: course.here,
                        to: goal,
                        planned_s: path.duration(),
                        took_s: *t,
                        settled_error: (centre - goal).norm(),
                    });
                    say(Progress::Ready);
                    *self = Phase::Track;
                    Ok(goal)
                } else if *t >= path.duration() + APPROACH_SETTLE_S {
                    Err(format!(
                        "approach unsettled: {:.1} mm off the start after {:.1} s (approach_tolerance {:.1} mm)",
                        (centre - goal).norm() * 1e3,
                        *t,
                        course.tolerance * 1e3
                    ))
                } else {
                    Ok(path.at(*t))
                }
            }
            Phase::Track => Ok(shared.target.read().map_or(tracked, |(_, w)| vec_of(&w))),
            Phase::Stop { hold, cycles } => {
                *cycles += 1;
                Ok(*hold)
            }
        }
    }

    /// True once the stop has held long enough: the torques ramp to zero.
    fn releasing(&self) -> bool {
        matches!(self, Phase::Stop { cycles, .. } if *cycles > HOLD_CYCLES)
    }

    /// True when the motion is to be finished with `tau`: released and
    /// ramped down, or out of time to ramp.
    fn finishes(&self, tau: &[f64; 7]) -> bool {
        let ramped = tau.iter().all(|t| t.abs() < 1e-3);
        matches!(self, Phase::Stop { cycles, .. }
            if *cycles > HOLD_CYCLES && (ramped || *cycles > HOLD_CYCLES + RAMP_CYCLES))
    }
}

/// Keeps the fastest change of a commanded joint torque so far, N·m/s.
fn record_torque_rate(shared: &Shared, tau: &[f64; 7], last: &[f64; 7]) {
    let fastest = tau
        .iter()
        .zip(last)
        .map(|(a, b)| (a - b).abs() / CYCLE_S)
        .fold(0.0, f64::max);
    let peak = &shared.peak_torque_rate;
    if fastest > f64::from_bits(peak.load(Ordering::Relaxed)) {
        peak.store(fastest.to_bits(), Ordering::Relaxed);
    }
}

/// The handshake: connect, load the model, read the first state, each
/// step told to `say` so that a stall is named.
fn handshake(
    config: &FrankaConfig,
    say: &impl Fn(Progress),
) -> Result<(Robot, Model, RobotState), String> {
    let realtime = match config.realtime {
        Realtime::Enforce => RealtimeConfig::Enforce,
        Realtime::Ignore => RealtimeConfig::Ignore,
    };
    say(Progress::Step("connecting (the FCI handshake)"));
    let deadline = Instant::now() + Duration::from_secs_f64(config.connect_timeout_s);
    let robot = connect(&config.address, realtime, deadline)?;
    say(Progress::Step("loading the robot's model"));
    let model = (robot.load_model()).map_err(|e| format!("cannot load the Franka's model: {e}"))?;
    say(Progress::Step("reading the first robot state"));
    let initial =
        (robot.read_once()).map_err(|e| format!("cannot read the Franka's state: {e}"))?;
    Ok((robot, model, initial))
}

/// The control thread's body: the handshake, then the 1 kHz torque loop
/// (approach, tracking, stop). Its failure is kept in `shared` and told.
pub(crate) fn control(
    config: FrankaConfig,
    start: Option<Vec3>,
    shared: Arc<Shared>,
    progress: SyncSender<Progress>,
) {
    let say = |p| {
        let _ = progress.send(p);
    };
    let (robot, model, initial) = match handshake(&config, &say) {
        Ok(h) => h,
        Err(e) => return say(Progress::Failed(e)),
    };
    if let Err(e) = torque_loop(&config, start, &shared, &say, &robot, &model, &initial) {
        shared.fail(e.clone());
        say(Progress::Failed(e));
    }
}

/// The torque loop, from the first torque cycle until the motion is
/// finished after a stop, or the robot ends it (its error returned).
fn torque_loop(
    config: &FrankaConfig,
    start: Option<Vec3>,
    shared: &Shared,
    say: &impl Fn(Progress),
    robot: &Robot,
    model: &Model,
    initial: &RobotState,
) -> Result<(), String> {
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
    // The orientation is held where it was at start (the thesis's setup).
    let (_, r0) = law::decompose(&initial.O_T_EE);
    let orientation_d = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r0));
    let here = law::object_centre(&initial.O_T_EE, &offset);
    let course = Course {
        here,
        goal: start.unwrap_or(here),
        tolerance: config.approach_tolerance,
    };
    shared.target.write(&bits(&course.goal));
    publish(
        shared,
        &initial.O_T_EE,
        &Vec3::zeros(),
        &initial.O_F_ext_hat_K,
        initial.time.as_secs_f64(),
    );
    say(Progress::Step("starting torque control"));
    let path = MinimumJerk::new(
        here,
        course.goal,
        config.approach_speed,
        APPROACH_ACCELERATION,
        APPROACH_MIN_DURATION,
    );
    let mut phase = Phase::Approach { path, t: 0.0 };
    let mut tracked = here;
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
            shared,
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
        let desired = phase.desired(centre, velocity, tracked, &course, shared, say)?;
        tracked = step_towards(&tracked, &desired, max_step);
        let p_d = law::ee_target(&tracked, &r0, &offset);
        let tau = match phase.releasing() {
            true => [0.0; 7],
            false => law::impedance_torques(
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
            ),
        };
        let tau = limit_rate_torques(&rate, &tau, &state.tau_J_d)
            .map_err(|e| format!("the impedance law gave no torque: {e}"))?;
        record_torque_rate(shared, &tau, &state.tau_J_d);
        if phase.finishes(&tau) {
            loop_
                .write_once(&motion_finished(Torques::new(tau)))
                .map_err(|e| format!("cannot finish the motion: {e}"))?;
            return Ok(());
        }
        shared.work.record(read.elapsed());
        loop_
            .write_once(&Torques::new(tau))
            .map_err(|e| format!("cannot command the robot: {e}"))?;
    }
}
