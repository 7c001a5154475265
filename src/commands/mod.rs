//! The subcommands. Each reaches plugins only through the registry.

pub mod check;
pub mod compare;
pub mod export;
pub mod new_plugin;
pub mod plugins;
pub mod remote_site;
pub mod replay;
pub mod run;
pub(crate) mod run_folder;
pub mod session;
pub mod sweep;
pub mod sweep_shard;

use mmt_framework::config::diagnostic::{ConfigError, ErrorKind};
use mmt_framework::registry::Registry;

/// The failure of an I/O step (`what`: create, write, remove...) on `path`.
pub(crate) fn io(what: &str, path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Failure {
    let (what, path) = (what.to_string(), path.display().to_string());
    move |e| Failure {
        message: format!("error: cannot {what} {path}: {e}"),
        code: 1,
    }
}

/// A failed command: what to print and the exit code.
#[derive(Debug)]
pub struct Failure {
    pub message: String,
    pub code: u8,
}

impl From<ConfigError> for Failure {
    fn from(e: ConfigError) -> Self {
        Failure {
            message: e.render(),
            code: match e.kind {
                ErrorKind::Invalid => 2,
                ErrorKind::Internal => 1,
            },
        }
    }
}

/// The registry of every built-in kind.
pub fn builtin_registry() -> Result<Registry, Failure> {
    mmt_all::registry().map_err(|e| Failure {
        message: format!("internal error: {e}"),
        code: 1,
    })
}
