//! The one model of a network's impairment that every link applies on its
//! sending side (design §3): a fixed one-way delay, uniform jitter on top
//! and independent random loss, seeded from the run's seed so that a run
//! is reproducible. The in-process `delay` link, its split for two
//! threads and the `zenoh` link between processes all draw from it, so
//! the same environment gives the same losses and delays in each.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Delay, jitter and loss of one direction of a link.
#[derive(Clone, Debug)]
pub struct Impairment {
    one_way: f64,
    jitter: f64,
    loss: f64,
    rng: StdRng,
}

impl Impairment {
    /// One direction with `one_way_s` of delay, jitter uniform in
    /// [0, `jitter_s`] s and a probability `loss` in [0, 1) that a message
    /// is lost, drawn from a generator seeded with `seed`.
    pub fn new(one_way_s: f64, jitter_s: f64, loss: f64, seed: u64) -> Self {
        Impairment {
            one_way: one_way_s,
            jitter: jitter_s,
            loss,
            rng: StdRng::seed_from_u64(seed),
        }
    }

    /// Whether the next message is lost. Draws only when loss is enabled,
    /// so that a lossless link's delays do not depend on it.
    pub fn lost(&mut self) -> bool {
        self.loss > 0.0 && self.rng.random::<f64>() < self.loss
    }

    /// The next message's delay, s: the one-way delay plus its jitter
    /// (drawn only when jitter is enabled).
    pub fn delay(&mut self) -> f64 {
        let jitter = if self.jitter > 0.0 {
            self.rng.random::<f64>() * self.jitter
        } else {
            0.0
        };
        self.one_way + jitter
    }

    /// The next message's fate: lost (None), or its delay, s.
    pub fn sample(&mut self) -> Option<f64> {
        if self.lost() {
            None
        } else {
            Some(self.delay())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_stay_within_the_jitter_and_loss_follows_its_probability() {
        let mut i = Impairment::new(0.1, 0.05, 0.2, 3);
        let mut lost = 0;
        for _ in 0..10_000 {
            match i.sample() {
                None => lost += 1,
                Some(d) => assert!((0.1..=0.15).contains(&d), "{d}"),
            }
        }
        assert!((1700..2300).contains(&lost), "{lost}");
        let mut clean = Impairment::new(0.25, 0.0, 0.0, 3);
        assert!((0..100).all(|_| clean.sample() == Some(0.25)));
    }

    #[test]
    fn the_same_seed_draws_the_same_fates() {
        let draw = |seed| {
            let mut i = Impairment::new(0.0, 0.01, 0.3, seed);
            (0..50).map(|_| i.sample()).collect::<Vec<_>>()
        };
        assert_eq!(draw(7), draw(7));
        assert_ne!(draw(7), draw(8));
    }
}
