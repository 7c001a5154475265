//! The per-tick pieces built so far (submodel regression and rendering,
//! estimator update, REE window, acceleration estimate) allocate nothing
//! once configured. A counting global allocator proves it.

use mmt_framework::estimation::AccelerationEstimator;
use mmt_framework::geometry::{Geometry, Placement, Plane};
use mmt_framework::metrics::ReeWindow;
use mmt_framework::plugin::{
    Estimator, EstimatorArgs, Regression, Submodel, SubmodelArgs, MAX_CHANNELS,
};
use mmt_framework::registry::{EstimatorFamily, SubmodelFamily};
use mmt_framework::signals::{MasterMotion, RemoteSample, Vec2, Vec3, Wrench};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread, so that tests running in parallel do not count each other.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = COUNTING.try_with(|c| {
        if c.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: delegates to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Counts the allocations `f` makes on this thread.
fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|n| n.get());
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|n| n.get()) - before
}

#[test]
fn the_counter_sees_an_allocation() {
    let n = allocations_in(|| {
        std::hint::black_box(vec![1u8; 64]);
    });
    assert!(n >= 1);
}

/// A submodel and one estimator per channel and estimator kind.
type SubmodelWithEstimators = (Box<dyn Submodel>, Vec<Box<dyn Estimator>>);

#[test]
fn configured_tick_pieces_do_not_allocate() {
    let registry = mmt_all::registry().unwrap();
    let sub_args = SubmodelArgs::default();
    let plane = Plane::horizontal(Vec3::new(0.5, 0.0, 0.04), Vec2::new(0.4, 0.3));
    let placement = Placement {
        geometry: Geometry::Plane(plane),
        anchor: plane.origin,
    };
    let mut pieces: Vec<SubmodelWithEstimators> = Vec::new();
    for kind in ["inertial", "planar_friction", "cavity_friction"] {
        let model = registry
            .build::<SubmodelFamily>(kind, "()", &sub_args)
            .unwrap()
            .into_inner()
            .unwrap();
        let args = EstimatorArgs {
            parameters: model.parameters().len(),
            rate_hz: 1000.0,
        };
        let estimators = (0..model.channels().len())
            .flat_map(|_| {
                ["rls", "rls_bounded"].map(|e| {
                    registry
                        .build::<EstimatorFamily>(e, "()", &args)
                        .unwrap()
                        .into_inner()
                        .unwrap()
                })
            })
            .collect();
        pieces.push((model, estimators));
    }
    let mut ree = ReeWindow::new(100);
    let mut accel = AccelerationEstimator::new(1.0, 1e-3);
    let mut rows = [Regression::default(); MAX_CHANNELS];
    let mut sink = 0.0;

    let n = allocations_in(|| {
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let v = Vec3::new(0.1 * (3.0 * t).sin(), 0.05, -0.02);
            let a = accel.update(&v);
            let sample = RemoteSample {
                t,
                position: Vec3::new(0.5, 0.0, 0.04),
                velocity: v,
                acceleration: a,
                wrench: Wrench {
                    force: Vec3::new(1.0, 0.5, -3.0),
                    torque: Vec3::zeros(),
                },
            };
            let motion = MasterMotion {
                position: sample.position,
                velocity: v,
                acceleration: a,
                ..Default::default()
            };
            for (model, estimators) in pieces.iter_mut() {
                let channels = model.channels().len();
                let n = model.parameters().len();
                model.regress(&sample, &placement, &mut rows[..channels]);
                for (i, e) in estimators.iter_mut().enumerate() {
                    let r = &rows[i / 2];
                    if let Some(ree_value) = ree.push(e.update(&r.phi[..n], r.y)) {
                        sink += ree_value;
                    }
                }
                let theta = estimators[0].theta();
                sink += model.render(&motion, &placement, theta).force.norm();
            }
        }
    });
    std::hint::black_box(sink);
    assert_eq!(n, 0, "the tick path allocated {n} times");
}

/// The robot driver with counting paused during its exchange: the simulated
/// rig's physics step belongs to the driver, outside the tick (design §9).
struct DriverBoundary(Box<dyn mmt_framework::plugin::RobotDriver>);

impl mmt_framework::plugin::RobotDriver for DriverBoundary {
    fn exchange(
        &mut self,
        command: &mmt_framework::plugin::RobotCommand,
    ) -> Result<mmt_framework::plugin::RobotState, mmt_framework::plugin::Fault> {
        let was = COUNTING.with(|c| c.replace(false));
        let out = self.0.exchange(command);
        COUNTING.with(|c| c.set(was));
        out
    }
    fn simulated(&self) -> Option<&dyn mmt_framework::plugin::SimulatedRobot> {
        self.0.simulated()
    }
}

