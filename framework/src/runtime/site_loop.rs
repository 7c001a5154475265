//! The site loop: the one loop every executor runs (design §3). What varies
//! between executors is how the loop is paced ([`Pacing`]: virtual time,
//! the wall clock, the robot driver's clock) and how the sites meet (one
//! process in lockstep, two threads, two processes): each arrangement is a
//! [`Stepper`], the part of the run one loop advances. The loop owns the
//! order of a tick (end checks, wait, step, deadline meter, panic poll,
//! delivery or stop); the stepper owns what a tick, a record and a safe action
//! are for it.

use super::ends::Cause;
use super::realtime::{wait_until, DeadlineMeter};
use super::safe_stop::{Culprit, StopCause};
use super::start_line::StartLine;
use crate::plugin::Fault;
use std::time::Instant;

/// What paces a loop's ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Pacing {
    /// As fast as the CPU allows (simulated rigs, replay, sweeps).
    Virtual,
    /// The wall clock at the run's rate: each tick waits for its slot.
    Wall,
    /// The robot driver's clock: its exchange blocks until the robot's next
    /// state, so the tick does not wait for a slot of its own.
    Robot,
}

impl Pacing {
    /// A real-time loop's pacing: the robot driver's clock when it has one.
    pub fn of(robot_paces: bool) -> Self {
        if robot_paces {
            Pacing::Robot
        } else {
            Pacing::Wall
        }
    }
}

/// The part of a run one site loop advances: both sites in lockstep, or
/// one site with its end of the link.
pub(crate) trait Stepper {
    /// What one step produces.
    type Tick;
    /// The time the sites are stepped at, s, given the wall time since the
    /// loop began: the wall time itself, or the virtual time of a lockstep
    /// run (so that a run is the same sequence at any pace).
    fn time(&self, wall: f64) -> f64 {
        wall
    }
    /// Checked before each tick: false ends the loop in order (the scenario
    /// is over, the peer finished, another thread is stopping; a side that
    /// must act on the last two does so here).
    fn proceed(&mut self) -> bool;
    /// The loop ended without a fault (also after `max_ticks`), at `now`.
    fn finish(&mut self, _now: f64) {}
    /// One tick at `now`.
    fn step(&mut self, now: f64) -> Result<Self::Tick, (Culprit, Fault)>;
    /// Before the first tick: the side's drivers' `activate`, the first
    /// fault with its driver.
    fn activate(&mut self) -> Result<(), (Culprit, Fault)> {
        Ok(())
    }
    /// After the last tick, however the loop ended: the side's drivers'
    /// `deactivate`, every one of them called; the first fault with its
    /// driver.
    fn deactivate(&mut self) -> Option<(Culprit, Fault)> {
        None
    }
    /// The first panic caught in the side's plugins or its link end.
    fn panic(&self) -> Option<(Culprit, &str)>;
    /// A tick that went well; false ends the loop (a sink that has enough).
    fn deliver(&mut self, now: f64, tick: Self::Tick) -> bool;
    /// A tick that failed: the side explains `cause` (its tick number in
    /// this loop, time, culprit and cause are filled in), takes its safe
    /// action and keeps the stop. `tick` is what the step produced, if it
    /// returned before the panic was caught.
    fn stop(&mut self, cause: Cause, tick: Option<Self::Tick>);
}

/// How a tick ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Concluded {
    /// Delivered; the loop goes on.
    Go,
    /// Delivered, and the side has enough: the loop ends in order.
    Enough,
    /// The side stopped in its safe state.
    Stopped,
}

