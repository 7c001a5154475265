//! Pieces shared by the built-in submodels.

use mmt_framework::plugin::ParameterSpec;
use serde::{Deserialize, Serialize};

/// θ entry: the object's mass.
pub const MASS: ParameterSpec = ParameterSpec {
    name: "m",
    unit: "kg",
    doc: "mass of the grasped object (gripper excluded, B.1)",
    min: 0.0,
    max: f64::INFINITY,
};

/// θ entry: the kinetic friction coefficient.
pub const FRICTION: ParameterSpec = ParameterSpec {
    name: "mu",
    unit: "-",
    doc: "Coulomb (kinetic) friction coefficient",
    min: 0.0,
    max: 2.0,
};

pub use mmt_framework::sensor::without_gripper_inertia;

/// What the friction regressor takes as the surface's normal load.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum NormalLoad {
    /// `−F·n`, the measured force pressing into the surface (B.2, the
    /// thesis): it leaves out the object's own weight.
    Measured,
    /// `−(F + m g)·n`: the push and the object's weight, with `m` the mass
    /// handed over at the detection (identified in free space).
    #[default]
    WithWeight,
}

/// How a contact submodel's regression treats the object's mass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ContactMass {
    /// Estimated jointly with μ (B.2, B.3, the thesis). In a cavity pressed
    /// against its walls, `a − g` and `sign(v) L` are nearly collinear and
    /// the pair can drift to m < 0, μ < 0 while fitting the force.
    Estimated,
    /// The mass handed over at the detection (identified in free space) is
    /// known: its term is moved to the output and its regressor zeroed, so
    /// the estimator keeps it and identifies friction alone.
    #[default]
    Known,
}

/// The output and mass regressor of a contact row under `ContactMass`:
/// with the mass known, `(y − m φ_m, 0)`, else `(y, φ_m)`.
pub fn contact_mass_term(mode: ContactMass, y: f64, phi_m: f64, known_mass: f64) -> (f64, f64) {
    match mode {
        ContactMass::Estimated => (y, phi_m),
        ContactMass::Known => (y - known_mass * phi_m, 0.0),
    }
}

/// The mass a contact submodel takes as known after a restart from
/// `theta0` (θ's first entry, the handed-over mass), or `known` unchanged
/// when that is not finite.
pub fn restarted_mass(theta0: &[f64], known: f64) -> f64 {
    theta0
        .first()
        .copied()
        .filter(|m| m.is_finite())
        .unwrap_or(known)
}

/// The direction of the friction term in the planar regression.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrictionDirection {
    /// `sign(v_x)`, `sign(v_y)` per axis (B.2, the thesis): sliding mostly
    /// along x with a small drift in y, the y row asks for the whole μ N
    /// where the friction's y component is μ N v_y / |v|, so μ is
    /// underestimated on that channel.
    PerAxis,
    /// `v_t / |v_t|`, the unit tangential velocity: Coulomb friction is a
    /// vector opposing the sliding velocity (isotropic, as the rig and the
    /// proxy have it), zero within the dead band of |v_t|.
    #[default]
    Velocity,
}

/// The friction regressor's direction per tangential axis for velocity
/// `(vx, vy)` in the surface frame, m/s, under `mode` and `deadband`.
pub fn friction_direction(mode: FrictionDirection, vx: f64, vy: f64, deadband: f64) -> [f64; 2] {
    use mmt_framework::signals::sign_with_deadband;
    match mode {
        FrictionDirection::PerAxis => [
            sign_with_deadband(vx, deadband),
            sign_with_deadband(vy, deadband),
        ],
        FrictionDirection::Velocity => {
            let speed = vx.hypot(vy);
            if speed > deadband {
                [vx / speed, vy / speed]
            } else {
                [0.0, 0.0]
            }
        }
    }
}

/// Which samples inform the friction coefficient.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrictionSamples {
    /// Every sample (B.2, B.3, the thesis).
    All,
    /// Only where the object is not slowing down along its sliding
    /// direction (v·a ≥ 0); a slowing sample is uninformative (its mass term
    /// too). Speeding up or sliding steadily, the friction is μ F_n against
    /// the motion under Coulomb's law and on a velocity-level contact model
    /// alike. Slowing down, the two part: MuJoCo's friction rows resist the
    /// change of the sliding velocity, so where the robot decelerates the
    /// object faster than their time constant allows (every stroke's
    /// reversal) the friction acts along the motion, and a real surface's
    /// pre-sliding friction lags the reversal too. A rub with reversals
    /// fitted on every sample identifies μ 0.155 for MuJoCo's 0.23 at
    /// 40 mm/s; on the samples kept, 0.230 at any stroke speed and friction
    /// time constant (docs/guide/two-engines.md). On a Coulomb contact (the
    /// rapier rig) it keeps about half the samples: μ is as before, but it
    /// converges later (parameter C_t 3.55 → 4.00 s on the thesis lab).
    #[default]
    NotDecelerating,
}

impl FrictionSamples {
    /// True when a sample sliding at `v` with acceleration `a` (the same
    /// frame, along the sliding directions only) informs μ.
    pub fn informs(self, v: &[f64], a: &[f64]) -> bool {
        match self {
            FrictionSamples::All => true,
            FrictionSamples::NotDecelerating => {
                v.iter().zip(a).map(|(v, a)| v * a).sum::<f64>() >= 0.0
            }
        }
    }
}

/// What the cavity's friction regressor takes as the walls' load.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallLoad {
    /// `√(F_x² + F_y²)` (B.3, the thesis).
    Combined,
    /// `|F_x| + |F_y|`: each wall in contact adds its own friction (pressed
    /// into a corner, one wall along x and one along y).
    #[default]
    PerWall,
}

/// Default constraint stiffness, N/m: stiff enough to feel a wall on the
/// omega.6 and far below its stable limit.
pub const DEFAULT_STIFFNESS: f64 = 1000.0;
/// Default constraint damping, N·s/m: `2 √K` as franka_ros's example
/// Cartesian impedance controller chooses it.
pub const DEFAULT_DAMPING: f64 = 63.2;
