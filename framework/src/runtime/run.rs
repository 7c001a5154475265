//! One way to build and execute a run (design §3): [`Run::build`] makes the
//! sites this process runs, [`Run::execute`] runs them on the clock asked
//! for, through the executor that arrangement needs, and returns one
//! [`Outcome`]. `mmt run` (both sites, or either one of a two-process
//! run), `mmt sweep`, `mmt replay`, the test kit and the benches go
//! through it (the benches step it tick by tick, [`Run::lockstep`]).

use super::{
    build, build_given, build_local_site, build_remote_site, build_with, run_local_site,
    run_remote_site, run_threaded, BothSites, BuildError, Deadlines, LocalEnd, RealTimeOptions,
    RemoteEnd, SafeStop,
};
use crate::config::Environment;
use crate::plugin::{HapticDriver, RobotDriver};
use crate::record::{LinkSummary, TickRecord};
use crate::registry::Registry;

/// Which sites of a run this process runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sites {
    /// Both, joined by the environment's link.
    Both,
    /// The local site (the operator's machine); the remote site is another
    /// process's.
    Local,
    /// The remote site (the robot's machine).
    Remote,
}

/// How a run is paced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Execution {
    /// As fast as the CPU allows, deterministically, at most `max_ticks`
    /// ticks. Only both sites in one process can run so; a run whose link
    /// runs on the wall clock, or of one site, runs in real time instead
    /// ([`Run::execution`]).
    Virtual {
        /// Most ticks to run.
        max_ticks: u64,
    },
    /// On the wall clock (or the robot driver's), each site on a thread of
    /// its own.
    RealTime(RealTimeOptions),
}

/// How a run ended.
#[derive(Debug, Default)]
pub struct Outcome {
    /// The safe stop, if the run ended in one. In virtual time the failing
    /// tick's record went to the sink; in real time it is the stop's
    /// `record`, for the caller to log.
    pub stop: Option<Box<SafeStop>>,
    /// Each real-time thread's deadline figures (none in virtual time).
    pub deadlines: Vec<Deadlines>,
    /// What this process's ends of the link counted and measured.
    pub link: LinkSummary,
    /// A remote site heard the local site finish.
    pub peer_finished: bool,
}

enum Built {
    Both(Box<BothSites>),
    Local(Box<LocalEnd>),
    Remote(Box<RemoteEnd>),
}

/// A run built for this process: both sites, or one of them.
pub struct Run {
    built: Built,
    rate_hz: f64,
}

impl Run {
    /// Builds `sites` of `env` with the environment's rig.
    pub fn build(env: &Environment, registry: &Registry, sites: Sites) -> Result<Run, BuildError> {
        let built = match sites {
            Sites::Both => Built::Both(Box::new(build(env, registry)?)),
            Sites::Local => Built::Local(Box::new(build_local_site(env, registry)?)),
            Sites::Remote => Built::Remote(Box::new(build_remote_site(env, registry)?)),
        };
        Ok(Run {
            built,
            rate_hz: env.run.rate_hz,
        })
    }

    /// Builds both sites of `env` with its rig, each driver passed through a
    /// wrapper (to time or instrument the driver boundary, as the tick
    /// bench does, or to inject faults).
    pub fn build_wrapped(
        env: &Environment,
        registry: &Registry,
        wrap_haptic: &mut dyn FnMut(Box<dyn HapticDriver>) -> Box<dyn HapticDriver>,
        wrap_robot: &mut dyn FnMut(Box<dyn RobotDriver>) -> Box<dyn RobotDriver>,
    ) -> Result<Run, BuildError> {
        let run = build_with(env, registry, wrap_haptic, wrap_robot)?;
        Ok(Run {
            built: Built::Both(Box::new(run)),
            rate_hz: env.run.rate_hz,
        })
    }

    /// Both sites in lockstep, to be stepped tick by tick
    /// ([`BothSites::step`], ended with [`BothSites::end`]) where a whole
    /// execution is not wanted: a bench timing each tick. None for a run
    /// of one site.
    pub fn lockstep(&mut self) -> Option<&mut BothSites> {
        match &mut self.built {
            Built::Both(run) => Some(run),
            Built::Local(_) | Built::Remote(_) => None,
        }
    }