/// Concludes tick `number` at `now` from its step's outcome: delivers it,
/// or stops the side.
pub(crate) fn conclude<S: Stepper>(
    side: &mut S,
    number: u64,
    now: f64,
    outcome: Result<S::Tick, (Culprit, Fault)>,
) -> Concluded {
    // A panic is the root cause of whatever fault it left behind.
    // The message is copied only when there is one: the tick path stays
    // free of allocation.
    let panic = side.panic().map(|(c, message)| (c, message.to_string()));
    let (culprit, cause, tick) = match (panic, outcome) {
        (None, Ok(tick)) => {
            let enough = !side.deliver(now, tick);
            return if enough {
                Concluded::Enough
            } else {
                Concluded::Go
            };
        }
        (Some((c, message)), outcome) => (c, StopCause::Panicked(message), outcome.ok()),
        (None, Err((c, fault))) => (c, StopCause::of(c, fault), None),
    };
    let cause = Cause {
        tick: number,
        t: now,
        culprit,
        cause,
        detail: None,
        record: None,
        ended: false,
    };
    side.stop(cause, tick);
    Concluded::Stopped
}

/// Runs `side` until it declines to proceed, fails, or `max_ticks` ticks
/// have run, between its drivers' activation and deactivation (design §3).
/// Wall time is measured from the `line`'s start, crossed once the drivers
/// are activated (by every thread of the run, so that their link time
/// stamps agree); each tick's slot is `start + k / rate` on the `meter`,
/// which a real-time loop has and a virtual one does not. A driver that
/// fails to activate stops the side before any tick; one whose deactivation
/// fails after a loop that ended in order (a robot that ended in a reflex)
/// stops it then, named as the culprit. Returns the ticks run.
pub(crate) fn run<S: Stepper>(
    side: &mut S,
    pacing: Pacing,
    line: &StartLine,
    max_ticks: u64,
    meter: Option<&mut DeadlineMeter>,
) -> u64 {
    let activated = side.activate();
    let start = line.cross();
    let stop_now = |side: &mut S, tick: u64, (culprit, fault): (Culprit, Fault), ended: bool| {
        let now = side.time(start.elapsed().as_secs_f64());
        let cause = Cause::new(tick, now, culprit, StopCause::of(culprit, fault));
        side.stop(Cause { ended, ..cause }, None);
    };
    if let Err(failed) = activated {
        stop_now(side, 0, failed, false);
        let _ = side.deactivate();
        return 0;
    }
    let (k, stopped) = ticks(side, pacing, start, max_ticks, meter);
    if let (Some(failed), false) = (side.deactivate(), stopped) {
        stop_now(side, k, failed, true);
    }
    k
}

