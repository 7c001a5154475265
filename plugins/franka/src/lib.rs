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
//! Both directions go through lock-free slots ([`mmt_framework::handoff`]).
//! The wrench comes from an ATI Net F/T when one is configured
//! ([`mmt_netft`]), else from the robot's own external wrench estimate.
//!
//! Without a robot: the control box's port is tried first with
//! `connect_timeout_s`, so a missing or unreachable robot is a clear error
//! in bounded time, not a hang.

#![warn(missing_docs)]

pub mod law;

#[cfg(feature = "franka")]
mod connection;

use mmt_framework::config::{check, ParamDoc, PluginConfig};
use mmt_framework::plugin::{Fault, RobotArgs, RobotCommand, RobotDriver, RobotState};
use mmt_framework::registry::{Configure, RobotFamily};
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrankaConfig {
    /// The control box's address (hostname or IP, optionally `:port`).
    pub address: String,
    /// Real-time policy passed to franka-rs.
    pub realtime: Realtime,
    /// Translational stiffness K, N/m (the thesis's impedance controller).
    #[serde(deserialize_with = "check::positive")]
    pub stiffness: f64,
    /// Rotational stiffness, N·m/rad.
    #[serde(deserialize_with = "check::positive")]
    pub rotational_stiffness: f64,
    /// Damping ratio ζ of D = 2 ζ √K.
    #[serde(deserialize_with = "check::positive")]
    pub damping_ratio: f64,
    /// The object centre in the end-effector frame, m.
    pub grasp_offset: [f64; 3],
    /// The F/T sensor; None: the robot's external wrench estimate.
    pub ft_sensor: Option<NetFtConfig>,
    /// A sensor whose newest sample is older than this is a fault, s.
    #[serde(deserialize_with = "check::positive")]
    pub ft_silence_s: f64,
    /// Sign that turns the sensor's reading into the interaction wrench.
    #[serde(deserialize_with = "check::finite")]
    pub sensor_sign: f64,
    /// How long to try the control box before giving up, s.
    #[serde(deserialize_with = "check::positive")]
    pub connect_timeout_s: f64,
    /// Longest wait for the next robot state in a tick, s.
    #[serde(deserialize_with = "check::positive")]
    pub state_timeout_s: f64,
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
            state_timeout_s: 0.01,
        }
    }
}

impl PluginConfig for FrankaConfig {
    const PARAMS: &'static [ParamDoc] = &[
        ParamDoc {
            name: "address",
            unit: "-",
            range: "host[:port]",
            doc: "the control box (FCI enabled in Desk)",
        },
        ParamDoc {
            name: "realtime",
            unit: "-",
            range: "Enforce | Ignore",
            doc: "require a PREEMPT_RT kernel and SCHED_FIFO (Enforce) or not",
        },
        ParamDoc {
            name: "stiffness",
            unit: "N/m",
            range: "(0, inf)",
            doc: "translational impedance stiffness K",
        },
        ParamDoc {
            name: "rotational_stiffness",
            unit: "N m/rad",
            range: "(0, inf)",
            doc: "rotational impedance stiffness (the orientation is held)",
        },
        ParamDoc {
            name: "damping_ratio",
            unit: "-",
            range: "(0, inf)",
            doc: "zeta of D = 2 zeta sqrt(K)",
        },
        ParamDoc {
            name: "grasp_offset",
            unit: "m",
            range: "vector",
            doc: "the object centre in the end-effector frame",
        },
        ParamDoc {
            name: "ft_sensor",
            unit: "-",
            range: "Net F/T config or None",
            doc: "ATI Net F/T (address, counts per unit, bias); None: the robot's own estimate",
        },
        ParamDoc {
            name: "ft_silence_s",
            unit: "s",
            range: "(0, inf)",
            doc: "a F/T sample older than this is a fault (the watchdog of the sensor)",
        },
        ParamDoc {
            name: "sensor_sign",
            unit: "-",
            range: "finite",
            doc: "turns the sensor's reading into the force on the object",
        },
        ParamDoc {
            name: "connect_timeout_s",
            unit: "s",
            range: "(0, inf)",
            doc: "how long to try the control box before a clear error",
        },
        ParamDoc {
            name: "state_timeout_s",
            unit: "s",
            range: "(0, inf)",
            doc: "longest wait for the next robot state in a tick (a fault past it)",
        },
    ];
    /// The translational impedance the control thread applies, D = 2 ζ √K
    /// (as `law.rs` builds it): the local proxy's coupling.
    fn impedance(&self) -> Option<mmt_framework::rendering::Coupling> {
        Some(mmt_framework::rendering::Coupling {
            stiffness: self.stiffness,
            damping: 2.0 * self.damping_ratio * self.stiffness.sqrt(),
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

/// A connected arm.
pub struct Franka {
    #[cfg(feature = "franka")]
    connection: connection::Connection,
}

impl Configure<RobotFamily> for Franka {
    type Config = FrankaConfig;
    fn configure(c: FrankaConfig, _: &RobotArgs) -> Result<Self, String> {
        #[cfg(not(feature = "franka"))]
        {
            let _ = c;
            Err("this mmt was built without the `franka` feature, so it cannot drive a Franka arm: rebuild with `cargo build --release --features franka`".into())
        }
        #[cfg(feature = "franka")]
        {
            probe(&c.address, Duration::from_secs_f64(c.connect_timeout_s))?;
            Ok(Franka {
                connection: connection::Connection::open(&c)?,
            })
        }
    }
}

impl RobotDriver for Franka {
    fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        #[cfg(feature = "franka")]
        {
            self.connection.exchange(command)
        }
        #[cfg(not(feature = "franka"))]
        {
            let _ = command;
            Err(Fault {
                what: "built without the franka feature",
            })
        }
    }
    fn paces(&self) -> bool {
        true
    }
    fn fault_detail(&self) -> Option<&str> {
        #[cfg(feature = "franka")]
        {
            self.connection.fault_detail()
        }
        #[cfg(not(feature = "franka"))]
        {
            None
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
