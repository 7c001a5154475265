//! Per-tick cost of each thesis system, of the improved proactive
//! system that renders through the proxy, and of the multiple-model
//! systems (every estimator running, the posterior over submodels each
//! tick), without the physics (`cargo bench
//! --bench tick`): everything between two driver exchanges, measured as the
//! whole tick minus the robot driver's exchange (the simulated physics step).
//! Median, p99 and max over at least 100 000 ticks; target p99 < 5 us. Also
//! the real-time factor of the whole simulated run; target at least 50x.

use mmt_framework::plugin::{Fault, RobotCommand, RobotDriver, RobotState, SimulatedRobot};
use mmt_framework::runtime::Run;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Times the driver's exchange so that it can be taken out of the tick.
struct Timed {
    inner: Box<dyn RobotDriver>,
    /// Nanoseconds spent in the driver.
    spent: Arc<AtomicU64>,
}

impl RobotDriver for Timed {
    fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        let t = Instant::now();
        let out = self.inner.exchange(command);
        self.spent
            .fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
        out
    }
    fn simulated(&self) -> Option<&dyn SimulatedRobot> {
        self.inner.simulated()
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let mut registry = mmt_all::registry().expect("built-in registry");
    for name in [
        "thesis/reactive.ron",
        "thesis/proactive.ron",
        "improved/proactive.ron",
        "improved/multiple-model.ron",
        "improved/multiple-model-map.ron",
        "improved/proactive-learned-map.ron",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("environments")
            .join(name);
        let mut env = mmt_framework::config::load(&path, &mut registry).unwrap();
        let mut costs = Vec::with_capacity(200_000);
        let (mut wall, mut simulated) = (0.0, 0.0);
        for seed in 1..=2 {
            env.run.seed = seed;
            let spent = Arc::new(AtomicU64::new(0));
            let s = spent.clone();
            let mut built = Run::build_wrapped(&env, &registry, &mut |h| h, &mut |inner| {
                Box::new(Timed {
                    inner,
                    spent: s.clone(),
                })
            })
            .unwrap();
            let run = built.lockstep().expect("both sites");
            let begin = Instant::now();
            while !run.finished() {
                let before = spent.load(Ordering::Relaxed);
                let t = Instant::now();
                std::hint::black_box(run.step().unwrap());
                let physics = (spent.load(Ordering::Relaxed) - before) as f64 * 1e-9;
                costs.push(t.elapsed().as_secs_f64() - physics);
            }
            wall += begin.elapsed().as_secs_f64();
            simulated += run.time();
        }
        costs.sort_by(f64::total_cmp);
        println!(
            "{name}: tick without physics over {} ticks: median {:.2} us, p99 {:.2} us, max {:.1} us; whole run {:.0}x real time",
            costs.len(),
            percentile(&costs, 0.5) * 1e6,
            percentile(&costs, 0.99) * 1e6,
            costs[costs.len() - 1] * 1e6,
            simulated / wall
        );
    }
}
