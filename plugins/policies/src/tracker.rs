//! Per submodel channel: the REE window of its a-priori errors (eq. 5.1) and
//! the mean of θ over the same window, the parameters a policy sends.

use mmt_framework::estimation::Fusion;
use mmt_framework::metrics::ReeWindow;
use mmt_framework::plugin::{EstimateReport, SubmodelId, MAX_PARAMETERS};

struct Channel {
    ree: ReeWindow,
    /// Squares of the window's finite a-priori errors, and their sum.
    squares: Vec<f64>,
    square_sum: f64,
    square_next: usize,
    square_filled: usize,
    thetas: Vec<[f64; MAX_PARAMETERS]>,
    /// The newest report's variances.
    variance: [f64; MAX_PARAMETERS],
    /// The largest variance seen since the estimator last restarted (its
    /// prior, or what forgetting wound it up to while unexcited); see
    /// [`EstimateTracker::restarted`].
    peak: [f64; MAX_PARAMETERS],
    parameters: usize,
    next: usize,
    filled: usize,
}

impl Channel {
    /// True when the window is full and its RMS a-priori error is at most
    /// `bound`, N.
    fn residual_within(&self, bound: f64) -> bool {
        let n = self.squares.len();
        // The running sum is refreshed from the window now and then would
        // cost a loop; clamp its rounding below 0.
        self.square_filled == n && (self.square_sum.max(0.0) / n as f64).sqrt() <= bound
    }
}

/// A channel informs a submodel's estimate when its inverse variance of a
/// parameter is at least this share of the best-informed channel's
/// ([`EstimateTracker::informing`]).
pub const INFORMING_SHARE: f64 = 0.1;

/// REE and windowed θ of every channel of every submodel; allocated once.
pub struct EstimateTracker {
    channels: Vec<Vec<Channel>>,
    window: usize,
    threshold: f64,
}

impl EstimateTracker {
    /// A tracker for submodels with `channels[s]` channels, window N, threshold.
    pub fn new(channels: &[usize], window: usize, threshold: f64) -> Self {
        EstimateTracker {
            channels: channels
                .iter()
                .map(|&n| {
                    (0..n)
                        .map(|_| Channel {
                            ree: ReeWindow::new(window),
                            squares: vec![0.0; window.max(1)],
                            square_sum: 0.0,
                            square_next: 0,
                            square_filled: 0,
                            thetas: vec![[0.0; MAX_PARAMETERS]; window],
                            variance: [f64::NAN; MAX_PARAMETERS],
                            peak: [0.0; MAX_PARAMETERS],
                            parameters: 0,
                            next: 0,
                            filled: 0,
                        })
                        .collect()
                })
                .collect(),
            window,
            threshold,
        }
    }

    /// Adds one report.
    pub fn push(&mut self, r: &EstimateReport) {
        let Some(ch) = self
            .channels
            .get_mut(r.submodel as usize)
            .and_then(|c| c.get_mut(r.channel as usize))
        else {
            return;
        };
        ch.ree.push(r.error);
        if r.error.is_finite() {
            let n = ch.squares.len();
            let e2 = r.error * r.error;
            ch.square_sum += e2 - ch.squares[ch.square_next];
            ch.squares[ch.square_next] = e2;
            ch.square_next = (ch.square_next + 1) % n;
            ch.square_filled = (ch.square_filled + 1).min(n);
        }
        ch.thetas[ch.next] = r.theta;
        ch.variance = r.variance;
        ch.parameters = (r.parameters as usize).min(MAX_PARAMETERS);
        for (p, v) in ch.peak.iter_mut().zip(r.variance) {
            if v.is_finite() {
                *p = p.max(v);
            }
        }
        ch.next = (ch.next + 1) % self.window;
        ch.filled = (ch.filled + 1).min(self.window);
    }

    /// The remote estimators of `s` restarted (its remote detection): the
    /// variances to shrink from are those reported from now on. Kept apart
    /// from [`Self::reset`], which the policy calls when both sites agree,
    /// often after the restarted estimator has already converged (free
    /// space identifies the mass within milliseconds).
    pub fn restarted(&mut self, s: SubmodelId) {
        if let Some(chs) = self.channels.get_mut(s as usize) {
            for ch in chs {
                ch.peak = [0.0; MAX_PARAMETERS];
            }
        }
    }

    /// Forgets a submodel's REE and θ windows (after a switch, the
    /// criterion starts anew).
    pub fn reset(&mut self, s: SubmodelId) {
        if let Some(chs) = self.channels.get_mut(s as usize) {
            for ch in chs {
                ch.ree.reset();
                ch.squares.iter_mut().for_each(|e2| *e2 = 0.0);
                ch.square_sum = 0.0;
                ch.square_next = 0;
                ch.square_filled = 0;
                ch.next = 0;
                ch.filled = 0;
            }
        }
    }

    /// The largest REE over a submodel's channels, once every window is full.
    pub fn ree(&self, s: SubmodelId) -> Option<f64> {
        let chs = self.channels.get(s as usize)?;
        chs.iter()
            .map(|c| c.ree.ree())
            .try_fold(0.0f64, |m, r| r.map(|r| m.max(r)))
    }

    /// True when every channel of `s` has a full window whose RMS a-priori
    /// error is at most `bound`, N: the estimate predicts the force to the
    /// sensor's noise. Unlike REE (|mean| / max of the errors), noise
    /// alone does not meet it by balancing inside the window, nor miss it.
    pub fn residual_within(&self, s: SubmodelId, bound: f64) -> bool {
        self.all_judged(s, None, |c| c.residual_within(bound))
    }

