//! Pieces shared by the built-in submodels.

use mmt_framework::config::ParamDoc;
use mmt_framework::plugin::ParameterSpec;

/// θ entry: the object's mass.
pub const MASS: ParameterSpec = ParameterSpec {
    name: "m",
    unit: "kg",
    doc: "mass of the grasped object (gripper excluded, B.1)",
};

/// θ entry: the kinetic friction coefficient.
pub const FRICTION: ParameterSpec = ParameterSpec {
    name: "mu",
    unit: "-",
    doc: "Coulomb (kinetic) friction coefficient",
};

/// Output of a regression row with the gripper's inertia removed (B.1).
///
/// The sensor is biased with the gripper hanging still, so its weight is
/// gone from the reading but its inertia `m_g a` is not: `F = m (a - g) + m_g a`.
/// Subtracting `m_g a` leaves `y = m (a - g)`, so that θ's mass is the object's.
pub fn without_gripper_inertia(force: f64, acceleration: f64, gripper_mass: f64) -> f64 {
    force - gripper_mass * acceleration
}

/// Docs of the fields every built-in submodel config has.
pub const DOC_INITIAL_MASS: ParamDoc = ParamDoc {
    name: "initial_mass",
    unit: "kg",
    range: "[0, inf)",
    doc: "mass rendered before any estimate, θ0's m",
};
pub const DOC_GRIPPER_MASS: ParamDoc = ParamDoc {
    name: "gripper_mass",
    unit: "kg",
    range: "[0, inf)",
    doc:
        "gripper mass below the F/T sensor, removed from the regression (B.1; 0.7 kg in the thesis)",
};
pub const DOC_DEADBAND: ParamDoc = ParamDoc {
    name: "velocity_deadband",
    unit: "m/s",
    range: "[0, inf)",
    doc: "|v| below which sign(v) is 0, so noise at rest does not flip the friction term",
};
pub const DOC_MU0: ParamDoc = ParamDoc {
    name: "mu0",
    unit: "-",
    range: "[0, inf)",
    doc: "friction coefficient rendered before any estimate (0.4 in the thesis, §5.3.5)",
};
pub const DOC_STIFFNESS: ParamDoc = ParamDoc {
    name: "stiffness",
    unit: "N/m",
    range: "(0, inf)",
    doc: "constraint spring, the impedance controller's K (eq. 5.5)",
};
pub const DOC_DAMPING: ParamDoc = ParamDoc {
    name: "damping",
    unit: "N s/m",
    range: "[0, inf)",
    doc: "constraint damper, the impedance controller's B (eq. 5.5)",
};

/// Default constraint stiffness, N/m: stiff enough to feel a wall on the
/// omega.6 and far below its stable limit.
pub const DEFAULT_STIFFNESS: f64 = 1000.0;
/// Default constraint damping, N·s/m: `2 √K` as franka_ros's example
/// Cartesian impedance controller chooses it.
pub const DEFAULT_DAMPING: f64 = 63.2;
