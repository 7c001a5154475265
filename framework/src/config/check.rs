//! Range checks for config fields, used as `#[serde(deserialize_with = ...)]`
//! so that an out-of-range value is reported where it is written, with the
//! allowed range.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

fn in_range<'de, D: Deserializer<'de>>(
    d: D,
    accept: impl Fn(f64) -> bool,
    range: &str,
) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if v.is_finite() && accept(v) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "{v} is out of range: allowed {range}"
        )))
    }
}

/// A forgetting factor λ ∈ (0, 1] (§5.2.3).
pub fn forgetting_factor<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v > 0.0 && v <= 1.0, "(0, 1]")
}

/// A fraction strictly between 0 and 1 (thresholds), (0, 1).
pub fn fraction_open<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v > 0.0 && v < 1.0, "(0, 1)")
}

/// A probability that is not certainty, [0, 1).
pub fn probability<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| (0.0..1.0).contains(&v), "[0, 1)")
}

/// A strictly positive finite real, (0, ∞).
pub fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v > 0.0, "(0, inf)")
}

/// A non-negative finite real, [0, ∞) (masses, friction coefficients).
pub fn non_negative<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v >= 0.0, "[0, inf)")
}

/// Any finite real.
pub fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |_| true, "finite reals")
}

/// A count of at least one (window lengths, sample counts).
pub fn at_least_one<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    let v = usize::deserialize(d)?;
    if v >= 1 {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "{v} is out of range: allowed 1 or more"
        )))
    }
}

/// A 3-vector whose components are strictly positive (sizes).
pub fn positive_vec3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = <[f64; 3]>::deserialize(d)?;
    if v.iter().all(|c| c.is_finite() && *c > 0.0) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "({}, {}, {}) is out of range: every component must be in (0, inf)",
            v[0], v[1], v[2]
        )))
    }
}

/// A 2-vector whose components are strictly positive (sizes).
pub fn positive_vec2<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v = <[f64; 2]>::deserialize(d)?;
    if v.iter().all(|c| c.is_finite() && *c > 0.0) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "({}, {}) is out of range: every component must be in (0, inf)",
            v[0], v[1]
        )))
    }
}
