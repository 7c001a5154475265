//! The `plugins` an environment lists: shared objects (or plugin crates,
//! located by their build) loaded into the registry, each path relative to
//! the file that lists it.

use super::Loader;
use crate::config::diagnostic::ConfigError;
use crate::params::span::Spanned;
use crate::registry::Registry;
use std::path::PathBuf;

impl Loader {
    /// Loads every plugin of `listed` into `registry`; their canonical paths.
    pub(super) fn load_plugins(
        &self,
        listed: &[Spanned<String>],
        registry: &mut Registry,
    ) -> Result<Vec<PathBuf>, ConfigError> {
        let mut plugins = Vec::new();
        for (i, p) in listed.iter().enumerate() {
            let dir = p
                .location
                .as_ref()
                .map(|l| self.dir_of(l.file))
                .unwrap_or_default();
            let path = match p.value.strip_prefix(crate::config::cargo_library::PREFIX) {
                Some(crate_dir) => crate::config::cargo_library::locate(&dir.join(crate_dir))
                    .map_err(|e| {
                        self.error_at(&p.location, e.message)
                            .field(format!("plugins[{i}]"))
                            .label("this plugin crate")
                            .help(format!("build it first: {}", e.build))
                    })?,
                None => dir.join(&p.value),
            };
            registry.load_library(&path).map_err(|e| {
                let help = match (&e, crate::config::build_hint::build_command(&path)) {
                    (crate::registry::LibraryError::Missing(_), Some(command)) => format!(
                        "plugin paths are relative to the file that lists them; if it is built from a crate, build it first: {command}"
                    ),
                    _ => "plugin paths are relative to the file that lists them".to_string(),
                };
                self.error_at(&p.location, e.to_string())
                    .field(format!("plugins[{i}]"))
                    .label("this plugin")
                    .help(help)
            })?;
            plugins.push(path.canonicalize().unwrap_or(path));
        }
        Ok(plugins)
    }
}
