//! The haptic-driver family: the master device (omega.6 or its simulation).

use super::{Fault, RigArgs, ScriptedOperator};
use crate::signals::{Vec3, Wrench};

/// What a haptic driver is built with besides its config.
#[derive(Clone, Debug, PartialEq)]
pub struct HapticArgs {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Seed of the driver's random processes.
    pub seed: u64,
    /// Teleoperation scaling, slave metres per master metre.
    pub scaling: f64,
    /// The world and scenario, for a scripted operator; a real driver
    /// ignores them.
    pub rig: RigArgs,
}

/// What the device can do; forces beyond `max_force` are never sent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceLimits {
    /// Largest force magnitude, N (12 N for the omega.6).
    pub max_force: f64,
    /// Largest torque magnitude, N·m (0 for the omega.6: no torque feedback).
    pub max_torque: f64,
    /// Radius of the translational workspace, m (0.075 m for the omega.6).
    pub workspace_radius: f64,
}

impl DeviceLimits {
    /// No force and no workspace at all: what a device that cannot state its
    /// limits may be sent.
    pub const NONE: DeviceLimits = DeviceLimits {
        max_force: 0.0,
        max_torque: 0.0,
        workspace_radius: 0.0,
    };

    /// The Force Dimension omega.6: 12 N, no torque feedback, 75 mm workspace radius.
    pub const OMEGA6: DeviceLimits = DeviceLimits {
        max_force: 12.0,
        max_torque: 0.0,
        workspace_radius: 0.075,
    };

    /// The wrench that may be sent to the device for a requested one: a
    /// non-finite request becomes zero (it never reaches the hand), and a
    /// force or torque above its limit is scaled down along its direction.
    pub fn clamp(&self, requested: &Wrench) -> Wrench {
        if !requested.is_finite() {
            return Wrench::ZERO;
        }
        let limit = |v: Vec3, max: f64| {
            let n = v.norm();
            if n > max {
                if max > 0.0 {
                    v * (max / n)
                } else {
                    Vec3::zeros()
                }
            } else {
                v
            }
        };
        Wrench {
            force: limit(requested.force, self.max_force),
            torque: limit(requested.torque, self.max_torque),
        }
    }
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
    /// The scripted operator's side of this driver, if it is one: when its
    /// session ends and how long it lasts. `None` (the default) for a human
    /// at the handle, whose run ends on an interrupt or `--max-seconds`.
    fn scripted(&self) -> Option<&dyn ScriptedOperator> {
        None
    }
    /// Called once by the host right before the first exchange, in every
    /// executor (design §3): what must happen as late as possible (arming
    /// the device's watchdog, enabling forces). An error ends the run in
    /// its safe state before any tick.
    fn activate(&mut self) -> Result<(), Fault> {
        Ok(())
    }
    /// Called once by the host after the last exchange, however the run
    /// ended (in order, or in its safe state): zero the force, disarm the
    /// watchdog, and say how the device ended. An error of a run that
    /// ended in order is the run's safe stop, named after this driver
    /// (`report.md` and the log's `/stop`). Not on the tick path: it may
    /// block and allocate.
    fn deactivate(&mut self) -> Result<(), Fault> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_are_clamped_along_their_direction_and_nan_becomes_zero() {
        let l = DeviceLimits::OMEGA6;
        let w = Wrench {
            force: Vec3::new(0.0, 16.0, -12.0),
            torque: Vec3::new(0.1, 0.0, 0.0),
        };
        let c = l.clamp(&w);
        assert!((c.force.norm() - 12.0).abs() < 1e-12);
        assert!((c.force - Vec3::new(0.0, 9.6, -7.2)).norm() < 1e-12);
        assert_eq!(c.torque, Vec3::zeros());
        let small = Wrench {
            force: Vec3::new(1.0, 2.0, 3.0),
            torque: Vec3::zeros(),
        };
        assert_eq!(l.clamp(&small), small);
        let bad = Wrench {
            force: Vec3::new(f64::NAN, 0.0, 0.0),
            torque: Vec3::zeros(),
        };
        assert_eq!(l.clamp(&bad), Wrench::ZERO);
        let inf = Wrench {
            force: Vec3::new(0.0, f64::INFINITY, 0.0),
            torque: Vec3::zeros(),
        };
        assert_eq!(l.clamp(&inf), Wrench::ZERO);
    }
}
