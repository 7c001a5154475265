//! The haptic-driver family: the master device (omega.6 or its simulation).

use super::Fault;
use crate::signals::{Vec3, Wrench};

/// What the device can do; forces beyond `max_force` are never sent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceLimits {
    /// Largest force magnitude, N (12 N for the omega.6).
    pub max_force: f64,
    /// Radius of the translational workspace, m (0.075 m for the omega.6).
    pub workspace_radius: f64,
}

/// The master's state after one exchange, device frame aligned with world.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MasterState {
    /// Device time, s.
    pub t: f64,
    /// Handle position, m.
    pub position: Vec3,
    /// Handle velocity, m/s.
    pub velocity: Vec3,
    /// Handle orientation as a rotation vector, rad.
    pub orientation: Vec3,
    /// True while the clutch button is held (no motion is sent, §6.1).
    pub clutch: bool,
}

/// A haptic master driver. Its `exchange` is the tick's only I/O on the local site.
pub trait HapticDriver: Send {
    /// The device's limits.
    fn limits(&self) -> DeviceLimits;
    /// Applies `device_force` (already clamped and finite) and reads the state.
    fn exchange(&mut self, device_force: &Wrench) -> Result<MasterState, Fault>;
}
