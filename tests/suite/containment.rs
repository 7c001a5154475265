//! Containment of a compiled-in plugin's panic, checked at the driver
//! boundary: after the panic the master's driver receives zero force, the
//! robot's driver a hold command at its last measured position, the run's
//! error names the plugin, and later steps stay stopped. (The shared-object
//! case, where the panic must be caught inside the library, is in
//! `shared_object.rs`.)

use mmt_framework::plugin::{
    Detection, Detector, DetectorArgs, DetectorInput, Fault, HapticDriver, MasterState,
    RobotCommand, RobotDriver, RobotState, Site,
};
use mmt_framework::registry::{Configure, DetectorFamily};
use mmt_framework::runtime::{build_with, StopCause};
use mmt_framework::signals::Wrench;
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// Config of [`PanicsOnTick`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
struct PanicsOnTickConfig {
    /// The observation that panics.
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::positive")]
    tick: f64,
}

impl Default for PanicsOnTickConfig {
    fn default() -> Self {
        PanicsOnTickConfig { tick: 100.0 }
    }
}

/// A local detector that detects nothing and panics on its `tick`th call.
struct PanicsOnTick {
    at: u64,
    calls: u64,
}

impl Configure<DetectorFamily> for PanicsOnTick {
    type Config = PanicsOnTickConfig;
    fn configure(c: PanicsOnTickConfig, _: &DetectorArgs) -> Result<Self, String> {
        // Two ways of failing to build, for the registry's typed errors.
        if c.tick > 1e9 {
            return Err(format!("tick {} never comes", c.tick));
        }
        if c.tick == 7.0 {
            panic!("seven is unlucky");
        }
        Ok(PanicsOnTick {
            at: c.tick as u64,
            calls: 0,
        })
    }
}

impl Detector for PanicsOnTick {
    fn site(&self) -> Site {
        Site::Local
    }
    fn observe(&mut self, _: &DetectorInput<'_>) -> Option<Detection> {
        self.calls += 1;
        if self.calls == self.at {
            panic!("deliberate panic on observation {}", self.calls);
        }
        None
    }
}

mmt_framework::register_plugin!(
    DetectorFamily,
    "panics_on_tick",
    PanicsOnTick,
    "test detector that panics on a given tick"
);

#[test]
fn a_plugin_that_cannot_be_built_says_why_by_the_kind_of_failure() {
    use mmt_framework::registry::PluginError;
    let registry = mmt_all::registry().unwrap();
    let args = DetectorArgs {
        rate_hz: 1000.0,
        free_submodel: 0,
    };
    let build = |kind: &str, params: &str| {
        registry
            .build::<DetectorFamily>(kind, params, &args)
            .err()
            .expect("not built")
    };
    assert_eq!(
        build("no_such_detector", "()"),
        PluginError::UnknownKind {
            family: "detector",
            kind: "no_such_detector".into()
        }
    );
    assert!(matches!(
        build("panics_on_tick", "(tick: \"x\")"),
        PluginError::Params(_)
    ));
    let refused = build("panics_on_tick", "(tick: 2e9)");
    assert_eq!(
        refused,
        PluginError::Refused("tick 2000000000 never comes".into())
    );
    let panicked = build("panics_on_tick", "(tick: 7.0)");
    assert_eq!(
        panicked,
        PluginError::Panicked {
            doing: "while being built",
            message: "seven is unlucky".into()
        }
    );
    // The message reads as before the errors were typed.
    assert_eq!(
        panicked.to_string(),
        "it panicked while being built: seven is unlucky"
    );
    assert!(registry
        .build::<DetectorFamily>("panics_on_tick", "(tick: 3.0)", &args)
        .is_ok());
}

/// What reached the drivers, in order.
#[derive(Default)]
struct Seen {
    forces: Vec<Wrench>,
    commands: Vec<RobotCommand>,
    positions: Vec<mmt_framework::signals::Vec3>,
}

struct Haptic(Box<dyn HapticDriver>, Arc<Mutex<Seen>>);

impl HapticDriver for Haptic {
    fn limits(&self) -> mmt_framework::plugin::DeviceLimits {
        self.0.limits()
    }
    fn exchange(&mut self, f: &Wrench) -> Result<MasterState, Fault> {
        self.1.lock().unwrap().forces.push(*f);
        self.0.exchange(f)
    }
    fn scripted(&self) -> Option<&dyn mmt_framework::plugin::ScriptedOperator> {
        self.0.scripted()
    }
}

struct Robot(Box<dyn RobotDriver>, Arc<Mutex<Seen>>);

impl RobotDriver for Robot {
    fn exchange(&mut self, c: &RobotCommand) -> Result<RobotState, Fault> {
        let state = self.0.exchange(c)?;
        let mut seen = self.1.lock().unwrap();
        seen.commands.push(*c);
        seen.positions.push(state.position);
        Ok(state)
    }
    fn simulated(&self) -> Option<&dyn mmt_framework::plugin::SimulatedRobot> {
        self.0.simulated()
    }
}

