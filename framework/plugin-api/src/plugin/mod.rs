//! The plugin traits of every family (design §4).
//!
//! Every plugin is built once at configure time from its typed config (see
//! [`crate::params`]) and then called once per tick. Per-tick methods
//! take and return fixed-size values: they must not allocate, lock or do I/O.
//! A plugin gets all the memory it needs in its constructor.

pub mod detector;
pub mod estimator;
pub mod fault;
pub mod haptic;
pub mod impairment;
pub mod link;
pub mod policy;
pub mod rig;
pub mod robot;
pub mod submodel;

pub use crate::map::{MapObject, ObjectId, SubmodelId, MAX_LEARNED_OBJECTS};
pub use detector::{Detection, Detector, DetectorArgs, DetectorInput, Site, Transition};
pub use estimator::{Estimator, EstimatorArgs};
pub use fault::{Fault, FaultKind};
pub use haptic::{DeviceLimits, HapticArgs, HapticDriver, MasterState};
pub use impairment::Impairment;
pub use link::{
    CommandMsg, Link, LinkArgs, LinkEnds, LinkStats, LocalLink, OpenEnds, PeerStatus, RemoteLink,
    ReportMsg, MAX_REPORTS,
};
pub use policy::{
    Belief, EstimateReport, PolicyArgs, PolicyInput, Selection, SwitchMode, SwitchingPolicy,
    MAX_BELIEF,
};
pub use rig::{GroundTruth, RigArgs, ScriptedOperator, SimulatedRobot, TrueZone};
pub use robot::{RobotArgs, RobotCommand, RobotDriver, RobotState};
pub use submodel::{
    ParameterSpec, Regression, Submodel, SubmodelArgs, MAX_CHANNELS, MAX_PARAMETERS,
};
