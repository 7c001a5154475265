//! Per submodel channel: the REE window of its a-priori errors (eq. 5.1) and
//! the mean of θ over the same window, the parameters a policy sends.

use mmt_framework::metrics::ReeWindow;
use mmt_framework::plugin::{EstimateReport, SubmodelId, MAX_PARAMETERS};

struct Channel {
    ree: ReeWindow,
    thetas: Vec<[f64; MAX_PARAMETERS]>,
    next: usize,
    filled: usize,
}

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
                            thetas: vec![[0.0; MAX_PARAMETERS]; window],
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
        ch.thetas[ch.next] = r.theta;
        ch.next = (ch.next + 1) % self.window;
        ch.filled = (ch.filled + 1).min(self.window);
    }

    /// Forgets a submodel's history (after a switch, the criterion starts anew).
    pub fn reset(&mut self, s: SubmodelId) {
        if let Some(chs) = self.channels.get_mut(s as usize) {
            for ch in chs {
                ch.ree.reset();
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

    /// True when every channel of `s` satisfies REE < threshold.
    pub fn satisfied(&self, s: SubmodelId) -> bool {
        !self.channels.get(s as usize).is_none_or(|c| c.is_empty())
            && self.ree(s).is_some_and(|r| r < self.threshold)
    }

    /// θ averaged over the window and over the submodel's channels.
    pub fn mean_theta(&self, s: SubmodelId) -> [f64; MAX_PARAMETERS] {
        let mut sum = [0.0; MAX_PARAMETERS];
        let mut n = 0usize;
        if let Some(chs) = self.channels.get(s as usize) {
            for ch in chs {
                for th in &ch.thetas[..ch.filled] {
                    for (acc, v) in sum.iter_mut().zip(th) {
                        *acc += v;
                    }
                    n += 1;
                }
            }
        }
        if n > 0 {
            sum.iter_mut().for_each(|v| *v /= n as f64);
        }
        sum
    }
}
