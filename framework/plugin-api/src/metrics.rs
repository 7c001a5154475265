//! Evaluation metrics of §6.4 and the REE switching criterion of §5.2.4.

/// The relative estimation error over a sliding window of N samples (eq. 5.1):
/// `REE = |mean(e over the window)| / max|e|`, with `max|e|` the largest error
/// magnitude seen since the last reset. The window is allocated once.
#[derive(Clone, Debug)]
pub struct ReeWindow {
    errors: Vec<f64>,
    next: usize,
    filled: usize,
    sum: f64,
    max_abs: f64,
}

/// The thesis's REE threshold: 1 % (§5.2.4, §6.4.1).
pub const REE_THRESHOLD: f64 = 0.01;

impl ReeWindow {
    /// A window of `n >= 1` samples (the thesis uses N = 100 at 1 kHz).
    pub fn new(n: usize) -> Self {
        ReeWindow {
            errors: vec![0.0; n.max(1)],
            next: 0,
            filled: 0,
            sum: 0.0,
            max_abs: 0.0,
        }
    }

    /// Window length N.
    pub fn len(&self) -> usize {
        self.errors.len()
    }

    /// True when no error has been pushed since the last reset.
    pub fn is_empty(&self) -> bool {
        self.filled == 0
    }

    /// Forgets every error.
    pub fn reset(&mut self) {
        self.errors.iter_mut().for_each(|e| *e = 0.0);
        self.next = 0;
        self.filled = 0;
        self.sum = 0.0;
        self.max_abs = 0.0;
    }

    /// Adds one a-priori estimation error; returns the REE once the window is full.
    pub fn push(&mut self, error: f64) -> Option<f64> {
        if !error.is_finite() {
            return self.ree();
        }
        let n = self.errors.len();
        if self.filled == n {
            self.sum -= self.errors[self.next];
        } else {
            self.filled += 1;
        }
        self.errors[self.next] = error;
        self.sum += error;
        self.next = (self.next + 1) % n;
        self.max_abs = self.max_abs.max(error.abs());
        self.ree()
    }

    /// REE as a fraction (0.01 = 1 %), once the window is full.
    pub fn ree(&self) -> Option<f64> {
        if self.filled < self.errors.len() || self.max_abs == 0.0 {
            return None;
        }
        // Recompute the sum exactly now and then would cost a loop; the
        // running sum's drift over a run is far below the 1 % threshold.
        Some((self.sum / self.filled as f64).abs() / self.max_abs)
    }

    /// True when the window is full and REE is below `threshold`.
    pub fn satisfied(&self, threshold: f64) -> bool {
        self.ree().is_some_and(|r| r < threshold)
    }
}

/// Convergence time, eq. 6.1: `C_t = t(REE < 1 %) - t(detection)`, s.
pub fn convergence_time(t_ree: f64, t_detection: f64) -> f64 {
    t_ree - t_detection
}

/// Normalised RMS error of rendered against measured force on one axis,
/// eq. 6.2, as a fraction (0.1 = 10 %, the JND threshold):
/// `‖F_s - F_m‖ / √N / (max F_s - min F_s)`. `None` for empty or unequal
/// inputs, or a measured force with no range.
pub fn nrmse(measured: &[f64], rendered: &[f64]) -> Option<f64> {
    if measured.is_empty() || measured.len() != rendered.len() {
        return None;
    }
    let (mut lo, mut hi, mut sq) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for (s, m) in measured.iter().zip(rendered) {
        lo = lo.min(*s);
        hi = hi.max(*s);
        sq += (s - m) * (s - m);
    }
    let range = hi - lo;
    (range > 0.0).then(|| sq.sqrt() / (measured.len() as f64).sqrt() / range)
}

/// The NRMSE a perfect model would score against `measured`: the sensor's
/// noise (with quantisation) over the signal's range. The noise is estimated
/// from the signal itself, `σ ≈ RMS(Δx) / √2` over consecutive samples, which
/// white noise dominates at 1 kHz; so the floor needs no sensor model and
/// holds on hardware. `None` where [`nrmse`] is `None`.
pub fn noise_floor(measured: &[f64]) -> Option<f64> {
    if measured.len() < 2 {
        return None;
    }
    let (lo, hi) = measured
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let range = hi - lo;
    let sq: f64 = measured.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
    let sigma = (sq / (measured.len() - 1) as f64 / 2.0).sqrt();
    (range > 0.0).then(|| sigma / range)
}

/// Rate of a vector signal sampled every `dt` s: the largest one-sample
/// change (N for a force) and the RMS of the rate (N/s), or `None` for
/// fewer than two samples.
pub fn rate(samples: &[crate::signals::Vec3], dt: f64) -> Option<(f64, f64)> {
    if samples.len() < 2 {
        return None;
    }
    let (mut max, mut sq) = (0.0f64, 0.0);
    for w in samples.windows(2) {
        let d = (w[1] - w[0]).norm();
        max = max.max(d);
        sq += (d / dt).powi(2);
    }
    Some((max, (sq / (samples.len() - 1) as f64).sqrt()))
}

/// The JND threshold for force in the arm: 10 % (§6.4.2).
pub const JND_THRESHOLD: f64 = 0.10;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_floor_of_white_noise_over_a_ramp_is_sigma_over_range() {
        // A slow 10 N ramp plus uniform white noise in ±0.1 N (σ = 0.1/√3),
        // from a fixed linear congruential generator.
        let mut state: u64 = 12345;
        let x: Vec<f64> = (0..20_000)
            .map(|i| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (state >> 11) as f64 / (1u64 << 53) as f64;
                i as f64 * 5e-4 + 0.2 * (u - 0.5)
            })
            .collect();
        let floor = noise_floor(&x).unwrap();
        let expected = 0.1 / 3f64.sqrt() / 10.0;
        assert!(
            (floor - expected).abs() < 0.03 * expected,
            "{floor} vs {expected}"
        );
        assert_eq!(noise_floor(&[1.0, 1.0, 1.0]), None);
    }

    #[test]
    fn rate_finds_the_largest_step_and_the_rms() {
        use crate::signals::Vec3;
        let s = [
            Vec3::zeros(),
            Vec3::new(0.0, 0.3, 0.4),
            Vec3::new(0.0, 0.3, 0.4),
        ];
        let (max, rms) = rate(&s, 1e-3).unwrap();
        assert!((max - 0.5).abs() < 1e-12);
        assert!((rms - (500.0f64 * 500.0 / 2.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn ree_of_a_constant_error_is_one() {
        let mut w = ReeWindow::new(100);
        for _ in 0..99 {
            assert_eq!(w.push(2.0), None);
        }
        assert!((w.push(2.0).unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ree_falls_below_threshold_when_errors_settle() {
        let mut w = ReeWindow::new(100);
        w.push(10.0);
        for k in 0..100 {
            w.push(if k % 2 == 0 { 0.01 } else { -0.01 });
        }
        assert!(w.satisfied(REE_THRESHOLD), "{:?}", w.ree());
        w.reset();
        assert!(w.is_empty());
        assert_eq!(w.ree(), None);
    }

    #[test]
    fn nrmse_matches_hand_computation() {
        let s = [0.0, 1.0, 2.0, 3.0];
        let m = [0.0, 1.0, 2.0, 5.0];
        // ‖e‖ = 2, √N = 2, range = 3  =>  1/3.
        assert!((nrmse(&s, &m).unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(nrmse(&s, &m[..3]), None);
        assert_eq!(nrmse(&[1.0, 1.0], &[1.0, 1.0]), None);
        assert_eq!(convergence_time(3.5, 1.25), 2.25);
    }
}
