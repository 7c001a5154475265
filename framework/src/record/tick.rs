//! What one tick leaves for the log and the report: a fixed-size value.

use crate::plugin::{Detection, ReportMsg, Selection};
use crate::signals::{Vec3, Wrench};

/// Most estimate reports kept per tick (all channels of all submodels).
pub const MAX_ESTIMATES: usize = crate::plugin::MAX_REPORTS;

/// One tick of both sites: the local site's half field by field, the
/// remote site's as the one report message type the link carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickRecord {
    /// Virtual time, s.
    pub t: f64,
    /// Master handle position, m.
    pub master: Vec3,
    /// Master handle velocity, m/s.
    pub master_velocity: Vec3,
    /// Clutch held.
    pub clutch: bool,
    /// Virtual position (slave-space target), m.
    pub virtual_position: Vec3,
    /// Rendered interaction force (the local model's), N; rendered while
    /// clutched too (at the frozen virtual position), when the device gets zero.
    pub rendered: Wrench,
    /// Device force sent to the master, N (clamped).
    pub device: Wrench,
    /// The selection in force after this tick.
    pub selection: Option<Selection>,
    /// True when the selection changed or was updated this tick.
    pub switched: bool,
    /// Local detection this tick.
    pub local_detection: Option<Detection>,
    /// Each submodel's probability as the policy held it after this tick
    /// (none for a policy that keeps none:
    /// [`crate::plugin::SwitchingPolicy::belief`]).
    pub belief: crate::plugin::Belief,
    /// Sequence number of the command this tick sent, 0 when it sent none
    /// (clutched): what [`ReportMsg::command`] names when the robot
    /// executes it.
    pub command: u64,
    /// The remote half of the tick: the robot's state (its own time stamp,
    /// the object's position and velocity, the measured F/T wrench), the
    /// remote detection, the estimates and the ground truth. In lockstep it
    /// is the report the remote site made this tick; for a local site in a
    /// process of its own, the newest state and truth the link delivered,
    /// with the estimates and detection of the reports delivered this tick.
    pub remote: ReportMsg,
}
