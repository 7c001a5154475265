//! The records a run leaves: what each tick did ([`TickRecord`]), what the
//! link counted ([`LinkSummary`]) and what the run's plugins are called
//! ([`Names`]). The runtime writes them; the report, the learned map's
//! scoring and the log read them, so they sit below all three.

mod link;
mod names;
mod tick;

pub use link::LinkSummary;
pub use names::{Names, SubmodelNames};
pub use tick::{TickRecord, MAX_ESTIMATES};
