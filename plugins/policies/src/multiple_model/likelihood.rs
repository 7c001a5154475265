//! Each submodel's likelihood of a tick's reports: the residual of every
//! regression row under the held θ̂ (a Gaussian with an outlier floor),
//! the axes a submodel does not model scored as free or as a constraint,
//! and the Occam penalty.

use super::{MultipleModel, AXES};
use mmt_framework::plugin::{EstimateReport, PolicyArgs, MAX_PARAMETERS};

impl MultipleModel {
    /// The free-space axis (by channel name) each submodel's channels model.
    pub(super) fn axes(args: &PolicyArgs) -> Vec<Vec<Option<usize>>> {
        let free = args
            .channel_names
            .get(args.free_submodel as usize)
            .map_or(&[][..], Vec::as_slice);
        args.channel_names
            .iter()
            .map(|names| {
                names
                    .iter()
                    .map(|n| free.iter().position(|f| f == n).filter(|&a| a < AXES))
                    .collect()
            })
            .collect()
    }

    /// Log of a mixture of two densities given by their logs.
    pub(super) fn log_sum(a: f64, b: f64) -> f64 {
        let (hi, lo) = if a > b { (a, b) } else { (b, a) };
        if hi == f64::NEG_INFINITY {
            hi
        } else {
            hi + (lo - hi).exp().ln_1p()
        }
    }

    /// Adds one report's residual under θ̂ to its submodel's likelihood.
    pub(super) fn score(&mut self, r: &EstimateReport) {
        let s = r.submodel as usize;
        if s >= self.held.len() {
            return;
        }
        self.reported[s] += 1;
        let n = (r.parameters as usize).min(MAX_PARAMETERS);
        let row = &r.regression;
        let predicted: f64 = row.phi[..n]
            .iter()
            .zip(&self.held[s][..n])
            .map(|(p, t)| p * t)
            .sum();
        let residual = row.y - predicted;
        if residual.is_finite() {
            // Gaussian, or now and then an outlier anywhere in the spread
            // (a stick-slip reversal, an impact): log of the mixture.
            let gaussian =
                self.log_inlier + self.log_normal - 0.5 * residual * residual * self.precision;
            let l = Self::log_sum(gaussian, self.log_outlier);
            self.log_likelihood[s] += l;
            let axis = self
                .axis_of
                .get(s)
                .and_then(|a| a.get(r.channel as usize).copied().flatten());
            if let Some(a) = axis {
                self.covered[s][a] += 1;
                if s == self.free as usize {
                    self.free_score[a] += l;
                    self.free_rows[a] += 1;
                }
            }
        }
        // A row the submodel declares uninformative (outside its equation,
        // as a cavity's floor, or telling it nothing, as no load on a wall)
        // makes no prediction: that axis is scored as one it does not model.
    }

    /// Completes this tick's log-likelihoods: the axes each submodel does
    /// not model, and the Occam penalty; a submodel that did not report is
    /// not a candidate. An unmodelled axis is either free (no constraint
    /// acts on it: it moves as free space says, scored as free space's) or
    /// holds a constraint force, uniform over the spread: resting on a
    /// cavity's floor, whose walls are untouched, scores as on a table,
    /// and a wall pushed scores as a constraint.
    pub(super) fn close_likelihoods(&mut self) {
        for s in 0..self.held.len() {
            let reported = self.reported[s];
            let batches = reported / self.channels[s].max(1);
            if reported == 0 || batches == 0 {
                self.log_likelihood[s] = f64::NEG_INFINITY;
                continue;
            }
            for a in 0..AXES {
                let unmodelled = batches.saturating_sub(self.covered[s][a]);
                if unmodelled == 0 {
                    continue;
                }
                let free = if self.free_rows[a] > 0 {
                    self.free_score[a] / self.free_rows[a] as f64
                } else {
                    f64::NEG_INFINITY
                };
                let axis = Self::log_sum(self.log_unconstrained + free, self.log_constrained);
                self.log_likelihood[s] += unmodelled as f64 * axis;
            }
            self.log_likelihood[s] -=
                (batches * self.parameter_count(s)) as f64 * self.c.complexity_penalty;
        }
    }
}
