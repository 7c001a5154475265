//! `franka`: the robot driver for a Franka arm (FR3 or Panda) holding the
//! grasped object under Cartesian impedance control (§6.1), over
//! [franka-rs](https://crates.io/crates/franka-rs), the pure-Rust FCI
//! client, linked with the `franka` cargo feature.
//!
//! A control thread runs franka-rs's torque loop at the robot's 1 kHz: each
//! cycle it reads the state, publishes it, takes the newest target and
//! answers with the torques of the impedance law ([`law`]). The remote
//! site's `exchange` hands the target over and waits for the next state,
//! so the robot's clock paces the run ([`mmt_framework::plugin::RobotDriver::paces`]).
//! Both directions go through lock-free slots ([`mmt_framework::seqlock`]).
//! The wrench comes from an ATI Net F/T when one is configured
//! ([`mmt_netft`]), else from the robot's own external wrench estimate.
//!
//! Its lifecycle: `configure` only tries the control box's port, with
//! `connect_timeout_s`, so a missing or unreachable robot is a clear error
//! of the environment in bounded time, not a hang. `activate`, right before
//! the first tick, connects, starts the control loop and approaches the
//! scenario's start; `deactivate`, after the last, holds, ramps the torques
//! down, finishes the motion and reports how the robot ended (a reflex is
//! the run's safe stop, in `report.md` and the log's `/stop`).

#![warn(missing_docs)]

pub mod approach;
pub mod cycle_work;
pub mod law;

#[cfg(feature = "franka")]
mod connection;
#[cfg(feature = "franka")]
mod control;

use mmt_framework::plugin::{Fault, RobotArgs, RobotCommand, RobotDriver, RobotState};
use mmt_framework::registry::{Configure, RobotFamily};
use mmt_framework::{check, params::PluginConfig};
use mmt_netft::NetFtConfig;
use serde::{Deserialize, Serialize};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

/// FCI's command port on the control box.
pub const FCI_PORT: u16 = 1337;

/// Whether franka-rs insists on a real-time kernel and SCHED_FIFO.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Realtime {
    /// Refuse to run without them (libfranka's default; what a real arm wants).
    #[default]
    Enforce,
    /// Run anyway (franka-sim, exploratory work).
    Ignore,
}

