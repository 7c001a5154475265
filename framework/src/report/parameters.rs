//! Parameters per zone: the rendered θ of the zone's submodel scored by the
//! names the submodel declares, and the parameter C_t.

use crate::plugin::{GroundTruth, ParameterSpec, SubmodelId, TrueZone};
use crate::record::TickRecord;
use serde::Serialize;

/// One rendered parameter of a zone's submodel, the last value rendered in
/// the zone, against the truth where the rig knows it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterScore {
    /// The name its submodel declares.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// The last value rendered for the zone's submodel in the zone.
    pub value: f64,
    /// The simulator's truth, for `m` and `mu`.
    pub truth: Option<f64>,
    /// `value − truth`.
    pub error: Option<f64>,
}

/// The truth of a parameter named `name` in a zone, and how close to it
/// counts as converged: 5 % of the mass, 0.02 of μ.
pub(super) fn truth_of(name: &str, zone: TrueZone, truth: &GroundTruth) -> Option<(f64, f64)> {
    match name {
        "m" => Some((truth.mass, 0.05 * truth.mass.abs())),
        "mu" if zone != TrueZone::Free => Some((truth.kinetic_friction, 0.02)),
        _ => None,
    }
}

/// Parameter C_t of one zone (see [`super::Zone::parameter_convergence`]): the
/// ticks rendering `expected` are scored; the last one out of tolerance
/// ends the search, and C_t is the next scored tick's time from `start`.
pub(super) fn parameter_convergence(
    ticks: &[TickRecord],
    expected: SubmodelId,
    specs: &[ParameterSpec],
    zone: TrueZone,
    start: f64,
    truth: &GroundTruth,
) -> Option<f64> {
    let checks: Vec<(usize, f64, f64)> = specs
        .iter()
        .enumerate()
        .filter_map(|(i, p)| truth_of(p.name, zone, truth).map(|(t, tol)| (i, t, tol)))
        .collect();
    if checks.is_empty() {
        return None;
    }
    let within = |r: &TickRecord| {
        r.selection.map(|s| {
            s.submodel != expected
                || checks
                    .iter()
                    .all(|&(i, t, tol)| s.theta.get(i).is_some_and(|v| (v - t).abs() <= tol))
        })
    };
    let scored = |r: &&TickRecord| r.selection.is_some_and(|s| s.submodel == expected);
    // The first scored tick after the last one out of tolerance.
    let last_out = ticks.iter().rposition(|r| within(r) == Some(false));
    let from = last_out.map_or(0, |i| i + 1);
    ticks[from..]
        .iter()
        .find(scored)
        .map(|r| (r.t - start).max(0.0))
}
