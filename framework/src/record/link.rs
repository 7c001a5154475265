//! What a link counted and measured over a run, for the report and the
//! `/stop` record.

use serde::Serialize;

/// What a link counted and measured over a run (this process's ends).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LinkSummary {
    /// Which ends this process ran (`both`, `local`, `remote`).
    pub ends: String,
    /// Towards the remote site.
    pub commands: crate::plugin::LinkStats,
    /// Towards the local site.
    pub reports: crate::plugin::LinkStats,
    /// Messages the sites dropped as out of order (sequence number not
    /// above the last one taken).
    pub out_of_order: u64,
    /// The link's own figures, a line each ([`crate::plugin::LocalLink::notes`]).
    pub notes: Vec<String>,
}
