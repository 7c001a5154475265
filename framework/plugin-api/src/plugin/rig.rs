//! What only a simulated or scripted device adds to a driver: the world it
//! plays in, the session plan of a scripted operator and the truth a
//! simulator knows. A driver of real hardware implements none of it, so its
//! contract ([`super::HapticDriver`], [`super::RobotDriver`]) shows only the
//! device.

use super::ObjectId;
use crate::world::{Scenario, World};

/// The world and the session plan a simulated device is built in: the
/// environment file's `world` and `scenario` sections. A real driver
/// ignores it (on real hardware the world section is only the given map).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RigArgs {
    /// The world section (a simulator builds its scene from it, a scripted
    /// operator sees the scene).
    pub world: World,
    /// The scripted operator's task, if any.
    pub scenario: Option<Scenario>,
}

/// The session plan of a scripted operator (or a recording): when it ends
/// and how long it lasts. A human at the handle has none.
pub trait ScriptedOperator {
    /// True when the operator has finished its scenario (or the recording
    /// is over): the run ends in order.
    fn finished(&self) -> bool;
    /// How long the session is planned to last, s: the run's length, for its
    /// progress bar (a clutch re-centring may add to it).
    fn session_length(&self) -> Option<f64> {
        None
    }
}

/// What a simulated robot knows that a real one cannot: the regime and
/// parameters that are physically active, which the report scores the
/// identification against (§6.4).
pub trait SimulatedRobot {
    /// Ground truth of the last exchange; `None` before the first one (or for
    /// a recorded tick that carries none).
    fn ground_truth(&self) -> Option<GroundTruth>;
}

/// Which regime is physically active, as only a simulator can know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrueZone {
    /// No contact but the grasp.
    Free,
    /// Resting or sliding on a surface.
    Surface,
    /// Inside a cavity.
    Cavity,
    /// Between two regimes.
    Transition,
}

/// Ground truth for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundTruth {
    /// Active regime.
    pub zone: TrueZone,
    /// Object in contact, if any.
    pub object: Option<ObjectId>,
    /// True mass of the grasped object, kg.
    pub mass: f64,
    /// True kinetic friction coefficient of the contact, if any.
    pub kinetic_friction: f64,
    /// True static friction coefficient of the contact, if any.
    pub static_friction: f64,
}
