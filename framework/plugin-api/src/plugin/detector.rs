//! The detector family: transition detection from one site's signals and the
//! map (§4.6, §5.3.3, §5.3.4).

use crate::map::{MapObject, ObjectId, SubmodelId};
use crate::signals::{Vec3, Wrench};

/// Which site a detector watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Site {
    /// The operator's site (virtual position against the map, §5.3.3).
    Local,
    /// The robot's site (kinematic and force evidence, §5.3.4).
    Remote,
}

/// The four transitions of §4.6 (Table 4.2), plus "no transition".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transition {
    /// Lifted off or left a surface (3DOF → 6DOF, §4.6.1).
    SurfaceToFree,
    /// Removed from a cavity (1DOF → 6DOF, §4.6.2).
    CavityToFree,
    /// Placed on a surface (6DOF → 3DOF, §4.6.3).
    FreeToSurface,
    /// Inserted into a cavity (6DOF → 1DOF, §4.6.4).
    FreeToCavity,
}

/// One tick of a site's signals as a detector sees them.
#[derive(Clone, Copy, Debug)]
pub struct DetectorInput<'a> {
    /// Time, s.
    pub t: f64,
    /// Object position (virtual on the local site), world frame, m.
    pub position: Vec3,
    /// Object velocity, m/s.
    pub velocity: Vec3,
    /// Interaction wrench (measured on the remote site, rendered locally).
    pub wrench: Wrench,
    /// The submodel currently selected, if any.
    pub current: Option<SubmodelId>,
    /// The map of the environment.
    pub map: &'a [MapObject],
    /// The remote site's free-space residual: the measured force minus what
    /// the free submodel predicts with its current estimate (its estimators'
    /// a-priori errors on the channels named `x`, `y`, `z`), world frame, N,
    /// from the previous tick. `None` on the local site, and while the free
    /// submodel's estimators do not run (under `Detected` gating, once a
    /// contact is detected) or gave no finite error.
    pub free_residual: Option<Vec3>,
}

/// A detection: which submodel, on which object, where, by which transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// Time of the detection, s.
    pub t: f64,
    /// Site that detected it.
    pub site: Site,
    /// Detected submodel.
    pub submodel: SubmodelId,
    /// Object involved, if one of the map's.
    pub object: Option<ObjectId>,
    /// Object position at detection, m (updates p0, §5.3.4).
    pub position: Vec3,
    /// The transition observed.
    pub transition: Transition,
}

/// What a detector is built with besides its config.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectorArgs {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// The submodel of free space (the one no map object is assigned), which
    /// a detector reports when the object leaves every object's zone.
    pub free_submodel: SubmodelId,
}

/// A transition detector.
pub trait Detector: Send {
    /// The site whose signals it watches.
    fn site(&self) -> Site;
    /// Observes one tick; returns a detection when a transition is seen.
    /// Must not allocate.
    fn observe(&mut self, input: &DetectorInput<'_>) -> Option<Detection>;
}
