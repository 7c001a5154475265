//! Replay speed: a recorded protocol run (made here with the simulated rig)
//! fed through each thesis system open loop, without logging, as a
//! real-time factor (simulated seconds per wall second). `mmt replay` adds
//! reading the MCAP and writing a new log and plots on top.

use mmt_framework::plugin::{MasterState, RobotState};
use mmt_framework::runtime::{replay_drivers, RecordedTick, Run, Sites};
use std::time::Instant;

fn main() {
    let mut registry = mmt_all::registry().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let load = |name: &str, registry: &mut mmt_framework::registry::Registry| {
        mmt_framework::config::load(&root.join("environments/thesis").join(name), registry).unwrap()
    };
    let env = load("proactive.ron", &mut registry);
    let mut recorded = Run::build(&env, &registry, Sites::Both).unwrap();
    let run = recorded.lockstep().expect("both sites");
    let mut ticks = Vec::with_capacity(100_000);
    while !run.finished() {
        let r = run.step().unwrap();
        ticks.push(RecordedTick {
            master: MasterState {
                t: r.t,
                position: r.master,
                velocity: r.master_velocity,
                orientation: Default::default(),
                clutch: r.clutch,
            },
            robot: RobotState {
                t: r.remote.state.t,
                position: r.remote.state.position,
                velocity: r.remote.state.velocity,
                wrench: r.remote.state.wrench,
            },
            truth: r.remote.truth,
        });
    }
    let simulated = ticks.len() as f64 / env.run.rate_hz;
    println!("recorded: {} ticks, {simulated:.1} s", ticks.len());
    for system in ["proactive.ron", "reactive.ron"] {
        let env = load(system, &mut registry);
        let mut factors = Vec::new();
        for _ in 0..5 {
            let (h, r) = replay_drivers(ticks.clone());
            let mut replayed = Run::build_given(
                &env,
                &registry,
                Box::new(h),
                Box::new(r),
                ("replay".into(), "replay".into()),
            )
            .unwrap();
            let run = replayed.lockstep().expect("both sites");
            let begin = Instant::now();
            let mut n = 0usize;
            while !run.finished() {
                std::hint::black_box(run.step().unwrap());
                n += 1;
            }
            let wall = begin.elapsed().as_secs_f64();
            assert_eq!(n, ticks.len());
            factors.push(simulated / wall);
        }
        factors.sort_by(f64::total_cmp);
        println!(
            "replay through {system}: real-time factor median {:.0}x (min {:.0}x, max {:.0}x), {:.2} µs per tick",
            factors[2],
            factors[0],
            factors[4],
            1e6 / (factors[2] * env.run.rate_hz)
        );
    }
}
