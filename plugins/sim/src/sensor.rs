//! The ATI Mini40 between flange and gripper (§6.1, Appendix A.2).
//!
//! It measures the force the flange transmits to gripper plus object, in its
//! own frame. At start it is biased with the gripper only hanging still, so the
//! gripper's weight is removed (A.2). Readings are noisy and quantised (0.04 N
//! in x and y, 0.08 N in z). An optional slow rotation of the sensor about its
//! x axis (the orientation drift of A.2) makes the biased-out weight reappear
//! as a DC offset, because the reading is still taken as world-aligned. Every
//! effect can be switched off.

use mmt_framework::check;
use mmt_framework::signals::Vec3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// F/T sensor model settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Standard deviation of the Gaussian noise per axis, N; zeros switch it off.
    pub noise_std: [f64; 3],
    /// Quantisation step per axis, N; zeros switch it off.
    pub resolution: [f64; 3],
    /// Remove the bias at start with the gripper only (A.2).
    pub bias: bool,
    /// Rotation rate of the sensor about its x axis, rad/s (A.2's drift); 0 is off.
    #[serde(deserialize_with = "check::finite")]
    pub drift_rate: f64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            noise_std: [0.02, 0.02, 0.04],
            resolution: [0.04, 0.04, 0.08],
            bias: true,
            drift_rate: 0.0,
        }
    }
}

/// The sensor's state.
#[derive(Clone, Debug)]
pub struct ForceSensor {
    config: SensorConfig,
    bias: Vec3,
    rng: StdRng,
    unit: Normal<f64>,
}

/// Rotation of the sensor frame about x by `angle`: world vector → sensor frame.
fn into_sensor(v: &Vec3, angle: f64) -> Vec3 {
    let (s, c) = angle.sin_cos();
    Vec3::new(v.x, c * v.y + s * v.z, -s * v.y + c * v.z)
}

impl ForceSensor {
    /// A sensor biased against `tare`, the flange force with the gripper only
    /// hanging still (world frame, N).
    pub fn new(config: SensorConfig, seed: u64, tare: Vec3) -> Self {
        ForceSensor {
            bias: if config.bias { tare } else { Vec3::zeros() },
            config,
            rng: StdRng::seed_from_u64(seed),
            unit: Normal::new(0.0, 1.0).expect("unit normal"),
        }
    }

    /// The sensor frame's rotation about x at time `t`, rad.
    pub fn drift_angle(&self, t: f64) -> f64 {
        self.config.drift_rate * t
    }

    /// The reading at time `t` for a flange force `flange` (world frame, N),
    /// reported as if the sensor were world-aligned.
    pub fn measure(&mut self, flange: &Vec3, t: f64) -> Vec3 {
        let raw = into_sensor(flange, self.drift_angle(t));
        let mut out = raw - self.bias;
        for i in 0..3 {
            if self.config.noise_std[i] > 0.0 {
                out[i] += self.config.noise_std[i] * self.unit.sample(&mut self.rng);
            }
            let q = self.config.resolution[i];
            if q > 0.0 {
                out[i] = (out[i] / q).round() * q;
            }
        }
        out
    }

    /// The DC offset the drift adds at time `t` to a still reading of
    /// `flange` (A.2: the biased-out force seen in the rotated frame).
    pub fn predicted_drift_offset(&self, flange: &Vec3, t: f64) -> Vec3 {
        into_sensor(flange, self.drift_angle(t)) - flange
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantised_and_biased() {
        let config = SensorConfig {
            noise_std: [0.0; 3],
            ..SensorConfig::default()
        };
        let mut s = ForceSensor::new(config, 1, Vec3::new(0.0, 0.0, 6.867));
        let m = s.measure(&Vec3::new(0.05, -0.03, 6.867 + 3.4335), 0.0);
        assert_eq!(m, Vec3::new(0.04, -0.04, 3.44));
    }
}
