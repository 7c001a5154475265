//! θ as the policies hold it: a fixed-size array, allocated nowhere.

use mmt_framework::plugin::MAX_PARAMETERS;

/// `v` (a submodel's θ₀ from [`mmt_framework::plugin::PolicyArgs::initial`])
/// in a fixed-size θ, cut at [`MAX_PARAMETERS`] and zero past its length.
pub(crate) fn padded(v: &[f64]) -> [f64; MAX_PARAMETERS] {
    let mut t = [0.0; MAX_PARAMETERS];
    let k = v.len().min(MAX_PARAMETERS);
    t[..k].copy_from_slice(&v[..k]);
    t
}
