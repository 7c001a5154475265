//! The drivers' lifecycle as the host drives it: `activate`
//! once before the first exchange, `deactivate` once after the last, in
//! the lockstep and the threaded executors alike; a deactivation that
//! fails (a robot that ended in a reflex) is how a run that ended in order
//! ended, and an activation that fails stops the run before any tick.

use mmt_framework::plugin::{
    DeviceLimits, Fault, HapticDriver, MasterState, RobotCommand, RobotDriver, RobotState,
};
use mmt_framework::runtime::{build_with, run_threaded, BothSites, RealTimeOptions, StopCause};
use mmt_framework::signals::Wrench;
use std::sync::{Arc, Mutex};

/// What the wrapped drivers were asked, in order.
type Calls = Arc<Mutex<Vec<String>>>;

struct Haptic(Box<dyn HapticDriver>, Calls);

impl HapticDriver for Haptic {
    fn limits(&self) -> DeviceLimits {
        self.0.limits()
    }
    fn exchange(&mut self, force: &Wrench) -> Result<MasterState, Fault> {
        self.1.lock().unwrap().push("haptic exchange".into());
        self.0.exchange(force)
    }
    fn scripted(&self) -> Option<&dyn mmt_framework::plugin::ScriptedOperator> {
        self.0.scripted()
    }
    fn activate(&mut self) -> Result<(), Fault> {
        self.1.lock().unwrap().push("haptic activate".into());
        self.0.activate()
    }
    fn deactivate(&mut self) -> Result<(), Fault> {
        self.1.lock().unwrap().push("haptic deactivate".into());
        self.0.deactivate()
    }
}

/// The simulated robot, failing its activation or its deactivation on
/// request.
struct Robot {
    inner: Box<dyn RobotDriver>,
    calls: Calls,
    activation: Option<Fault>,
    deactivation: Option<Fault>,
}

impl RobotDriver for Robot {
    fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        self.calls.lock().unwrap().push("robot exchange".into());
        self.inner.exchange(command)
    }
    fn activate(&mut self) -> Result<(), Fault> {
        self.calls.lock().unwrap().push("robot activate".into());
        self.activation.map_or(Ok(()), Err)
    }
    fn deactivate(&mut self) -> Result<(), Fault> {
        self.calls.lock().unwrap().push("robot deactivate".into());
        self.deactivation.map_or(Ok(()), Err)
    }
}

fn reflex() -> Fault {
    Fault::device("the robot ended in an error").with_detail("cartesian_reflex")
}

/// The short proactive run with both drivers wrapped.
fn run(activation: Option<Fault>, deactivation: Option<Fault>) -> (BothSites, Calls) {
    let mut registry = mmt_all::registry().unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/environments/short_proactive.ron");
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    let calls = Calls::default();
    let (h, r) = (calls.clone(), calls.clone());
    let run = build_with(
        &env,
        &registry,
        &mut |inner| Box::new(Haptic(inner, h.clone())),
        &mut |inner| {
            Box::new(Robot {
                inner,
                calls: r.clone(),
                activation,
                deactivation,
            })
        },
    )
    .unwrap();
    (run, calls)
}

/// A whole lifecycle in lockstep: the robot first up, last down.
const IN_ORDER: [&str; 4] = [
    "robot activate",
    "haptic activate",
    "haptic deactivate",
    "robot deactivate",
];

/// The calls other than exchanges, in order.
fn lifecycle(calls: &Calls) -> Vec<String> {
    let calls = calls.lock().unwrap();
    calls
        .iter()
        .filter(|c| !c.ends_with("exchange"))
        .cloned()
        .collect()
}

#[test]
fn a_lockstep_run_activates_the_robot_then_the_master_and_deactivates_in_reverse() {
    let (mut run, calls) = run(None, None);
    let mut ticks = 0;
    assert!(run
        .run_virtual(300, |_| {
            ticks += 1;
            true
        })
        .is_none());
    assert_eq!(ticks, 300);
    assert_eq!(lifecycle(&calls), IN_ORDER);
    let calls = calls.lock().unwrap();
    assert_eq!(calls[0], "robot activate");
    assert_eq!(calls[1], "haptic activate");
    assert_eq!(
        calls[2], "haptic exchange",
        "the first exchange comes after both"
    );
    assert_eq!(calls[calls.len() - 1], "robot deactivate");
    assert_eq!(
        calls[calls.len() - 3],
        "robot exchange",
        "nothing exchanged after"
    );
}