    /// Builds both sites of `env` around drivers made elsewhere (a replay
    /// of a recording), named `names` (haptic, robot) in errors.
    pub fn build_given(
        env: &Environment,
        registry: &Registry,
        haptic: Box<dyn HapticDriver>,
        robot: Box<dyn RobotDriver>,
        names: (String, String),
    ) -> Result<Run, BuildError> {
        let run = build_given(env, registry, haptic, robot, names)?;
        Ok(Run {
            built: Built::Both(Box::new(run)),
            rate_hz: env.run.rate_hz,
        })
    }

    /// The execution `requested` (None: as fast as possible) becomes: real
    /// time with `fallback`'s options for a run of one site or whose link
    /// runs on the wall clock (virtual time would outrun it), unless
    /// `open_loop` (a replay, whose link is the environment's but whose
    /// drivers are a recording).
    pub fn execution(
        &self,
        requested: Option<RealTimeOptions>,
        max_ticks: u64,
        fallback: RealTimeOptions,
        open_loop: bool,
    ) -> Execution {
        let needs_wall_clock = match &self.built {
            Built::Both(run) => !open_loop && run.link_needs_wall_clock(),
            Built::Local(_) | Built::Remote(_) => true,
        };
        match requested {
            Some(options) => Execution::RealTime(options),
            None if needs_wall_clock => Execution::RealTime(fallback),
            None => Execution::Virtual { max_ticks },
        }
    }

    /// The run's rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// How long the scripted operator's session lasts, s, if this process
    /// runs the local site and the operator knows.
    pub fn session_length(&self) -> Option<f64> {
        match &self.built {
            Built::Both(run) => run.session_length(),
            Built::Local(site) => site.session_length(),
            Built::Remote(_) => None,
        }
    }

    /// Runs to the end of the session, the tick limit or a safe stop. Each
    /// record goes to `sink`: in virtual time a `false` ends the run; in
    /// real time it is called on the local site's thread and must not
    /// block (its answer is not asked). A remote site records nothing.
    pub fn execute(
        self,
        execution: Execution,
        sink: &mut dyn FnMut(TickRecord) -> bool,
    ) -> Outcome {
        match (self.built, execution) {
            (Built::Both(mut run), Execution::Virtual { max_ticks }) => {
                let stop = run.run_virtual(max_ticks as usize, &mut *sink);
                Outcome {
                    stop,
                    link: run.link_summary(),
                    ..Outcome::default()
                }
            }
            (Built::Both(run), Execution::RealTime(options)) => {
                let done = run_threaded(*run, &options, |r| {
                    sink(r);
                });
                Outcome {
                    stop: done.stop,
                    deadlines: done.deadlines,
                    link: done.link,
                    peer_finished: false,
                }
            }
            (Built::Local(mut site), execution) => {
                let options = real_time(execution, self.rate_hz);
                let done = run_local_site(&mut site, &options, |r| {
                    sink(r);
                });
                Outcome {
                    stop: done.stop,
                    deadlines: vec![done.deadlines],
                    link: site.link_summary("local"),
                    peer_finished: done.peer_finished,
                }
            }
            (Built::Remote(mut site), execution) => {
                let options = real_time(execution, self.rate_hz);
                let done = run_remote_site(&mut site, &options);
                Outcome {
                    stop: done.stop,
                    deadlines: vec![done.deadlines],
                    link: site.link_summary("remote"),
                    peer_finished: done.peer_finished,
                }
            }
        }
    }
}

/// A one-site run is always real time: virtual time becomes the wall clock
/// at the run's rate, for as many ticks.
fn real_time(execution: Execution, rate_hz: f64) -> RealTimeOptions {
    match execution {
        Execution::RealTime(options) => options,
        Execution::Virtual { max_ticks } => RealTimeOptions {
            rate_hz,
            max_seconds: max_ticks as f64 / rate_hz,
            sched_fifo: None,
            lock_memory: false,
        },
    }
}
