//! Replay: drivers that hand back a recorded run's master and robot signals
//! tick by tick, ignoring what they are sent, so that another system
//! configuration (estimators, detectors, policy) sees exactly what the
//! recorded one saw, open loop (`mmt replay`).

use crate::plugin::{
    DeviceLimits, Fault, FaultKind, GroundTruth, HapticDriver, MasterState, RobotCommand,
    RobotDriver, RobotState, ScriptedOperator, SimulatedRobot,
};
use std::sync::Arc;

/// One recorded tick, as the replay drivers hand it back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordedTick {
    /// What the master reported.
    pub master: MasterState,
    /// What the robot reported.
    pub robot: RobotState,
    /// The simulator's ground truth, if the recording has it.
    pub truth: Option<GroundTruth>,
}

/// The fault after the last recorded tick.
const ENDED: Fault = Fault::new(FaultKind::RecordingEnded, "replay: the recording has ended");

/// One side of a recording, the master's or the robot's: each driver
/// steps through the recording on its own.
pub struct ReplayDriver {
    ticks: Arc<[RecordedTick]>,
    next: usize,
}

impl ReplayDriver {
    /// The next recorded tick, or the fault after the last one.
    fn next(&mut self) -> Result<&RecordedTick, Fault> {
        let tick = self.ticks.get(self.next).ok_or(ENDED)?;
        self.next += 1;
        Ok(tick)
    }
}

/// Both drivers (master, robot) over one recording.
pub fn replay_drivers(ticks: Vec<RecordedTick>) -> (ReplayDriver, ReplayDriver) {
    let ticks: Arc<[RecordedTick]> = ticks.into();
    let driver = |ticks| ReplayDriver { ticks, next: 0 };
    (driver(ticks.clone()), driver(ticks))
}

impl HapticDriver for ReplayDriver {
    fn limits(&self) -> DeviceLimits {
        DeviceLimits::OMEGA6
    }
    fn exchange(&mut self, _: &crate::signals::Wrench) -> Result<MasterState, Fault> {
        self.next().map(|t| t.master)
    }
    fn scripted(&self) -> Option<&dyn ScriptedOperator> {
        Some(self)
    }
}

/// A recording is a session plan: it ends where the recording does.
impl ScriptedOperator for ReplayDriver {
    /// The recording is over: the run ends as a scripted one does.
    fn finished(&self) -> bool {
        self.next >= self.ticks.len()
    }
}

impl RobotDriver for ReplayDriver {
    fn exchange(&mut self, _: &RobotCommand) -> Result<RobotState, Fault> {
        self.next().map(|t| t.robot)
    }
    fn simulated(&self) -> Option<&dyn SimulatedRobot> {
        Some(self)
    }
}

/// A recording of a simulated run carries the simulator's truth.
impl SimulatedRobot for ReplayDriver {
    fn ground_truth(&self) -> Option<GroundTruth> {
        self.ticks.get(self.next.checked_sub(1)?)?.truth
    }
}
