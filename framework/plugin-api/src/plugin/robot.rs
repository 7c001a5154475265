//! The robot-driver family: the slave (Franka under Cartesian impedance
//! control, or its simulation) with its F/T sensor.

use super::{Fault, RigArgs, SimulatedRobot};
use crate::signals::{Vec3, Wrench};

/// What a robot driver is built with besides its config.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotArgs {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Seed of the driver's random processes (sensor noise).
    pub seed: u64,
    /// Object centre at start (from the scenario), if the run sets one, m.
    pub start: Option<crate::signals::Vec3>,
    /// The world and scenario, for a simulator; a real driver ignores them.
    pub rig: RigArgs,
}

/// The command the remote site sends the robot each tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotCommand {
    /// Impedance target position of the object centre, world frame, m.
    pub target: Vec3,
    /// Hold the current position instead of tracking `target` (safe state).
    pub hold: bool,
}

/// The robot's state after one exchange.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotState {
    /// Robot time, s.
    pub t: f64,
    /// End-effector (object centre) position, world frame, m.
    pub position: Vec3,
    /// End-effector velocity, m/s.
    pub velocity: Vec3,
    /// F/T sensor interaction wrench, bias removed, world frame.
    pub wrench: Wrench,
}

/// A robot driver. Its `exchange` is the tick's only I/O on the remote site.
pub trait RobotDriver: Send {
    /// Sends the command and reads the state.
    fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault>;
    /// The simulator's side of this driver, if it is one: the ground truth
    /// the report scores against. `None` (the default) for real hardware.
    fn simulated(&self) -> Option<&dyn SimulatedRobot> {
        None
    }
    /// True when `exchange` blocks until the robot's own next control cycle
    /// (a real arm's 1 kHz clock), so that the real-time executor lets it
    /// pace the run instead of the wall clock.
    fn paces(&self) -> bool {
        false
    }
    /// Called once by the host right before the first exchange, in every
    /// executor (design §3). An error ends the run in its safe state before
    /// any tick.
    fn activate(&mut self) -> Result<(), Fault> {
        Ok(())
    }
    /// Called once by the host after the last exchange, however the run
    /// ended: hold, ramp down, and read the robot's end state, an error
    /// (a reflex, a lost connection) as a fault. An error of a run that
    /// ended in order is the run's safe stop, named after this driver
    /// (`report.md` and the log's `/stop`). Not on the tick path: it may
    /// block and allocate.
    fn deactivate(&mut self) -> Result<(), Fault> {
        Ok(())
    }
}
