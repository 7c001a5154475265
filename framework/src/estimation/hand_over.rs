//! What the remote site hands over at a detection (§5.3.6): the outgoing
//! submodel's estimate from before the transition's evidence began.
//!
//! A detector confirms a contact some tens of milliseconds after it began
//! (its debounce, its "still" condition); in between, the outgoing
//! submodel's estimator already fits the new regime's data (the free-space
//! mass fell from 0.600 to 0.541 kg in the 60 ms between a 0.6 kg object
//! touching a table and the table's detection). The history keeps the fused
//! estimate every few milliseconds with the residual it had then, and the
//! hand-over takes the newest one that is old enough and still fitted the
//! old regime at its noise.

use crate::plugin::MAX_PARAMETERS;

/// Slots of the ring; with [`STRIDE_S`] they span 0.32 s.
const SLOTS: usize = 32;
/// Time between two snapshots, s.
const STRIDE_S: f64 = 0.01;
/// How long before the detection a snapshot must be, s: above a detector's
/// usual confirmation delay (10 samples of debounce and the contact's
/// settling).
const LOOKBACK_S: f64 = 0.1;
/// A snapshot whose residual is above this many times the history's least
/// is taken for the new regime's data, and an older one is used.
const CONTAMINATED: f64 = 3.0;

/// A fixed ring of (fused θ, RMS a-priori error over its stride) snapshots;
/// it never allocates after construction.
#[derive(Clone, Debug)]
pub(crate) struct EstimateHistory {
    theta: [[f64; MAX_PARAMETERS]; SLOTS],
    residual: [f64; SLOTS],
    next: usize,
    filled: usize,
    stride: usize,
    tick: usize,
    square_sum: f64,
    squares: usize,
}

impl EstimateHistory {
    /// A history for a site ticking at `rate_hz`.
    pub(crate) fn new(rate_hz: f64) -> Self {
        EstimateHistory {
            theta: [[0.0; MAX_PARAMETERS]; SLOTS],
            residual: [0.0; SLOTS],
            next: 0,
            filled: 0,
            stride: ((STRIDE_S * rate_hz).round() as usize).max(1),
            tick: 0,
            square_sum: 0.0,
            squares: 0,
        }
    }

    /// Forgets every snapshot (the active submodel changed).
    pub(crate) fn clear(&mut self) {
        self.next = 0;
        self.filled = 0;
        self.tick = 0;
        self.square_sum = 0.0;
        self.squares = 0;
    }

    /// Adds one tick's a-priori error (of any channel; non-finite ones are
    /// uninformative and skipped).
    pub(crate) fn error(&mut self, e: f64) {
        if e.is_finite() {
            self.square_sum += e * e;
            self.squares += 1;
        }
    }

    /// Ends one tick; true when a snapshot is due (then call [`Self::snapshot`]).
    pub(crate) fn tick(&mut self) -> bool {
        self.tick += 1;
        self.tick % self.stride == 0
    }

    /// Stores the fused θ with the RMS error since the last snapshot.
    pub(crate) fn snapshot(&mut self, theta: [f64; MAX_PARAMETERS]) {
        let rms = if self.squares > 0 {
            (self.square_sum / self.squares as f64).sqrt()
        } else {
            0.0
        };
        self.theta[self.next] = theta;
        self.residual[self.next] = rms;
        self.next = (self.next + 1) % SLOTS;
        self.filled = (self.filled + 1).min(SLOTS);
        self.square_sum = 0.0;
        self.squares = 0;
    }

    /// The estimate to hand over: the newest snapshot at least the lookback
    /// old whose residual was near the history's least; older ones if it
    /// was not; None without a snapshot that old.
    pub(crate) fn before_transition(&self) -> Option<[f64; MAX_PARAMETERS]> {
        let back = ((LOOKBACK_S / STRIDE_S).round() as usize).max(1);
        if self.filled <= back {
            return None;
        }
        let slot = |age: usize| (self.next + SLOTS - 1 - age) % SLOTS;
        let least = (0..self.filled)
            .map(|age| self.residual[slot(age)])
            .fold(f64::INFINITY, f64::min);
        let mut age = back;
        while age + 1 < self.filled && self.residual[slot(age)] > CONTAMINATED * least.max(1e-9) {
            age += 1;
        }
        Some(self.theta[slot(age)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn theta(m: f64) -> [f64; MAX_PARAMETERS] {
        let mut t = [0.0; MAX_PARAMETERS];
        t[0] = m;
        t
    }

    /// 1 kHz: a snapshot every 10 ticks of θ = `m(k)` with error `e(k)`.
    fn fill(
        h: &mut EstimateHistory,
        ticks: usize,
        m: impl Fn(usize) -> f64,
        e: impl Fn(usize) -> f64,
    ) {
        for k in 0..ticks {
            h.error(e(k));
            if h.tick() {
                h.snapshot(theta(m(k)));
            }
        }
    }

    #[test]
    fn the_hand_over_skips_the_estimate_fitted_to_contact_data() {
        let mut h = EstimateHistory::new(1000.0);
        assert_eq!(h.before_transition(), None);
        // 0.5 s of free space at 0.60 kg, then 60 ms of contact drag the
        // estimate down with large errors; and a detection.
        fill(
            &mut h,
            560,
            |k| {
                if k < 500 {
                    0.60
                } else {
                    0.60 - 0.001 * (k - 500) as f64
                }
            },
            |k| if k < 500 { 0.03 } else { 4.0 },
        );
        assert_eq!(h.before_transition().unwrap()[0], 0.60);
        // Contact for longer than the lookback: still the free-space value.
        fill(&mut h, 150, |_| 0.40, |_| 4.0);
        assert_eq!(h.before_transition().unwrap()[0], 0.60);
        // Without contamination, the snapshot 0.1 s old.
        let mut h = EstimateHistory::new(1000.0);
        fill(&mut h, 300, |k| k as f64, |_| 0.03);
        assert_eq!(h.before_transition().unwrap()[0], 199.0);
        h.clear();
        assert_eq!(h.before_transition(), None);
    }
}
