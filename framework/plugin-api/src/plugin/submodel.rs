//! The submodel family: one dynamic regime of the remote environment (§4).

use crate::geometry::{Geometry, Placement};
use crate::rendering::{ProxyLoad, ProxyStep};
use crate::signals::{MasterMotion, RemoteSample, Wrench};

/// Largest number of parameters a submodel may have (θ's length).
pub const MAX_PARAMETERS: usize = 4;
/// Largest number of regression channels a submodel may have.
pub const MAX_CHANNELS: usize = 3;

/// Name, unit and meaning of one submodel parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParameterSpec {
    /// Short name, e.g. `"m"` or `"mu"`.
    pub name: &'static str,
    /// SI unit, `"-"` for dimensionless.
    pub unit: &'static str,
    /// What the parameter is.
    pub doc: &'static str,
    /// Smallest physical value (e.g. 0 for a mass or a friction coefficient).
    /// Policies never render or store a value outside `[min, max]`.
    pub min: f64,
    /// Largest physical value (`f64::INFINITY` where there is none).
    pub max: f64,
}

/// One row of a linear-in-parameters regression `y = φᵀ θ` (§5.2.3); only
/// the first `parameters().len()` entries of `phi` are meaningful.
///
/// A row whose `y` is not finite (see [`Regression::UNINFORMATIVE`]) says
/// that this tick's sample tells the channel nothing (a contact the
/// submodel's equation does not cover): the runtime does not pass it to
/// the estimator, whose θ and P stay as they are, and reports the error
/// as NaN, which no REE window counts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Regression {
    /// Regressor φ.
    pub phi: [f64; MAX_PARAMETERS],
    /// Output y (a force, N).
    pub y: f64,
}

impl Regression {
    /// A row that carries no information this tick.
    pub const UNINFORMATIVE: Regression = Regression {
        phi: [0.0; MAX_PARAMETERS],
        y: f64::NAN,
    };
}

/// What a submodel is built with besides its own config: facts of the rig
/// and the world that every submodel shares, so no submodel config repeats them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubmodelArgs {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Mass of the gripper below the F/T sensor, kg, from the world section
    /// (`world.grasped.gripper_mass`): what [`crate::sensor::object_force`]
    /// removes from a reading (B.1).
    pub gripper_mass: f64,
}

impl Default for SubmodelArgs {
    /// The thesis rig: 1 kHz, a 0.7 kg gripper (B.1).
    fn default() -> Self {
        SubmodelArgs {
            rate_hz: 1000.0,
            gripper_mass: 0.7,
        }
    }
}

/// A submodel: the dynamics of one regime (free space, a surface, a cavity…),
/// identified online per channel and rendered on the master.
///
/// Every channel shares the submodel's parameter vector θ; each channel gets
/// its own estimator (Appendix B). Forces follow the interaction-force
/// convention of [`crate::signals`].
pub trait Submodel: Send {
    /// The parameters θ, in order.
    fn parameters(&self) -> &[ParameterSpec];
    /// The regression channels (e.g. `["x", "y"]` for planar friction).
    fn channels(&self) -> &[&'static str];
    /// θ₀, the parameters rendered before any estimate (e.g. μ = 0.4, §5.3.5).
    fn initial_parameters(&self) -> &[f64];
    /// Fills one regression row per channel from a conditioned remote sample;
    /// `rows.len() == channels().len()`. Called once per tick on the remote
    /// site while the submodel's estimators run. Must not allocate.
    fn regress(&mut self, sample: &RemoteSample, placement: &Placement, rows: &mut [Regression]);
    /// The parameters this submodel's regression may take as known are now
    /// `theta0`: the remote site's estimators of it restart from there (its
    /// detection, with the parameters it shares handed over, §5.3.6), or,
    /// under `gating: All` with a learned map, where nothing detects, the
    /// free-space mass settled again and is told it while its estimators
    /// keep running. A regression that needs one parameter as a known value
    /// (the mass in a surface's normal load, `m g − F·n`) takes it from
    /// here. The default does nothing.
    fn restart(&mut self, theta0: &[f64]) {
        let _ = theta0;
    }
    /// The interaction wrench the operator needs for `motion` under parameters
    /// `theta`, including the constraint forces of the placement's geometry.
    /// Called once per tick on the local site while the submodel is selected;
    /// it may keep state between calls (a stick anchor, a filter), since the
    /// local and the remote site each have their own instance. Must not allocate.
    fn render(&mut self, motion: &MasterMotion, placement: &Placement, theta: &[f64]) -> Wrench;
    /// What the environment does to the grasped object under parameters
    /// `theta`, for the local proxy (`rendering: (model: Proxy)`, design §10;
    /// [`crate::rendering`]): the object's mass and the force of the
    /// placement's geometry on it (contact, friction, drag), built from
    /// [`crate::rendering::contact`]. The runtime couples the proxy to the
    /// virtual position through the remote impedance, applies the weight,
    /// renders what the remote F/T would measure and bounds its rate, so a
    /// submodel writes none of that. Called once per tick on the local site
    /// while the submodel is selected; must not allocate. `None`, the
    /// default, renders this submodel with [`Self::render`] instead.
    fn environment(
        &mut self,
        step: &ProxyStep,
        placement: &Placement,
        theta: &[f64],
    ) -> Option<ProxyLoad> {
        let _ = (step, placement, theta);
        None
    }
    /// Whether this submodel models contact with `geometry`: a map object
    /// whose shape its submodel does not model is refused by `mmt check`
    /// and by the build (a surface given the cavity submodel identified a
    /// mass error of -0.95 kg). The default, true, fits every geometry.
    fn fits(&self, geometry: &Geometry) -> bool {
        let _ = geometry;
        true
    }
}