#[test]
fn whole_ticks_of_both_thesis_systems_do_not_allocate_after_warm_up() {
    let mut registry = mmt_all::registry().unwrap();
    // The thesis systems render directly; the improved one through the proxy.
    for name in [
        "thesis/proactive.ron",
        "thesis/reactive.ron",
        "improved/proactive.ron",
        "improved/multiple-model.ron",
        "improved/multiple-model-map.ron",
        // Learning the map from touch: contacts, fits, merges, map updates.
        "improved/proactive-learned-map.ron",
        "improved/learned-map-corrects-table.ron",
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("environments")
            .join(name);
        let env = mmt_framework::config::load(&path, &mut registry).unwrap();
        let mut run = mmt_framework::runtime::build_with(&env, &registry, &mut |h| h, &mut |r| {
            Box::new(DriverBoundary(r))
        })
        .unwrap();
        for _ in 0..1000 {
            run.step().unwrap();
        }
        // The rest of the protocol: every zone, every switch, clutch and recall.
        let mut records = Vec::with_capacity(100_000);
        let n = allocations_in(|| {
            while !run.finished() && records.len() < records.capacity() {
                records.push(run.step().unwrap());
            }
        });
        assert!(records.len() > 60_000, "{name}: {} ticks", records.len());
        assert!(
            records.iter().filter(|r| r.switched).count() >= 4,
            "{name} must switch"
        );
        assert_eq!(n, 0, "{name}: {n} allocations in {} ticks", records.len());
    }
}

/// Allocations counted on one site thread, published at each driver
/// exchange (this thread's count is thread-local).
type Published = std::sync::Arc<std::sync::atomic::AtomicUsize>;

/// Turns counting on for its thread after `warm_up` exchanges, pauses it
/// during the inner exchange, and publishes the thread's count.
struct ThreadBoundary {
    calls: u64,
    warm_up: u64,
    base: usize,
    published: Published,
}

impl ThreadBoundary {
    fn new(warm_up: u64, published: Published) -> Self {
        ThreadBoundary {
            calls: 0,
            warm_up,
            base: 0,
            published,
        }
    }
    fn around<R>(&mut self, inner: impl FnOnce() -> R) -> R {
        self.calls += 1;
        if self.calls == self.warm_up {
            self.base = ALLOCATIONS.with(|n| n.get());
            COUNTING.with(|c| c.set(true));
        }
        let was = COUNTING.with(|c| c.replace(false));
        let out = inner();
        COUNTING.with(|c| c.set(was));
        if self.calls >= self.warm_up {
            let n = ALLOCATIONS.with(|n| n.get()) - self.base;
            self.published
                .store(n, std::sync::atomic::Ordering::Relaxed);
        }
        out
    }
}

struct CountedHaptic(Box<dyn mmt_framework::plugin::HapticDriver>, ThreadBoundary);

impl mmt_framework::plugin::HapticDriver for CountedHaptic {
    fn limits(&self) -> mmt_framework::plugin::DeviceLimits {
        self.0.limits()
    }
    fn exchange(
        &mut self,
        f: &Wrench,
    ) -> Result<mmt_framework::plugin::MasterState, mmt_framework::plugin::Fault> {
        let inner = &mut self.0;
        self.1.around(|| inner.exchange(f))
    }
    fn scripted(&self) -> Option<&dyn mmt_framework::plugin::ScriptedOperator> {
        self.0.scripted()
    }
}

struct CountedRobot(Box<dyn mmt_framework::plugin::RobotDriver>, ThreadBoundary);

impl mmt_framework::plugin::RobotDriver for CountedRobot {
    fn exchange(
        &mut self,
        command: &mmt_framework::plugin::RobotCommand,
    ) -> Result<mmt_framework::plugin::RobotState, mmt_framework::plugin::Fault> {
        let inner = &mut self.0;
        self.1.around(|| inner.exchange(command))
    }
    fn simulated(&self) -> Option<&dyn mmt_framework::plugin::SimulatedRobot> {
        self.0.simulated()
    }
}

#[test]
fn with_each_site_on_its_own_thread_ticks_do_not_allocate_after_warm_up() {
    let mut registry = mmt_all::registry().unwrap();
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("environments/thesis/proactive.ron");
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    let local: Published = Default::default();
    let remote: Published = Default::default();
    let (l, r) = (local.clone(), remote.clone());
    let run = mmt_framework::runtime::build_with(
        &env,
        &registry,
        &mut |h| Box::new(CountedHaptic(h, ThreadBoundary::new(500, l.clone()))),
        &mut |d| Box::new(CountedRobot(d, ThreadBoundary::new(500, r.clone()))),
    )
    .unwrap();
    let options = mmt_framework::runtime::RealTimeOptions {
        rate_hz: 1000.0,
        max_seconds: 3.0,
        sched_fifo: None,
        lock_memory: false,
    };
    let mut records = 0u64;
    let done = mmt_framework::runtime::run_threaded(run, &options, |_| records += 1);
    COUNTING.with(|c| c.set(false));
    assert!(done.stop.is_none(), "{:?}", done.stop);
    assert!(records > 2_900, "{records}");
    let (l, r) = (
        local.load(std::sync::atomic::Ordering::Relaxed),
        remote.load(std::sync::atomic::Ordering::Relaxed),
    );
    assert_eq!(
        (l, r),
        (0, 0),
        "allocations after warm-up: local {l}, remote {r}"
    );
}
