//! Benchmarks of the foundation, printed as figures (`cargo bench --bench foundation`):
//! one RLS update with two parameters, and loading plus validating the
//! shipped thesis environment. Each figure is the median of several runs.

use mmt_framework::plugin::EstimatorArgs;
use mmt_framework::registry::EstimatorFamily;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_per_iteration(runs: usize, iterations: usize, mut f: impl FnMut(usize)) -> (f64, f64, f64) {
    let mut per = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        for i in 0..iterations {
            f(i);
        }
        per.push(start.elapsed().as_secs_f64() / iterations as f64);
    }
    let min = per.iter().copied().fold(f64::INFINITY, f64::min);
    let max = per.iter().copied().fold(0.0, f64::max);
    (median(per), min, max)
}

fn main() {
    let mut registry = mmt_all::registry().expect("built-in registry");
    let args = EstimatorArgs {
        parameters: 2,
        rate_hz: 1000.0,
    };

    for kind in ["rls", "rls_bounded"] {
        let mut est = registry
            .build::<EstimatorFamily>(kind, "()", &args)
            .unwrap()
            .into_inner()
            .unwrap();
        let phis: Vec<[f64; 2]> = (0..1024)
            .map(|k| [((k as f64) * 0.37).sin(), ((k as f64) * 0.11).cos() * 3.0])
            .collect();
        let (med, lo, hi) = time_per_iteration(7, 2_000_000, |i| {
            let phi = &phis[i & 1023];
            let y = 0.35 * phi[0] + 0.23 * phi[1];
            black_box(est.update(black_box(phi), black_box(y)));
        });
        println!(
            "{kind} update, 2 parameters: median {:.1} ns (min {:.1}, max {:.1}) over 7 runs of 2e6 updates",
            med * 1e9,
            lo * 1e9,
            hi * 1e9
        );
    }

    let env = Path::new(env!("CARGO_MANIFEST_DIR")).join("environments/thesis/reactive.ron");
    let (med, lo, hi) = time_per_iteration(7, 500, |_| {
        black_box(mmt_framework::config::load(&env, &mut registry).unwrap());
    });
    println!(
        "load + validate environments/thesis/reactive.ron (2 files, 3 submodels): median {:.1} us (min {:.1}, max {:.1}) over 7 runs of 500 loads",
        med * 1e6,
        lo * 1e6,
        hi * 1e6
    );
}
