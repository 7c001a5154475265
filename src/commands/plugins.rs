//! `mmt plugins [--load LIB] [--json]`: list every registered kind.

use super::{builtin_registry, Failure};
use std::path::PathBuf;

/// The JSON form's schema name; its version changes when a field's meaning does.
const JSON_SCHEMA: &str = "mmt-plugins/1";

pub fn run(libraries: &[PathBuf], json: bool) -> Result<(), Failure> {
    let mut registry = builtin_registry()?;
    for lib in libraries {
        registry.load_library(lib).map_err(|e| Failure {
            message: format!("error: {e}"),
            code: 2,
        })?;
    }
    if json {
        let document = serde_json::json!({
            "schema": JSON_SCHEMA,
            "mmt_version": env!("CARGO_PKG_VERSION"),
            "framework_version": mmt_framework::FRAMEWORK_VERSION,
            "kinds": mmt_framework::registry::descriptions(&registry),
        });
        let text = serde_json::to_string_pretty(&document).map_err(|e| Failure {
            message: format!("error: the listing does not serialise: {e}"),
            code: 1,
        })?;
        println!("{text}");
    } else {
        print!("{}", mmt_framework::registry::describe(&registry));
    }
    Ok(())
}
