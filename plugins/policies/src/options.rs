//! Deserialisers for the policies' optional parameters.

use serde::Deserialize;

/// `None`, or a fraction in (0, 1).
pub(crate) fn fraction_option<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<f64>, D::Error> {
    use serde::de::Error as _;
    match Option::<f64>::deserialize(d)? {
        Some(v) if !(v.is_finite() && v > 0.0 && v < 1.0) => Err(D::Error::custom(format!(
            "{v} is out of range: allowed (0, 1), or None"
        ))),
        other => Ok(other),
    }
}

/// `None`, or a finite weight of at least 0.
pub(crate) fn weight_option<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<f64>, D::Error> {
    use serde::de::Error as _;
    match Option::<f64>::deserialize(d)? {
        Some(v) if !(v.is_finite() && v >= 0.0) => Err(D::Error::custom(format!(
            "{v} is out of range: allowed [0, inf), or None"
        ))),
        other => Ok(other),
    }
}
