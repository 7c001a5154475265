//! The operator's interrupt (Ctrl-C, SIGTERM): a process-wide flag that the
//! CLI's signal handler sets and every executor reads once a tick. An
//! interrupted run ends as a fault would, in its safe state (zero force on
//! the master, the robot holding), with its log finished and its report
//! written; it is not killed mid-tick.

use super::Culprit;
use crate::plugin::{Fault, FaultKind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The flag a signal handler sets (`signal_hook::flag::register`). Call it
/// before the run starts: the first call allocates.
pub fn flag() -> Arc<AtomicBool> {
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
        .clone()
}

/// True once an interrupt was requested. One atomic load; it never
/// allocates, so the tick may call it.
pub fn requested() -> bool {
    FLAG.get().is_some_and(|f| f.load(Ordering::Relaxed))
}

/// The fault an interrupt ends a tick with.
const INTERRUPTED: Fault = Fault::new(FaultKind::Interrupted, "interrupted");

/// `Err` once an interrupt was requested: the tick is not run, and the
/// executor takes the safe state as for a fault of [`Culprit::Interrupt`].
pub(crate) fn check() -> Result<(), (Culprit, Fault)> {
    if requested() {
        Err((Culprit::Interrupt, INTERRUPTED))
    } else {
        Ok(())
    }
}