#[test]
fn a_robot_that_ends_in_error_is_how_an_orderly_run_ended_named_after_it() {
    let (mut run, calls) = run(None, Some(reflex()));
    let stop = run
        .run_virtual(300, |_| true)
        .expect("the reflex is the run's stop");
    assert_eq!(stop.tick, 300, "named at the last tick");
    assert_eq!(
        stop.plugin,
        "robot driver `sim_franka` (built-in crate `mmt-sim`)"
    );
    assert_eq!(stop.cause, StopCause::Fault(reflex()));
    // The drivers were deactivated: no safe action called them again.
    assert!(stop.master_zeroed);
    assert_eq!(stop.robot_held, None);
    let text = stop.to_string();
    assert!(text.contains("the robot ended in an error"), "{text}");
    assert!(text.contains("cartesian_reflex"), "{text}");
    assert_eq!(lifecycle(&calls).len(), 4, "{:?}", lifecycle(&calls));
    assert!(calls.lock().unwrap().last().unwrap() == "robot deactivate");
    assert_eq!(run.stopped(), Some(&*stop));
}

#[test]
fn a_robot_that_cannot_activate_stops_the_run_before_any_exchange() {
    let refused = Fault::device("the robot did not reach its start");
    let (mut run, calls) = run(Some(refused), None);
    let stop = run.run_virtual(300, |_| true).expect("the run stops");
    assert_eq!(stop.tick, 0);
    assert_eq!(stop.cause, StopCause::Fault(refused));
    let calls = calls.lock().unwrap();
    assert_eq!(calls[0], "robot activate");
    assert!(
        !calls.iter().any(|c| c == "haptic activate"),
        "the master is not activated after the robot failed: {calls:?}"
    );
    assert!(calls.iter().any(|c| c == "robot deactivate"), "{calls:?}");
}

#[test]
fn stepping_activates_once_at_the_first_step_and_end_deactivates_once() {
    let (mut run, calls) = run(None, None);
    for _ in 0..5 {
        run.step().unwrap();
    }
    assert_eq!(lifecycle(&calls), ["robot activate", "haptic activate"]);
    assert!(run.end().is_none());
    assert!(run.end().is_none(), "deactivated once");
    assert_eq!(lifecycle(&calls), IN_ORDER);
}

#[test]
fn a_stepped_run_whose_robot_ends_in_a_reflex_ends_in_that_stop() {
    let (mut run, _calls) = run(None, Some(reflex()));
    for _ in 0..5 {
        run.step().unwrap();
    }
    let stop = run.end().expect("the reflex is the run's stop");
    assert!(stop.deactivating);
    assert_eq!(stop.tick, 5);
    let text = stop.to_string();
    assert!(
        text.contains("failed when deactivated after the last tick (5)"),
        "{text}"
    );
    assert!(text.contains("cartesian_reflex"), "{text}");
    assert!(text.contains("already deactivated"), "{text}");
    // The run keeps it: a later step says the same.
    assert_eq!(run.step().unwrap_err().tick, 5);
}

#[test]
fn the_threaded_executor_activates_and_deactivates_each_sites_driver() {
    let (run, calls) = run(None, Some(reflex()));
    let options = RealTimeOptions {
        rate_hz: 1000.0,
        max_seconds: 0.2,
        sched_fifo: None,
        lock_memory: false,
    };
    let done = run_threaded(run, &options, |_| {});
    let mut ends = lifecycle(&calls);
    ends.sort();
    assert_eq!(
        ends,
        [
            "haptic activate",
            "haptic deactivate",
            "robot activate",
            "robot deactivate"
        ]
    );
    let stop = done.stop.expect("the robot's end state is the run's stop");
    assert_eq!(stop.cause, StopCause::Fault(reflex()));
}
