//! Replay: drivers that hand back a recorded run's master and robot signals
//! tick by tick, ignoring what they are sent, so that another system
//! configuration (estimators, detectors, policy) sees exactly what the
//! recorded one saw, open loop (`mmt replay`).

use crate::plugin::{
    DeviceLimits, Fault, FaultKind, GroundTruth, HapticDriver, MasterState, RobotCommand,
    RobotDriver, RobotState,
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

/// The master's side of a recording.
pub struct ReplayHaptic {
    ticks: Arc<[RecordedTick]>,
    next: usize,
}

/// The robot's side of a recording.
pub struct ReplayRobot {
    ticks: Arc<[RecordedTick]>,
    next: usize,
}

/// Both drivers over one recording.
pub fn replay_drivers(ticks: Vec<RecordedTick>) -> (ReplayHaptic, ReplayRobot) {
    let ticks: Arc<[RecordedTick]> = ticks.into();
    (
        ReplayHaptic {
            ticks: ticks.clone(),
            next: 0,
        },
        ReplayRobot { ticks, next: 0 },
    )
}

impl HapticDriver for ReplayHaptic {
    fn limits(&self) -> DeviceLimits {
        DeviceLimits::OMEGA6
    }
    fn exchange(&mut self, _: &crate::signals::Wrench) -> Result<MasterState, Fault> {
        let t = self.ticks.get(self.next).ok_or(ENDED)?;
        self.next += 1;
        Ok(t.master)
    }
    /// The recording is over: the run ends as a scripted one does.
    fn finished(&self) -> bool {
        self.next >= self.ticks.len()
    }
}

impl RobotDriver for ReplayRobot {
    fn exchange(&mut self, _: &RobotCommand) -> Result<RobotState, Fault> {
        let t = self.ticks.get(self.next).ok_or(ENDED)?;
        self.next += 1;
        Ok(t.robot)
    }
    fn ground_truth(&self) -> Option<GroundTruth> {
        self.ticks.get(self.next.checked_sub(1)?)?.truth
    }
}
