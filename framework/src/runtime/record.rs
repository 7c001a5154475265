//! What one tick leaves for the log and the report: a fixed-size value.

use crate::plugin::{Detection, EstimateReport, GroundTruth, Selection};
use crate::signals::{Vec3, Wrench};

/// Most estimate reports kept per tick (all channels of all submodels).
pub const MAX_ESTIMATES: usize = crate::plugin::MAX_REPORTS;

/// One tick of both sites.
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
    /// The robot's own time stamp of its state, s.
    pub slave_t: f64,
    /// Slave object position, m.
    pub slave_position: Vec3,
    /// Slave velocity, m/s.
    pub slave_velocity: Vec3,
    /// Measured interaction force (F/T), N.
    pub measured: Wrench,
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
    /// Remote detection this tick.
    pub remote_detection: Option<Detection>,
    /// Estimates made on the remote site this tick.
    pub estimates: [Option<EstimateReport>; MAX_ESTIMATES],
    /// Ground truth, when the rig knows it.
    pub truth: Option<GroundTruth>,
    /// Each submodel's probability as the policy held it after this tick
    /// (none for a policy that keeps none:
    /// [`crate::plugin::SwitchingPolicy::belief`]).
    pub belief: crate::plugin::Belief,
}