/// The ticks of [`run`]: how many ran, and whether the side stopped.
fn ticks<S: Stepper>(
    side: &mut S,
    pacing: Pacing,
    start: Instant,
    max_ticks: u64,
    mut meter: Option<&mut DeadlineMeter>,
) -> (u64, bool) {
    let mut k = 0u64;
    loop {
        if !side.proceed() || k >= max_ticks {
            let now = side.time(start.elapsed().as_secs_f64());
            side.finish(now);
            return (k, false);
        }
        let slot = meter.as_ref().map(|m| m.slot(start, k));
        if let (Pacing::Wall, Some(slot)) = (pacing, slot) {
            wait_until(slot);
        }
        let began = Instant::now();
        let now = side.time((began - start).as_secs_f64());
        let outcome = side.step(now);
        if let (Some(m), Some(slot)) = (meter.as_deref_mut(), slot) {
            m.record(slot, began, Instant::now());
        }
        k += 1;
        match conclude(side, k, now, outcome) {
            Concluded::Go => {}
            Concluded::Enough => {
                side.finish(now);
                return (k, false);
            }
            Concluded::Stopped => return (k, true),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plugin::FaultKind;

    /// A side that steps `ok` ticks, then fails its step (or panics after
    /// one, with `panic_after_step`), and logs what the loop asked of it.
    #[derive(Default)]
    struct Script {
        ok: u64,
        steps: u64,
        panic_after_step: bool,
        enough_after: Option<u64>,
        ends_after: Option<u64>,
        log: Vec<String>,
        /// Its drivers' activation and deactivation, as the loop called them.
        lifecycle: Vec<&'static str>,
        activation_fails: bool,
        deactivation_fails: bool,
    }

    impl Stepper for Script {
        type Tick = u64;
        fn activate(&mut self) -> Result<(), (Culprit, Fault)> {
            self.lifecycle.push("activate");
            match self.activation_fails {
                true => Err((Culprit::Haptic, Fault::device("no device"))),
                false => Ok(()),
            }
        }
        fn deactivate(&mut self) -> Option<(Culprit, Fault)> {
            self.lifecycle.push("deactivate");
            self.deactivation_fails
                .then(|| (Culprit::Robot, Fault::device("reflex")))
        }
        fn proceed(&mut self) -> bool {
            self.ends_after.is_none_or(|n| self.steps < n)
        }
        fn finish(&mut self, _now: f64) {
            self.log.push(format!("finish after {}", self.steps));
        }
        fn step(&mut self, _now: f64) -> Result<u64, (Culprit, Fault)> {
            self.steps += 1;
            if self.steps > self.ok && !self.panic_after_step {
                return Err((
                    Culprit::Robot,
                    Fault::new(FaultKind::Device, "the robot refused"),
                ));
            }
            Ok(self.steps)
        }
        fn panic(&self) -> Option<(Culprit, &str)> {
            (self.panic_after_step && self.steps > self.ok).then_some((Culprit::Policy, "boom"))
        }
        fn deliver(&mut self, _now: f64, tick: u64) -> bool {
            self.log.push(format!("deliver {tick}"));
            self.enough_after.is_none_or(|n| tick < n)
        }
        fn stop(&mut self, cause: Cause, tick: Option<u64>) {
            let ended = if cause.ended {
                " after deactivation"
            } else {
                ""
            };
            self.log.push(format!(
                "stop at {}: {:?} {:?} with {:?}{ended}",
                cause.tick, cause.culprit, cause.cause, tick
            ));
        }
    }

    fn run_virtual(side: &mut Script, max_ticks: u64) -> u64 {
        run(side, Pacing::Virtual, &StartLine::alone(), max_ticks, None)
    }

    #[test]
    fn a_failing_step_stops_the_side_with_its_number_and_no_finish() {
        let mut side = Script {
            ok: 2,
            ..Default::default()
        };
        assert_eq!(run_virtual(&mut side, 10), 3);
        assert_eq!(side.log[..2], ["deliver 1", "deliver 2"]);
        assert!(
            side.log[2].starts_with("stop at 3: Robot"),
            "{:?}",
            side.log
        );
        assert!(side.log[2].ends_with("with None"), "{:?}", side.log);
        assert_eq!(side.log.len(), 3);
    }

    #[test]
    fn a_panic_caught_after_a_step_is_the_cause_and_keeps_the_ticks_product() {
        let mut side = Script {
            ok: 1,
            panic_after_step: true,
            ..Default::default()
        };
        run_virtual(&mut side, 10);
        assert_eq!(side.log.len(), 2, "{:?}", side.log);
        assert!(
            side.log[1].starts_with("stop at 2: Policy"),
            "{:?}",
            side.log
        );
        assert!(side.log[1].contains("boom"), "{:?}", side.log);
        assert!(side.log[1].ends_with("with Some(2)"), "{:?}", side.log);
    }

    #[test]
    fn the_loop_ends_in_order_at_its_limit_when_the_side_declines_or_has_enough() {
        let mut limit = Script {
            ok: u64::MAX,
            ..Default::default()
        };
        assert_eq!(run_virtual(&mut limit, 4), 4);
        assert_eq!(limit.log.last().unwrap(), "finish after 4");

        let mut declines = Script {
            ok: u64::MAX,
            ends_after: Some(2),
            ..Default::default()
        };
        assert_eq!(run_virtual(&mut declines, 10), 2);
        assert_eq!(declines.log, ["deliver 1", "deliver 2", "finish after 2"]);

        let mut enough = Script {
            ok: u64::MAX,
            enough_after: Some(3),
            ..Default::default()
        };
        assert_eq!(run_virtual(&mut enough, 10), 3);
        assert_eq!(enough.log.last().unwrap(), "finish after 3");
    }

    #[test]
    fn a_wall_paced_loop_waits_for_each_slot_and_meters_every_tick() {
        let mut side = Script {
            ok: u64::MAX,
            ..Default::default()
        };
        let mut meter = DeadlineMeter::new("test", 1000.0, vec![], false);
        let line = StartLine::alone();
        assert_eq!(
            run(&mut side, Pacing::Wall, &line, 20, Some(&mut meter)),
            20
        );
        // Tick 20's slot begins 19 ms after the start.
        let start = line.crossed().unwrap();
        assert!(start.elapsed() >= std::time::Duration::from_millis(19));
        assert_eq!(meter.finish().ticks, 20);
    }

    #[test]
    fn the_drivers_are_activated_before_the_first_tick_and_deactivated_however_the_loop_ends() {
        let ends = [
            (
                "in order",
                Script {
                    ok: u64::MAX,
                    ends_after: Some(3),
                    ..Default::default()
                },
                10,
            ),
            (
                "at the tick limit",
                Script {
                    ok: u64::MAX,
                    ..Default::default()
                },
                4,
            ),
            (
                "enough",
                Script {
                    ok: u64::MAX,
                    enough_after: Some(2),
                    ..Default::default()
                },
                10,
            ),
            (
                "a fault",
                Script {
                    ok: 2,
                    ..Default::default()
                },
                10,
            ),
            (
                "a panic",
                Script {
                    ok: 1,
                    panic_after_step: true,
                    ..Default::default()
                },
                10,
            ),
        ];
        for (how, mut side, max) in ends {
            run_virtual(&mut side, max);
            assert_eq!(side.lifecycle, ["activate", "deactivate"], "{how}");
            assert!(
                side.log.iter().all(|l| !l.contains("deactivation")),
                "{how}: {:?}",
                side.log
            );
        }
    }

    #[test]
    fn a_driver_that_cannot_activate_stops_the_side_before_any_tick() {
        let mut side = Script {
            ok: u64::MAX,
            activation_fails: true,
            ..Default::default()
        };
        assert_eq!(run_virtual(&mut side, 10), 0);
        assert_eq!(side.steps, 0);
        assert_eq!(side.lifecycle, ["activate", "deactivate"]);
        assert_eq!(side.log.len(), 1, "{:?}", side.log);
        assert!(
            side.log[0].starts_with("stop at 0: Haptic"),
            "{:?}",
            side.log
        );
        assert!(!side.log[0].contains("deactivation"), "{:?}", side.log);
    }

    #[test]
    fn a_deactivation_fault_after_an_orderly_end_is_the_stop_and_never_replaces_one() {
        // In order: the robot's end state (a reflex) is how the run ended.
        let mut side = Script {
            ok: u64::MAX,
            ends_after: Some(3),
            deactivation_fails: true,
            ..Default::default()
        };
        assert_eq!(run_virtual(&mut side, 10), 3);
        assert_eq!(side.log[3], "finish after 3");
        assert_eq!(side.log.len(), 5, "{:?}", side.log);
        assert!(
            side.log[4].starts_with("stop at 3: Robot")
                && side.log[4].ends_with("after deactivation"),
            "{:?}",
            side.log
        );
        // After a stop, the first cause stays the stop.
        let mut stopped = Script {
            ok: 2,
            deactivation_fails: true,
            ..Default::default()
        };
        run_virtual(&mut stopped, 10);
        assert_eq!(stopped.log.len(), 3, "{:?}", stopped.log);
        assert!(
            stopped.log[2].starts_with("stop at 3: Robot Fault"),
            "{:?}",
            stopped.log
        );
        assert!(
            !stopped.log[2].contains("deactivation"),
            "{:?}",
            stopped.log
        );
    }
}