/// Config of [`Franka`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[plugin_config(impedance = robot_impedance, preflight = check_preflight)]
#[serde(default, deny_unknown_fields)]
pub struct FrankaConfig {
    /// The control box (FCI enabled in Desk).
    ///
    /// The control box's address (hostname or IP, optionally `:port`).
    #[param(unit = "-", range = "host[:port]")]
    pub address: String,
    /// Require a PREEMPT_RT kernel and SCHED_FIFO (Enforce) or not.
    ///
    /// Real-time policy passed to franka-rs.
    #[param(unit = "-", range = "Enforce | Ignore")]
    pub realtime: Realtime,
    /// Translational impedance stiffness K.
    ///
    /// Translational stiffness K, N/m (the thesis's impedance controller).
    #[param(unit = "N/m")]
    #[serde(deserialize_with = "check::positive")]
    pub stiffness: f64,
    /// Rotational impedance stiffness (the orientation is held).
    ///
    /// Rotational stiffness, N·m/rad.
    #[param(unit = "N m/rad")]
    #[serde(deserialize_with = "check::positive")]
    pub rotational_stiffness: f64,
    /// Zeta of D = 2 zeta sqrt(K).
    ///
    /// Damping ratio ζ of D = 2 ζ √K.
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::positive")]
    pub damping_ratio: f64,
    /// The object centre in the end-effector frame.
    #[param(unit = "m", range = "vector")]
    pub grasp_offset: [f64; 3],
    /// ATI Net F/T (address, counts per unit, bias); None: the robot's own
    /// estimate.
    ///
    /// The F/T sensor; None: the robot's external wrench estimate.
    #[param(unit = "-", range = "Net F/T config or None")]
    pub ft_sensor: Option<NetFtConfig>,
    /// A F/T sample older than this is a fault (the watchdog of the sensor).
    ///
    /// A sensor whose newest sample is older than this is a fault, s.
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::positive")]
    pub ft_silence_s: f64,
    /// Turns the sensor's reading into the force on the object.
    ///
    /// Sign that turns the sensor's reading into the interaction wrench.
    #[param(unit = "-", range = "finite")]
    #[serde(deserialize_with = "check::finite")]
    pub sensor_sign: f64,
    /// How long to try the control box before a clear error.
    ///
    /// How long to try the control box before giving up, s.
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::positive")]
    pub connect_timeout_s: f64,
    /// Longest wait for the next robot state in a tick (a fault past it).
    #[param(unit = "s", range = "(0, 1]")]
    #[serde(deserialize_with = "state_timeout")]
    pub state_timeout_s: f64,
    /// Longest the handshake may take, connect to the first control cycle
    /// (names the stalled step).
    ///
    /// Longest the handshake may take, from connecting to the control
    /// loop's first cycle, s.
    #[param(unit = "s", range = "(0, 3600]")]
    #[serde(deserialize_with = "check::positive_duration")]
    pub handshake_timeout_s: f64,
    /// Peak speed of the minimum-jerk approach to the scenario's start before
    /// the run.
    #[param(unit = "m/s", range = "(0, 0.5]")]
    #[serde(deserialize_with = "approach_speed")]
    pub approach_speed: f64,
    /// How close to the start the approach must settle before the run begins.
    #[param(unit = "m", range = "(0, 0.1]")]
    #[serde(deserialize_with = "approach_tolerance")]
    pub approach_tolerance: f64,
    /// Fastest the tracked target moves: a jump in the command becomes a
    /// bounded motion.
    ///
    /// Fastest the tracked target may move, m/s.
    #[param(unit = "m/s", range = "(0, 2]")]
    #[serde(deserialize_with = "check::speed")]
    pub max_target_speed: f64,
    /// Rate limit on each commanded joint torque (the FR3 aborts above 1000).
    ///
    /// Largest rate of change of a commanded joint torque, N·m/s.
    #[param(unit = "N m/s", range = "(0, 1000)")]
    #[serde(deserialize_with = "torque_rate")]
    pub max_torque_rate: f64,
    /// Largest force the impedance law asks for.
    #[param(unit = "N", range = "(0, 100]")]
    #[serde(deserialize_with = "max_force")]
    pub max_force: f64,
    /// Largest moment the impedance law asks for.
    #[param(unit = "N m", range = "(0, 20]")]
    #[serde(deserialize_with = "moment")]
    pub max_moment: f64,
}

/// The FR3's torque-rate limit (libfranka's `kMaxTorqueRate`), N·m/s: a
/// command that changes faster aborts with `controller_torque_discontinuity`.
pub const ROBOT_TORQUE_RATE_LIMIT: f64 = 1000.0;

/// Peak acceleration of the approach, m/s² (far inside the FR3's 9 m/s²).
pub const APPROACH_ACCELERATION: f64 = 0.25;

/// The shortest approach, s, even when the arm is already at the start.
pub const APPROACH_MIN_DURATION: f64 = 0.5;

/// How long past its planned end the approach may take to settle, s.
pub const APPROACH_SETTLE_S: f64 = 3.0;

fn torque_rate<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    check::in_range(
        d,
        |v| v > 0.0 && v < ROBOT_TORQUE_RATE_LIMIT,
        "(0, 1000) N m/s",
    )
}

fn state_timeout<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    check::in_range(d, |v| v > 0.0 && v <= 1.0, "(0, 1] s")
}

fn approach_speed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    check::in_range(d, |v| v > 0.0 && v <= 0.5, "(0, 0.5] m/s")
}

fn approach_tolerance<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    check::in_range(d, |v| v > 0.0 && v <= 0.1, "(0, 0.1] m")
}

