//! Snapshot-testing kit for mmt configurations.
//!
//! Run an environment file (optionally with another scenario, seed or
//! duration) through the runtime and get back a [`Summary`]: the switch
//! timeline, C_t, NRMSE and parameter errors per ground-truth zone, rounded
//! so that a snapshot does not churn on the last bits of a float, with
//! everything machine-specific kept in fields that [`settings`] redacts.
//!
//! ```no_run
//! let mut registry = mmt_testkit::registry().unwrap();
//! let summary = mmt_testkit::Trial::new("environments/thesis/proactive.ron")
//!     .seed(7)
//!     .seconds(20.0)
//!     .run(&mut registry)
//!     .unwrap();
//! mmt_testkit::assert_summary!(summary);
//! ```
//!
//! `assert_summary!` is `insta::assert_ron_snapshot!` under [`settings`];
//! review new snapshots with `cargo insta review` and commit them.

#![warn(missing_docs)]

mod summary;
mod trial;

pub use summary::{PluginUse, Summary, SwitchSummary, ZoneSummary};
pub use trial::{Trial, TrialError};

use mmt_framework::registry::{DuplicateKind, Registry};

/// A registry with the built-in kinds a trial on the simulated rig uses:
/// the submodels, estimators, detectors and switching policies, the
/// simulated rig's drivers and the in-process links. It leaves out the
/// hardware drivers and the zenoh link (`mmt_all::registry` has every
/// kind), which is what keeps this crate a light dev-dependency of a plugin
/// crate out of tree. Shared objects an environment lists are loaded into
/// it as into any registry.
pub fn registry() -> Result<Registry, DuplicateKind> {
    // Referencing each crate keeps the linker from dropping its registrations.
    mmt_submodels::link();
    mmt_estimators::link();
    mmt_sim::link();
    mmt_links::link();
    mmt_detectors::link();
    mmt_policies::link();
    Registry::builtin()
}

#[doc(hidden)]
pub mod __private {
    pub use insta;
}

/// insta settings for a [`Summary`]: the wall-clock time and every plugin's
/// source (shared objects have machine-specific paths) are redacted, and
/// absolute paths of the working directory in texts become `[CWD]`.
pub fn settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.add_redaction(".wall_seconds", "[wall]");
    s.add_redaction(".plugins[].source", "[source]");
    if let Ok(cwd) = std::env::current_dir() {
        s.add_filter(&regex_escape(&cwd.display().to_string()), "[CWD]");
    }
    s
}

/// Escapes a literal for insta's regex filters.
fn regex_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if "\\.+*?()|[]{}^$#&-~".contains(c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// Asserts a RON snapshot of a [`Summary`] under [`settings`] (an optional
/// first argument names the snapshot, as with insta).
#[macro_export]
macro_rules! assert_summary {
    ($summary:expr) => {
        $crate::settings().bind(|| {
            $crate::__private::insta::assert_ron_snapshot!($summary);
        })
    };
    ($name:expr, $summary:expr) => {
        $crate::settings().bind(|| {
            $crate::__private::insta::assert_ron_snapshot!($name, $summary);
        })
    };
}

/// The plugin author's guide (`docs/writing-a-plugin.md`). It lives in this
/// crate's docs so that its code blocks, which use the kit and the built-in
/// plugins, compile (and run) as doc tests.
#[doc = include_str!("../../docs/writing-a-plugin.md")]
pub mod guide {}
