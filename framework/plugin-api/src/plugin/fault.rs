//! Faults: what a driver or link reports instead of a sample, after which
//! the runtime puts the rig in its safe state (zero force on the master, the
//! robot holding its position).

use arrayvec::ArrayString;

/// Room for a fault's detail, bytes: a DHD error string or a libfranka
/// reflex message without the words the fault's own description already
/// says fits; a longer text is cut at a character boundary (a driver gives
/// the whole of it where it is not on the tick path, as the franka driver's
/// `finish` does). Every exchange's `Result` is as large as its fault, so
/// this is kept small: at 240 bytes the tick was 2-3 % slower, at 128 the
/// replay 3-5 %.
pub const FAULT_DETAIL_BYTES: usize = 96;

/// What kind of fault happened. The runtime tells faults apart by kind (a
/// silent link's watchdog explains itself, a driver's own fault carries its
/// details), never by comparing their text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// A device or its connection failed: a driver's or link's own report,
    /// with the vendor library's error text as its [`Fault::detail`].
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

/// A fault a driver or link reports instead of a sample: its kind, a static
/// description for the operator, and the details only the plugin knows (a
/// vendor library's error text). It is `Copy` and holds its detail inline,
/// so that reporting it on the tick path does not allocate; the run's
/// safe stop shows the detail beside the description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fault {
    /// What kind of fault it is.
    pub kind: FaultKind,
    /// A static description, shown to the operator.
    pub what: &'static str,
    detail: ArrayString<FAULT_DETAIL_BYTES>,
}

impl Fault {
    /// A fault of `kind`, described by `what`, with no detail.
    pub const fn new(kind: FaultKind, what: &'static str) -> Self {
        Fault {
            kind,
            what,
            detail: ArrayString::new_const(),
        }
    }

    /// A device's or connection's own fault ([`FaultKind::Device`]): what a
    /// driver returns when its device fails.
    pub const fn device(what: &'static str) -> Self {
        Fault::new(FaultKind::Device, what)
    }

    /// The same fault with `text` added to its detail (so a call's name and
    /// the library's error can be given in turn), cut at a character
    /// boundary once [`FAULT_DETAIL_BYTES`] are used. Allocates nothing.
    pub fn with_detail(mut self, text: &str) -> Self {
        let mut end = text.len().min(self.detail.remaining_capacity());
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        self.detail.push_str(&text[..end]);
        self
    }

    /// What the plugin said of the fault beyond [`Self::what`], if anything.
    pub fn detail(&self) -> Option<&str> {
        (!self.detail.is_empty()).then_some(self.detail.as_str())
    }
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The detail is shown on a line of its own (the safe stop's).
        f.write_str(self.what)
    }
}

impl std::error::Error for Fault {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_detail_is_kept_inline_and_cut_at_a_character_boundary() {
        let f = Fault::device("omega.6: dhdGetPosition failed")
            .with_detail("dhdGetPosition: ")
            .with_detail("device not found");
        assert_eq!(f.detail(), Some("dhdGetPosition: device not found"));
        assert_eq!(f.to_string(), "omega.6: dhdGetPosition failed");
        assert_eq!(Fault::device("x").detail(), None);
        // 'é' is two bytes: a text of them cut at an odd capacity stays valid.
        let long = "é".repeat(FAULT_DETAIL_BYTES);
        let cut = Fault::device("x").with_detail("a").with_detail(&long);
        let d = cut.detail().unwrap();
        assert!(d.len() <= FAULT_DETAIL_BYTES && d.len() >= FAULT_DETAIL_BYTES - 1);
        assert!(d.starts_with("aé"));
    }
}