fn max_force<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    check::in_range(d, |v| v > 0.0 && v <= 100.0, "(0, 100] N")
}

fn moment<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    check::in_range(d, |v| v > 0.0 && v <= 20.0, "(0, 20] N m")
}

impl Default for FrankaConfig {
    fn default() -> Self {
        FrankaConfig {
            address: "172.16.0.2".into(),
            realtime: Realtime::Enforce,
            stiffness: 400.0,
            rotational_stiffness: 20.0,
            damping_ratio: 1.0,
            grasp_offset: [0.0, 0.0, 0.1034],
            ft_sensor: None,
            ft_silence_s: 0.05,
            sensor_sign: -1.0,
            connect_timeout_s: 2.0,
            // 10 ms faulted a third of the runs on a loaded 2-core machine
            // against franka-sim; the robot's own communication check (20
            // lost cycles) is the tighter guard anyway.
            state_timeout_s: 0.05,
            handshake_timeout_s: 10.0,
            approach_speed: 0.1,
            approach_tolerance: 0.01,
            max_target_speed: 1.0,
            max_torque_rate: 500.0,
            max_force: 30.0,
            max_moment: 5.0,
        }
    }
}

impl FrankaConfig {
    /// `mmt check` says what `mmt run` would: a build without libfranka's
    /// protocol cannot drive the arm.
    fn check_preflight(&self) -> Result<(), String> {
        #[cfg(not(feature = "franka"))]
        return Err(NOT_BUILT.into());
        #[cfg(feature = "franka")]
        Ok(())
    }

    /// The translational impedance the control thread applies, D = 2 ζ √K
    /// (as `law.rs` builds it): the local proxy's coupling.
    fn robot_impedance(&self) -> Option<mmt_framework::rendering::Coupling> {
        Some(mmt_framework::rendering::Coupling {
            stiffness: self.stiffness,
            damping: law::damping(self.stiffness, self.damping_ratio),
        })
    }
}

/// Checks that something listens on the control box's port, within `timeout`.
pub fn probe(address: &str, timeout: Duration) -> Result<(), String> {
    let with_port = if address.contains(':') {
        address.to_string()
    } else {
        format!("{address}:{FCI_PORT}")
    };
    let addrs: Vec<_> = with_port
        .to_socket_addrs()
        .map_err(|e| format!("cannot resolve the Franka control box address {address}: {e}"))?
        .collect();
    let mut last = None;
    for a in addrs {
        match TcpStream::connect_timeout(&a, timeout) {
            Ok(_) => return Ok(()),
            Err(e) => last = Some(e),
        }
    }
    Err(format!(
        "cannot connect to the Franka control box at {with_port} within {:.1} s ({}): check the network cable and address, that the arm is unlocked and FCI is activated in Desk",
        timeout.as_secs_f64(),
        last.map_or_else(|| "no address".into(), |e| e.to_string())
    ))
}

/// Why a build without the `franka` feature cannot drive the arm.
#[cfg(not(feature = "franka"))]
const NOT_BUILT: &str = "this mmt was built without the `franka` feature, so it cannot drive a Franka arm: rebuild with `cargo build --release --features franka`";

/// A Franka arm: configured against a control box that answers, connected
/// and moved to its start when activated, released when deactivated.
pub struct Franka {
    #[cfg(feature = "franka")]
    config: FrankaConfig,
    #[cfg(feature = "franka")]
    start: Option<mmt_framework::signals::Vec3>,
    #[cfg(feature = "franka")]
    connection: Option<connection::Connection>,
}

/// The fault of an exchange before `activate` connected the arm.
#[cfg(feature = "franka")]
const NOT_ACTIVATED: Fault = Fault::device("franka: the arm is not connected (not activated)");

