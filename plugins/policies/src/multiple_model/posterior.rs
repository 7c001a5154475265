//! The probability of each submodel being the one in effect, recursed over
//! ticks as the mode probabilities of an interacting multiple-model filter
//! (Blom & Bar-Shalom 1988): a Markov prediction with a constant switching
//! hazard, then Bayes' rule with each submodel's likelihood of the tick.

/// Mode probabilities over `n` submodels; allocated once.
#[derive(Clone, Debug, PartialEq)]
pub struct Posterior {
    p: Vec<f64>,
    /// Probability per tick that the regime changes, spread evenly over
    /// the other submodels (the Markov transition matrix's off-diagonal).
    hazard: f64,
    /// Scratch for the likelihoods' exponentials.
    weight: Vec<f64>,
}

impl Posterior {
    /// Uniform probabilities over `n` submodels, switching with `hazard`
    /// per tick.
    pub fn new(n: usize, hazard: f64) -> Self {
        let n = n.max(1);
        Posterior {
            p: vec![1.0 / n as f64; n],
            hazard: hazard.clamp(0.0, 1.0),
            weight: vec![0.0; n],
        }
    }

    /// Each submodel's probability, summing to 1.
    pub fn probabilities(&self) -> &[f64] {
        &self.p
    }

    /// The most probable submodel and its probability.
    pub fn most_probable(&self) -> (usize, f64) {
        self.p
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |best, (i, p)| {
                if p > best.1 {
                    (i, p)
                } else {
                    best
                }
            })
    }

    /// One tick: the Markov prediction, then the update with each
    /// submodel's log-likelihood (natural log; −∞ for an ineligible
    /// submodel, NaN counted as −∞). When no submodel is eligible the
    /// prediction alone is kept: the tick told nothing.
    pub fn update(&mut self, log_likelihood: &[f64]) {
        let n = self.p.len();
        if n > 1 {
            let off = self.hazard / (n - 1) as f64;
            for p in &mut self.p {
                *p = (1.0 - self.hazard) * *p + off * (1.0 - *p);
            }
        }
        let top = log_likelihood
            .iter()
            .take(n)
            .copied()
            .filter(|l| !l.is_nan())
            .fold(f64::NEG_INFINITY, f64::max);
        if top == f64::NEG_INFINITY {
            return;
        }
        let mut total = 0.0;
        for (i, w) in self.weight.iter_mut().enumerate() {
            let l = log_likelihood.get(i).copied().unwrap_or(f64::NEG_INFINITY);
            // Relative to the best, so that the exponential cannot overflow
            // and the best keeps its predicted probability at least.
            *w = if l.is_nan() {
                0.0
            } else {
                self.p[i] * (l - top).exp()
            };
            total += *w;
        }
        if total > 0.0 && total.is_finite() {
            for (p, w) in self.p.iter_mut().zip(&self.weight) {
                *p = w / total;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum(p: &Posterior) -> f64 {
        p.probabilities().iter().sum()
    }

    #[test]
    fn evidence_moves_the_probability_and_the_hazard_bounds_how_far() {
        let mut p = Posterior::new(3, 1e-3);
        for _ in 0..50 {
            p.update(&[0.0, -5.0, -5.0]);
        }
        let (best, prob) = p.most_probable();
        assert_eq!(best, 0);
        assert!(prob > 0.99, "{prob}");
        // However long the evidence lasted, the others keep what the hazard
        // gives them each tick (times one tick's likelihood ratio, e^-5),
        // so a change of regime is seen in ticks, not in seconds.
        assert!(p.probabilities()[1] > 1e-3 / 2.0 * (-5.0f64).exp() * 0.9);
        let mut ticks = 0;
        while p.most_probable().0 != 1 {
            p.update(&[-5.0, 0.0, -5.0]);
            ticks += 1;
            assert!(ticks < 10, "the new regime took more than 10 ticks");
        }
        assert!((sum(&p) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn equal_likelihoods_keep_the_prediction_and_ineligible_ones_drop_out() {
        let mut p = Posterior::new(2, 0.0);
        p.update(&[-3.0, -3.0]);
        assert_eq!(p.probabilities(), &[0.5, 0.5]);
        p.update(&[f64::NEG_INFINITY, -1e6]);
        assert_eq!(p.probabilities(), &[0.0, 1.0]);
        // Nothing eligible: the tick tells nothing.
        p.update(&[f64::NAN, f64::NEG_INFINITY]);
        assert_eq!(p.probabilities(), &[0.0, 1.0]);
    }
}