/// The proactive system on the touch-table scenario with `detectors`,
/// written to a file of its own.
fn proactive_with_detectors(name: &str, detectors: &str) -> std::path::PathBuf {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("containment");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(
        &path,
        format!(
            r#"Environment(
    include: [
        "{root}/environments/thesis/lab.ron",
        "{root}/environments/scenarios/touch_table.ron",
        "{root}/environments/rigs/sim.ron",
        "{root}/environments/systems/proactive.ron",
    ],
    system: (
        submodels: [
            (id: "free", kind: "inertial"),
            (id: "table", kind: "planar_friction"),
            (id: "cavity", kind: "cavity_friction"),
        ],
        estimator: (kind: "rls"),
        gating: Detected,
        detectors: [{detectors}],
        policy: (kind: "model_manager"),
    ),
)
"#
        ),
    )
    .unwrap();
    path
}

#[test]
fn a_compiled_in_plugin_panicking_on_its_100th_tick_leaves_the_rig_safe() {
    let path = proactive_with_detectors(
        "panicking_detector.ron",
        r#"(kind: "local_transition"), (kind: "panics_on_tick"), (kind: "remote_transition")"#,
    );
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let seen = Arc::new(Mutex::new(Seen::default()));
    let (h, r) = (seen.clone(), seen.clone());
    let mut run = build_with(
        &env,
        &registry,
        &mut |inner| Box::new(Haptic(inner, h.clone())),
        &mut |inner| Box::new(Robot(inner, r.clone())),
    )
    .unwrap();
    let mut ok = 0;
    let stop = loop {
        match run.step() {
            Ok(_) => ok += 1,
            Err(stop) => break stop,
        }
        assert!(ok < 1000, "the detector never panicked");
    };
    assert_eq!(ok, 99);
    assert_eq!(stop.tick, 100);
    assert!((stop.t - 0.099).abs() < 1e-12);
    assert_eq!(
        stop.plugin,
        "detector `panics_on_tick` (built-in crate `mmt`)"
    );
    assert_eq!(
        stop.cause,
        StopCause::Panicked("deliberate panic on observation 100".into())
    );
    assert!(
        stop.record.is_some(),
        "the failing tick is kept for the log"
    );
    let text = stop.to_string();
    assert!(
        text.starts_with(
            "detector `panics_on_tick` (built-in crate `mmt`) panicked in tick 100 (t = 0.099 s): deliberate panic on observation 100\nsafe state: zero force on the master; robot holding at ("
        ),
        "{text}"
    );

    let seen = seen.lock().unwrap();
    // 100 ticks, then the safe-state exchange on each side.
    assert_eq!(seen.forces.len(), 101);
    assert_eq!(seen.commands.len(), 101);
    assert_eq!(*seen.forces.last().unwrap(), Wrench::ZERO);
    let hold = seen.commands.last().unwrap();
    assert!(hold.hold);
    assert_eq!(hold.target, seen.positions[99], "holds where it last was");
    assert_eq!(stop.robot_held, Some(*seen.positions.last().unwrap()));
    assert!(seen.commands[..100].iter().all(|c| !c.hold));
    drop(seen);

    // Stopped for good: no more exchanges, the same error.
    assert!(run.finished());
    assert_eq!(run.step().unwrap_err(), stop);
    assert_eq!(h.lock().unwrap().forces.len(), 101);
}

#[test]
fn a_driver_fault_also_ends_in_the_safe_state_naming_the_driver() {
    struct Failing(Box<dyn RobotDriver>, u32);
    impl RobotDriver for Failing {
        fn exchange(&mut self, c: &RobotCommand) -> Result<RobotState, Fault> {
            self.1 += 1;
            if self.1 == 10 {
                return Err(Fault::device("lost the robot"));
            }
            self.0.exchange(c)
        }
    }
    let mut registry = mmt_all::registry().unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/environments/short_proactive.ron");
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    let mut run = build_with(&env, &registry, &mut |h| h, &mut |r| {
        Box::new(Failing(r, 0))
    })
    .unwrap();
    let stop = (0..20).find_map(|_| run.step().err()).unwrap();
    assert_eq!(stop.tick, 10);
    assert_eq!(
        stop.cause,
        StopCause::Fault(Fault::device("lost the robot"))
    );
    assert_eq!(
        stop.plugin,
        "robot driver `sim_franka` (built-in crate `mmt-sim`)"
    );
    assert!(stop.master_zeroed);
    // The hold command went to the (wrapped) driver, which took it.
    assert!(stop.robot_held.is_some());
}

/// Set when a [`PanickingHaptic`] is dropped.
static HAPTIC_RELEASED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// A haptic driver that panics in its 10th exchange and records its drop
/// (a hardware driver zeroes and closes its device there).
struct PanickingHaptic {
    calls: u32,
}

impl Configure<mmt_framework::registry::HapticFamily> for PanickingHaptic {
    type Config = PanicsOnTickConfig;
    fn configure(
        _: PanicsOnTickConfig,
        _: &mmt_framework::plugin::HapticArgs,
    ) -> Result<Self, String> {
        Ok(PanickingHaptic { calls: 0 })
    }
}