impl Configure<RobotFamily> for Franka {
    type Config = FrankaConfig;
    fn configure(c: FrankaConfig, args: &RobotArgs) -> Result<Self, String> {
        #[cfg(not(feature = "franka"))]
        {
            let _ = (c, args);
            Err(NOT_BUILT.into())
        }
        #[cfg(feature = "franka")]
        {
            // Only whether the control box answers: a missing or unreachable
            // robot is an error of the environment (exit 2), found at once.
            // The connection, the handshake and the approach to the start
            // wait for `activate`, as late as possible before the first tick.
            probe(&c.address, Duration::from_secs_f64(c.connect_timeout_s))?;
            Ok(Franka {
                config: c,
                start: args.start,
                connection: None,
            })
        }
    }
}

#[cfg(feature = "franka")]
pub use control::Approach;

#[cfg(feature = "franka")]
impl Franka {
    /// Connects, hands over to the control loop and approaches the
    /// scenario's start; the robot's own words if it refuses.
    fn connect(&mut self) -> Result<(), String> {
        if self.connection.is_none() {
            self.connection = Some(connection::Connection::open(&self.config, self.start)?);
        }
        Ok(())
    }

    /// The approach to the scenario's start the driver made when activated.
    pub fn approach(&self) -> Option<Approach> {
        self.connection.as_ref()?.approach()
    }

    /// The fastest change of a commanded joint torque so far, N·m/s
    /// (against the torques the robot last received).
    pub fn peak_torque_rate(&self) -> f64 {
        self.connection
            .as_ref()
            .map_or(0.0, |c| c.peak_torque_rate())
    }

    /// The control loop's own work per 1 ms cycle so far, from reading a
    /// state to writing its torques (see [`cycle_work`]).
    pub fn cycle_work(&self) -> cycle_work::WorkSummary {
        self.connection
            .as_ref()
            .map_or_else(Default::default, |c| c.cycle_work())
    }

    /// Ends the run as deactivating the driver does (hold, ramp the torques
    /// down, finish the motion) and says whether the robot ended it in an
    /// error, in libfranka's words. Once finished, the arm is released:
    /// finishing again says nothing more.
    pub fn finish(&mut self) -> Result<(), String> {
        match self.connection.take() {
            Some(mut c) => c.finish(),
            None => Ok(()),
        }
    }
}

impl RobotDriver for Franka {
    fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        #[cfg(feature = "franka")]
        {
            match &mut self.connection {
                Some(c) => c.exchange(command),
                None => Err(NOT_ACTIVATED),
            }
        }
        #[cfg(not(feature = "franka"))]
        {
            let _ = command;
            Err(Fault::device("built without the franka feature"))
        }
    }
    fn paces(&self) -> bool {
        true
    }
    /// Connects to the control box, starts the control loop and approaches
    /// the scenario's start (minimum jerk, `approach_speed`): a refusal (a
    /// reflex on the way, a handshake that stalls) is the fault, the
    /// robot's own words as its detail, and the run stops before any tick.
    fn activate(&mut self) -> Result<(), Fault> {
        #[cfg(feature = "franka")]
        {
            self.connect()
                .map_err(|e| Fault::device("franka: the arm could not be set up").with_detail(&e))
        }
        #[cfg(not(feature = "franka"))]
        {
            Ok(())
        }
    }
    /// Holds, ramps the torques down, finishes the motion and reads how
    /// the robot ended: its error (a reflex, a lost connection) is the
    /// fault, libfranka's own words as its detail.
    fn deactivate(&mut self) -> Result<(), Fault> {
        #[cfg(feature = "franka")]
        {
            (self.finish())
                .map_err(|e| Fault::device("franka: the robot ended in an error").with_detail(&e))
        }
        #[cfg(not(feature = "franka"))]
        {
            Ok(())
        }
    }
}

mmt_framework::register_plugin!(
    RobotFamily,
    "franka",
    Franka,
    "Franka FR3/Panda under Cartesian impedance control over franka-rs (feature `franka`), Net F/T or external wrench estimate, §6.1"
);

/// Forces this crate to be linked (see `mmt-all`).
pub fn link() {}
