//! Range checks for config fields, used as `#[serde(deserialize_with = ...)]`
//! so that an out-of-range value is reported where it is written, with the
//! allowed range.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

/// Deserializes a finite `f64` that `accept` takes, else an error that
/// names the value and `range` (as written in the plugin's `ParamDoc`): the
/// building block of a plugin's own range checks.
pub fn in_range<'de, D: Deserializer<'de>>(
    d: D,
    accept: impl Fn(f64) -> bool,
    range: &str,
) -> Result<f64, D::Error> {
    let v = Number::deserialize(d)?.value();
    if v.is_finite() && accept(v) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "{} is out of range: allowed {range}",
            number(v)
        )))
    }
}

/// A number as written: a float, or an integer in any of RON's notations
/// (`0x3E8` was read as 0, then refused as out of range).
struct Number(f64);

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Number;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Number, E> {
                Ok(Number(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Number, E> {
                Ok(Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Number, E> {
                Ok(Number(v as f64))
            }
            fn visit_i128<E>(self, v: i128) -> Result<Number, E> {
                Ok(Number(v as f64))
            }
            fn visit_u128<E>(self, v: u128) -> Result<Number, E> {
                Ok(Number(v as f64))
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl Number {
    fn value(self) -> f64 {
        self.0
    }
}

/// `v` as written by hand: in exponent form when very large or small
/// (`1e300`, not 301 digits).
fn number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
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

/// Largest count a field takes (windows, debounces, cycles): 10⁶, over
/// 16 minutes of samples at 1 kHz; a window beyond it would be allocated
/// whole at build (`ree_window: 1e9` aborted on allocation).
pub const MAX_COUNT: usize = 1_000_000;

/// A count from 1 to [`MAX_COUNT`] (window lengths, sample counts, cycles).
pub fn at_least_one<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    let v = usize::deserialize(d)?;
    if (1..=MAX_COUNT).contains(&v) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "{v} is out of range: allowed 1 or more, at most {MAX_COUNT}"
        )))
    }
}

/// A number of scripted cycles, 1 to 10 000 (a rub's waypoints are
/// expanded when the operator is built; `u64::MAX` aborted on allocation).
pub fn cycles<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    let v = usize::deserialize(d)?;
    if (1..=10_000).contains(&v) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "{v} is out of range: allowed 1 to 10000"
        )))
    }
}

/// A tick rate the drivers support, [10, 10000] Hz (the Franka's control
/// loop runs at 1 kHz, the omega.6 up to 4 kHz); `rate_hz: 1e9` ran on and
/// logged 700 MB a minute, `0.001` ran no tick at all.
pub fn tick_rate<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| (10.0..=10_000.0).contains(&v), "[10, 10000] Hz")
}

/// A duration of a scripted step, [0, 3600] s.
pub fn duration<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| (0.0..=3600.0).contains(&v), "[0, 3600] s")
}

/// A hand's speed, (0, 2] m/s (a human arm's range).
pub fn speed<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v > 0.0 && v <= 2.0, "(0, 2] m/s")
}

/// An optional [`speed`].
pub fn optional_speed<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    match Option::<f64>::deserialize(d)? {
        None => Ok(None),
        Some(v) if v.is_finite() && v > 0.0 && v <= 2.0 => Ok(Some(v)),
        Some(v) => Err(D::Error::custom(format!(
            "{v} is out of range: allowed (0, 2] m/s"
        ))),
    }
}

/// A force an operator intends, [-100, 100] N (the devices' own limits,
/// which the runtime enforces, are lower).
pub fn intended_force<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v.abs() <= 100.0, "[-100, 100] N")
}

/// A pressing force, [0, 100] N.
pub fn pressing_force<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| (0.0..=100.0).contains(&v), "[0, 100] N")
}

/// A duration that must pass, (0, 3600] s.
pub fn positive_duration<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v > 0.0 && v <= 3600.0, "(0, 3600] s")
}

/// A stiffness, (0, 1e5] N/m.
pub fn stiffness<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v > 0.0 && v <= 1e5, "(0, 1e5] N/m")
}

/// A teleoperation scaling, (0, 100].
pub fn scaling<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    in_range(d, |v| v > 0.0 && v <= 100.0, "(0, 100]")
}

/// A 3-vector of finite reals (positions).
pub fn finite_vec3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = <[f64; 3]>::deserialize(d)?;
    if v.iter().all(|c| c.is_finite()) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "({}, {}, {}) is not a position: every component must be finite",
            v[0], v[1], v[2]
        )))
    }
}

/// A direction (a surface normal): finite and not zero, returned as a unit
/// vector.
pub fn direction<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    unit(<[f64; 3]>::deserialize(d)?).map_err(D::Error::custom)
}

/// An optional [`direction`].
pub fn optional_direction<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    Option::<[f64; 3]>::deserialize(d)?
        .map(|v| unit(v).map_err(D::Error::custom))
        .transpose()
}

/// `v` as a unit vector, or why it is not a direction.
fn unit(v: [f64; 3]) -> Result<[f64; 3], String> {
    // Scaled by its largest component first: (1e300, 0, 0) squared
    // overflowed to an infinite norm and divided into a zero vector.
    let largest = v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let scaled = v.map(|c| c / largest);
    let norm = largest * scaled.iter().map(|c| c * c).sum::<f64>().sqrt();
    if v.iter().all(|c| c.is_finite()) && largest.is_finite() && largest > 0.0 {
        // A unit vector is kept as written, so that a printed environment
        // loads back to the same value (dividing by a norm one ulp off 1
        // would move its last digit).
        if (norm - 1.0).abs() <= 4.0 * f64::EPSILON {
            Ok(v)
        } else {
            let n = norm / largest;
            Ok(scaled.map(|c| c / n))
        }
    } else {
        Err(format!(
            "({}, {}, {}) is not a direction: its components must be finite and not all zero",
            v[0], v[1], v[2]
        ))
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

#[cfg(test)]
mod direction_tests {
    use super::unit;

    #[test]
    fn a_direction_is_made_unit_whatever_its_scale_and_a_null_one_is_refused() {
        assert_eq!(unit([1e300, 0.0, 0.0]).unwrap(), [1.0, 0.0, 0.0]);
        let tiny = unit([0.0, 3e-5, 4e-5]).unwrap();
        assert!((tiny[1] - 0.6).abs() < 1e-12 && (tiny[2] - 0.8).abs() < 1e-12);
        assert!(unit([0.0, 0.0, 0.0]).is_err());
        assert_eq!(unit([1e-200, 0.0, 0.0]).unwrap(), [1.0, 0.0, 0.0]);
        assert!(unit([f64::NAN, 0.0, 1.0]).is_err());
        // A unit vector is kept bit for bit, so a printed file loads back equal.
        let n = [-0.2588190451025208, 0.0, 0.9659258262890683];
        assert_eq!(unit(n).unwrap(), n);
    }
}
