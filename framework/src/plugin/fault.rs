//! Faults: what a driver or link reports instead of a sample, after which
//! the runtime puts the rig in its safe state (zero force on the master, the
//! robot holding its position).

/// What kind of fault happened. The runtime tells faults apart by kind (a
/// silent link's watchdog explains itself, a driver's own fault carries its
/// driver's details), never by comparing their text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// A device or its connection failed: a driver's or link's own report.
    /// The driver keeps the details (the vendor library's error text) for
    /// its `fault_detail`.
    Device,
    /// The local site's watchdog: no report from the remote site for
    /// longer than `run.watchdog_s`.
    ReportsSilent,
    /// The remote site's watchdog, in a process of its own: nothing
    /// authentic heard from the local site for longer than `run.watchdog_s`.
    OperatorSilent,
    /// The plugin panicked; the containment wrapper answers for it from
    /// then on.
    Panicked,
    /// The operator interrupted the run (Ctrl-C, SIGTERM).
    Interrupted,
    /// A replayed recording has no more ticks.
    RecordingEnded,
}

/// A fault a driver or link reports instead of a sample. It is `Copy` and
/// holds only static text, so that reporting it on the tick path does not
/// allocate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fault {
    /// What kind of fault it is.
    pub kind: FaultKind,
    /// A static description, shown to the operator.
    pub what: &'static str,
}

impl Fault {
    /// A fault of `kind`, described by `what`.
    pub const fn new(kind: FaultKind, what: &'static str) -> Self {
        Fault { kind, what }
    }

    /// A device's or connection's own fault ([`FaultKind::Device`]): what a
    /// driver returns when its device fails.
    pub const fn device(what: &'static str) -> Self {
        Fault::new(FaultKind::Device, what)
    }
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.what)
    }
}

impl std::error::Error for Fault {}
