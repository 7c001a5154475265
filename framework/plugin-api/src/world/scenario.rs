//! The `scenario` section: what a scripted operator does, in slave-space
//! (world frame) coordinates of the grasped object's centre. The thesis's
//! protocol (§6.3) is `environments/thesis/protocol.ron`.

use crate::check;
use crate::params::span::Spanned;
use serde::{Deserialize, Serialize};

/// A scripted operator's task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Object centre at the start, m.
    pub start: Spanned<[f64; 3]>,
    /// How the operator's hand behaves.
    #[serde(default)]
    pub operator: Operator,
    /// The actions, in order.
    pub steps: Vec<Spanned<Action>>,
}

/// The scripted operator's hand and habits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Operator {
    /// Travel speed when an action gives none, m/s.
    #[serde(deserialize_with = "check::speed")]
    pub speed: f64,
    /// Stiffness coupling the hand to the handle, N/m.
    #[serde(deserialize_with = "check::stiffness")]
    pub hand_stiffness: f64,
    /// Damping coupling the hand to the handle, N·s/m.
    #[serde(deserialize_with = "check::non_negative")]
    pub hand_damping: f64,
    /// How far the operator pushes past a contact per newton of intended
    /// force, as a stiffness, N/m (the teleoperator's felt stiffness; the
    /// robot impedance controller's K for the thesis's setup).
    #[serde(deserialize_with = "check::stiffness")]
    pub press_stiffness: f64,
    /// Distance from the workspace centre at which the operator re-centres
    /// with the clutch, as a fraction of the workspace radius.
    #[serde(deserialize_with = "check::fraction_open")]
    pub clutch_at: f64,
    /// Time a clutch re-centring takes, s.
    #[serde(deserialize_with = "check::positive_duration")]
    pub clutch_time: f64,
}

impl Default for Operator {
    fn default() -> Self {
        Operator {
            speed: 0.05,
            hand_stiffness: 600.0,
            hand_damping: 20.0,
            press_stiffness: 400.0,
            clutch_at: 0.8,
            clutch_time: 0.6,
        }
    }
}

/// An axis of the world frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum Axis {
    /// World x.
    X,
    /// World y.
    Y,
    /// World z.
    Z,
}

impl Axis {
    /// Index 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// The displacement of a `Slide` of `distance` along `axis` or `direction`
/// (a unit vector), m; None when neither is given.
pub fn slide_offset(
    axis: Option<Axis>,
    direction: Option<[f64; 3]>,
    distance: f64,
) -> Option<[f64; 3]> {
    match (axis, direction) {
        (Some(a), None) => {
            let mut d = [0.0; 3];
            d[a.index()] = distance;
            Some(d)
        }
        (None, Some(u)) => Some(u.map(|c| c * distance)),
        _ => None,
    }
}

/// One action of the operator. Speeds default to the operator's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub enum Action {
    /// Move in a straight line to a point (free motion), releasing any press.
    MoveTo {
        /// Target, m.
        target: Spanned<[f64; 3]>,
        /// Speed, m/s.
        #[serde(default, deserialize_with = "check::optional_speed")]
        speed: Option<f64>,
    },
    /// Lower straight down onto what lies below and press with `force` for `duration`.
    PressDown {
        /// Intended pressing force, N.
        #[serde(deserialize_with = "check::pressing_force")]
        force: f64,
        /// Time spent pressing still, s.
        #[serde(deserialize_with = "check::duration")]
        duration: f64,
    },
    /// Slide by a signed distance along a world axis or a direction (along
    /// a wall, up a slope), keeping the press. Give `axis` or `direction`.
    Slide {
        /// World axis.
        #[serde(default)]
        axis: Option<Axis>,
        /// Direction, world frame (any length; stored as a unit vector).
        #[serde(default, deserialize_with = "check::optional_direction")]
        direction: Option<[f64; 3]>,
        /// Signed distance, m.
        #[serde(deserialize_with = "check::finite")]
        distance: f64,
        /// Speed, m/s.
        #[serde(default, deserialize_with = "check::optional_speed")]
        speed: Option<f64>,
    },
    /// Rub back and forth along an axis: +amplitude, −amplitude, back, per cycle.
    Rub {
        /// Axis.
        axis: Axis,
        /// Amplitude, m.
        #[serde(deserialize_with = "check::positive")]
        amplitude: f64,
        /// Number of cycles.
        #[serde(deserialize_with = "check::cycles")]
        cycles: usize,
        /// Speed, m/s.
        #[serde(default, deserialize_with = "check::optional_speed")]
        speed: Option<f64>,
    },
    /// Release any press and rise by `height`.
    Lift {
        /// Height, m.
        #[serde(deserialize_with = "check::positive")]
        height: f64,
        /// Speed, m/s.
        #[serde(default, deserialize_with = "check::optional_speed")]
        speed: Option<f64>,
    },
    /// Lower straight down by `depth` (into a cavity), without pressing.
    Insert {
        /// Depth, m.
        #[serde(deserialize_with = "check::positive")]
        depth: f64,
        /// Speed, m/s.
        #[serde(default, deserialize_with = "check::optional_speed")]
        speed: Option<f64>,
    },
    /// Push sideways with `force` along a signed axis, keeping height.
    PushSide {
        /// Axis.
        axis: Axis,
        /// Signed intended force, N.
        #[serde(deserialize_with = "check::intended_force")]
        force: f64,
    },
    /// Approach the face of a surface `object` (a wall, a slope, a table)
    /// along its normal and push into it with `force`, kept until a `Wait`
    /// (as a side push).
    PushAgainst {
        /// Id of the surface in `world.objects`.
        object: Spanned<String>,
        /// Intended pushing force, N.
        #[serde(deserialize_with = "check::pressing_force")]
        force: f64,
        /// Approach speed, m/s.
        #[serde(default, deserialize_with = "check::optional_speed")]
        speed: Option<f64>,
    },
    /// Keep the current target (and any press) for `duration`.
    Hold {
        /// Duration, s.
        #[serde(deserialize_with = "check::duration")]
        duration: f64,
    },
    /// Release any press or push and rest for `duration`.
    Wait {
        /// Duration, s.
        #[serde(deserialize_with = "check::duration")]
        duration: f64,
    },
}
