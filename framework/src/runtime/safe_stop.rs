//! The safe state a run ends in when a plugin panics or a driver or link
//! faults: zero force on the master, the robot holding its last measured
//! position (design §3), and an error that names the plugin.

use crate::record::TickRecord;
use crate::signals::Vec3;
use std::fmt;

/// Which plugin of a run, by its place in the two sites.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Culprit {
    /// The haptic master's driver.
    Haptic,
    /// The robot's driver.
    Robot,
    /// The link between the sites.
    Link,
    /// The switching policy.
    Policy,
    /// The local model's copy of submodel `i`.
    LocalSubmodel(usize),
    /// The remote site's copy of submodel `i`.
    RemoteSubmodel(usize),
    /// The estimator of submodel `s`, channel `c`.
    Estimator(usize, usize),
    /// Local detector `i`.
    LocalDetector(usize),
    /// Remote detector `i`.
    RemoteDetector(usize),
    /// Not a plugin: the operator interrupted the run ([`super::interrupt`]).
    Interrupt,
}

/// Tags a plugin's panic message with the plugin.
pub(crate) fn first(culprit: Culprit, message: Option<&str>) -> Option<(Culprit, &str)> {
    message.map(|m| (culprit, m))
}

/// The first of `plugins` that panicked, tagged `culprit(its index)`.
pub(crate) fn first_of<'a, T: ?Sized + 'a>(
    plugins: impl IntoIterator<Item = &'a crate::registry::Contained<T>>,
    culprit: impl Fn(usize) -> Culprit,
) -> Option<(Culprit, &'a str)> {
    (plugins.into_iter().enumerate()).find_map(|(i, p)| first(culprit(i), p.panic()))
}

/// Human names of a run's plugins (family, id, kind and where it comes
/// from), each by its place in the run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Labels(pub Vec<(Culprit, String)>);

impl Labels {
    /// The name of `culprit`.
    pub fn name(&self, culprit: Culprit) -> String {
        match self.0.iter().find(|(c, _)| *c == culprit) {
            Some((_, name)) => name.clone(),
            None if culprit == Culprit::Interrupt => "the operator".into(),
            None => format!("{culprit:?}"),
        }
    }
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum StopCause {
    /// The plugin panicked; the panic's message.
    Panicked(String),
    /// The driver or link reported a fault.
    Fault(crate::plugin::Fault),
    /// The operator interrupted the run (Ctrl-C, SIGTERM).
    Interrupted,
}

impl StopCause {
    /// The cause of a tick that ended with `fault` from `culprit`.
    pub(crate) fn of(culprit: Culprit, fault: crate::plugin::Fault) -> Self {
        if culprit == Culprit::Interrupt {
            StopCause::Interrupted
        } else {
            StopCause::Fault(fault)
        }
    }
}

/// A run put in its safe state.
#[derive(Clone, Debug, PartialEq)]
pub struct SafeStop {
    /// The tick it happened on, counted from 1.
    pub tick: u64,
    /// Virtual time of that tick, s.
    pub t: f64,
    /// The plugin, named by [`Labels::name`].
    pub plugin: String,
    /// What happened.
    pub cause: StopCause,
    /// The driver's details of a fault (e.g. the vendor library's error text).
    pub detail: Option<String>,
    /// True if the master's driver took the zero force.
    pub master_zeroed: bool,
    /// The position the robot holds, world frame, m; None if its driver
    /// could not take the command (it is the one that failed).
    pub robot_held: Option<Vec3>,
    /// In a one-site run, the site the other process runs: its safe action
    /// is that process's to take, and is not reported here.
    pub elsewhere: Option<crate::plugin::Site>,
    /// The record of the tick the panic happened on (computed with the
    /// failed plugin's neutral answers), so that a log loses nothing.
    pub record: Option<TickRecord>,
    /// True if the fault came from a driver's deactivation, after the last
    /// tick of a run that had ended in order (a robot that ended in a reflex).
    pub deactivating: bool,
}

impl fmt::Display for SafeStop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.cause {
            StopCause::Panicked(_) => write!(f, "{} panicked in tick {}", self.plugin, self.tick)?,
            // Tick 0 is the drivers' activation, before the first tick.
            StopCause::Fault(what) if self.tick == 0 => {
                write!(f, "{} failed before the first tick: {what}", self.plugin)?
            }
            StopCause::Fault(what) if self.deactivating => write!(
                f,
                "{} failed when deactivated after the last tick ({}): {what}",
                self.plugin, self.tick
            )?,
            StopCause::Fault(what) => {
                write!(f, "{} failed in tick {}: {what}", self.plugin, self.tick)?
            }
            StopCause::Interrupted => write!(
                f,
                "interrupted by {} (Ctrl-C or SIGTERM) before tick {}",
                self.plugin, self.tick
            )?,
        }
        write!(f, " (t = {:.3} s)", self.t)?;
        if let StopCause::Panicked(m) = &self.cause {
            write!(f, ": {m}")?;
        }
        if let Some(d) = &self.detail {
            write!(f, " ({d})")?;
        }
        use crate::plugin::Site;
        let master = match (self.elsewhere, self.master_zeroed) {
            (Some(Site::Local), _) => "the master is the other process's to zero",
            (_, true) => "zero force on the master",
            (_, false) => "the master's driver could not take zero force (it failed)",
        };
        write!(f, "\nsafe state: {master}; ")?;
        match self.robot_held {
            _ if self.elsewhere == Some(Site::Remote) => {
                write!(f, "the robot is the other process's to hold")
            }
            Some(p) => write!(f, "robot holding at ({:.4}, {:.4}, {:.4}) m", p.x, p.y, p.z),
            None if self.deactivating => {
                write!(f, "the robot's driver was already deactivated (how the robot ended is the fault above)")
            }
            None => write!(
                f,
                "the robot's driver could not take the hold command (it failed)"
            ),
        }
    }
}

impl std::error::Error for SafeStop {}