    /// [`Self::residual_within`] over the channels that inform `s`'s
    /// estimate ([`Self::informing`]; parameters marked `skip` are not
    /// estimated here).
    pub fn informing_residual_within(
        &self,
        s: SubmodelId,
        bound: f64,
        skip: &[bool; MAX_PARAMETERS],
    ) -> bool {
        self.all_judged(s, Some(skip), |c| c.residual_within(bound))
    }

    /// [`Self::satisfied`] over the channels that inform `s`'s estimate
    /// ([`Self::informing`]): REE < threshold on each of them.
    pub fn informing_satisfied(&self, s: SubmodelId, skip: &[bool; MAX_PARAMETERS]) -> bool {
        self.all_judged(s, Some(skip), |c| c.ree.satisfied(self.threshold))
    }

    /// True when `s` has channels and `test` holds on every one of them
    /// that informs its estimate (with `skip` given, [`Self::informing`]),
    /// or, when none does (every parameter skipped, or no report yet), on
    /// every channel.
    fn all_judged(
        &self,
        s: SubmodelId,
        skip: Option<&[bool; MAX_PARAMETERS]>,
        test: impl Fn(&Channel) -> bool,
    ) -> bool {
        let Some(chs) = self.channels.get(s as usize).filter(|c| !c.is_empty()) else {
            return false;
        };
        let judged = |c: usize| skip.is_none_or(|k| self.informing(s, c, k));
        let any = (0..chs.len()).any(judged);
        chs.iter()
            .enumerate()
            .filter(|(c, _)| !any || judged(*c))
            .all(|(_, c)| test(c))
    }

    /// True when channel `c` of `s` informs the estimate a policy sends: for
    /// some parameter not marked `skip`, its inverse variance is at least
    /// [`INFORMING_SHARE`] of the best-informed channel's (or it keeps no
    /// variance). [`Self::mean_theta`] weighs the channels by inverse
    /// variance, so a channel below that share moves the sent value by
    /// less than a tenth of its own error: the y channel of a rub along x,
    /// where the arm's sideways wobble (about a fifth of the speed on the
    /// MuJoCo rig's FR3) gives μ a regressor whose force the submodel does
    /// not predict, and whose REE then never falls below 1 % while the x
    /// channel has converged.
    pub fn informing(&self, s: SubmodelId, c: usize, skip: &[bool; MAX_PARAMETERS]) -> bool {
        let Some(chs) = self.channels.get(s as usize) else {
            return false;
        };
        let Some(ch) = chs.get(c) else {
            return false;
        };
        (0..ch.parameters).any(|i| {
            if skip[i] {
                return false;
            }
            let v = ch.variance[i];
            if !v.is_finite() {
                return v.is_nan();
            }
            let best = chs
                .iter()
                .map(|o| o.variance[i])
                .filter(|v| v.is_finite())
                .fold(f64::INFINITY, f64::min);
            v * INFORMING_SHARE <= best
        })
    }

    /// True when every channel of `s` has a full window of reports.
    pub fn full(&self, s: SubmodelId) -> bool {
        self.channels
            .get(s as usize)
            .filter(|c| !c.is_empty())
            .is_some_and(|chs| chs.iter().all(|c| c.filled == self.window))
    }

    /// True when every channel of `s` satisfies REE < threshold.
    pub fn satisfied(&self, s: SubmodelId) -> bool {
        !self.channels.get(s as usize).is_none_or(|c| c.is_empty())
            && self.ree(s).is_some_and(|r| r < self.threshold)
    }

    /// True when the data has informed every parameter of `s`: in some
    /// channel its variance has shrunk to `fraction` of the largest it had
    /// since the reset. A parameter whose regressor stayed zero (μ while the
    /// object sticks) keeps or grows its variance and is not excited. An
    /// estimator that keeps no variance (NaN) counts as excited; one whose
    /// variance overflowed does not.
    /// Parameters marked `known` are not asked for.
    pub fn excited(&self, s: SubmodelId, fraction: f64, known: &[bool; MAX_PARAMETERS]) -> bool {
        let Some(chs) = self.channels.get(s as usize).filter(|c| !c.is_empty()) else {
            return false;
        };
        let n = chs.iter().map(|c| c.parameters).max().unwrap_or(0);
        (0..n).all(|i| known[i] || self.parameter_excited(s, i, fraction))
    }

    /// True when the data has informed parameter `i` of `s` (see [`Self::excited`]).
    pub fn parameter_excited(&self, s: SubmodelId, i: usize, fraction: f64) -> bool {
        self.channels.get(s as usize).is_some_and(|chs| {
            chs.iter().any(|c| {
                let v = c.variance.get(i).copied().unwrap_or(f64::INFINITY);
                c.filled > 0 && (v.is_nan() || (v.is_finite() && v <= fraction * c.peak[i]))
            })
        })
    }

    /// θ averaged over each channel's window, the channels then combined
    /// by inverse variance ([`Fusion`]): the best-informed channel's value
    /// of a shared parameter, not the mean of an informed and an idle one.
    pub fn mean_theta(&self, s: SubmodelId) -> [f64; MAX_PARAMETERS] {
        let mut fusion = Fusion::new();
        if let Some(chs) = self.channels.get(s as usize) {
            for ch in chs.iter().filter(|c| c.filled > 0) {
                let mut mean = [0.0; MAX_PARAMETERS];
                for th in &ch.thetas[..ch.filled] {
                    for (acc, v) in mean.iter_mut().zip(th) {
                        *acc += v / ch.filled as f64;
                    }
                }
                fusion.add(&mean, &ch.variance);
            }
        }
        fusion.theta()
    }
}