impl HapticDriver for PanickingHaptic {
    fn limits(&self) -> mmt_framework::plugin::DeviceLimits {
        mmt_framework::plugin::DeviceLimits::OMEGA6
    }
    fn exchange(&mut self, _: &Wrench) -> Result<MasterState, Fault> {
        self.calls += 1;
        assert!(self.calls < 10, "the device driver lost its mind");
        Ok(MasterState::default())
    }
}

impl Drop for PanickingHaptic {
    fn drop(&mut self) {
        HAPTIC_RELEASED.store(true, std::sync::atomic::Ordering::SeqCst);
    }
}

mmt_framework::register_plugin!(
    HapticFamily,
    "panicking_haptic",
    PanickingHaptic,
    "test haptic driver that panics in its 10th exchange"
);

#[test]
fn a_haptic_driver_that_panics_is_released_at_once() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("containment");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("panicking_haptic.ron");
    std::fs::write(
        &path,
        format!(
            r#"Environment(
    include: [
        "{root}/environments/thesis/lab.ron",
        "{root}/environments/scenarios/touch_table.ron",
        "{root}/environments/systems/proactive.ron",
    ],
    rig: (haptic: (kind: "panicking_haptic"), robot: (kind: "sim_franka")),
    link: (kind: "delay"),
)
"#
        ),
    )
    .unwrap();
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let mut run = mmt_framework::runtime::build(&env, &registry).unwrap();
    let stop = (0..20).find_map(|_| run.step().err()).unwrap();
    assert_eq!(stop.tick, 10);
    assert!(
        stop.plugin.starts_with("haptic driver `panicking_haptic`"),
        "{}",
        stop.plugin
    );
    assert!(
        matches!(&stop.cause, StopCause::Panicked(m) if m == "the device driver lost its mind")
    );
    // Its device was released when it panicked, not when the run is dropped.
    assert!(HAPTIC_RELEASED.load(std::sync::atomic::Ordering::SeqCst));
    assert!(
        !stop.master_zeroed,
        "the driver is gone; its drop zeroed the device"
    );
    assert!(stop.robot_held.is_some());
    drop(run);
}

#[test]
fn with_each_site_on_its_own_thread_a_panic_still_ends_in_the_safe_state() {
    let path = proactive_with_detectors(
        "panicking_detector_threaded.ron",
        r#"(kind: "local_transition"), (kind: "panics_on_tick", params: (tick: 300.0)), (kind: "remote_transition")"#,
    );
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let seen = Arc::new(Mutex::new(Seen::default()));
    let (h, r) = (seen.clone(), seen.clone());
    let run = build_with(
        &env,
        &registry,
        &mut |inner| Box::new(Haptic(inner, h.clone())),
        &mut |inner| Box::new(Robot(inner, r.clone())),
    )
    .unwrap();
    let options = mmt_framework::runtime::RealTimeOptions {
        rate_hz: 1000.0,
        max_seconds: 5.0,
        sched_fifo: None,
        lock_memory: false,
    };
    let mut records = 0;
    let done = mmt_framework::runtime::run_threaded(run, &options, |_| records += 1);
    let stop = done.stop.expect("the detector panicked");
    assert_eq!(stop.tick, 300);
    assert_eq!(
        stop.plugin,
        "detector `panics_on_tick` (built-in crate `mmt`)"
    );
    assert!(stop.master_zeroed);
    assert!(
        stop.robot_held.is_some(),
        "the remote thread held the robot"
    );
    assert!(records >= 290, "{records}");
    let seen = seen.lock().unwrap();
    assert_eq!(*seen.forces.last().unwrap(), Wrench::ZERO);
    assert!(seen.commands.last().unwrap().hold);
    assert_eq!(done.deadlines.len(), 2);
    assert_eq!(done.deadlines[0].site, "local");
    assert_eq!(done.deadlines[0].ticks, 300);
}

#[test]
fn the_virtual_loop_hands_over_the_failing_ticks_record_then_stops() {
    let path = proactive_with_detectors(
        "panicking_detector_virtual.ron",
        r#"(kind: "local_transition"), (kind: "panics_on_tick"), (kind: "remote_transition")"#,
    );
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&path, &mut registry)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let mut run = mmt_framework::runtime::build(&env, &registry).unwrap();
    let mut records = Vec::new();
    let stop = run
        .run_virtual(1000, |r| {
            records.push(r);
            true
        })
        .expect("the detector panics on its 100th tick");
    assert_eq!(stop.tick, 100);
    // 99 good ticks and the failing one, as `mmt run`, `sweep` and the
    // testkit all log it.
    assert_eq!(records.len(), 100);
    assert_eq!(Some(records[99]), stop.record);
    // A sink that refuses ends the loop there, with no stop.
    let mut run = mmt_framework::runtime::build(&env, &registry).unwrap();
    let mut n = 0;
    assert!(run
        .run_virtual(1000, |_| {
            n += 1;
            n < 10
        })
        .is_none());
    assert_eq!(n, 10);
}
